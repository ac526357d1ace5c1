"""Reports: each module reads computed results and writes Markdown + PNG into a folder.

A report module exposes ``write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]``
(the files it wrote).  Computing happens in the library modules; report modules only
call them, tabulate and draw (matplotlib, Agg backend).

``REPORTS`` maps the name used on the command line (``workbench report NAME``) to the
module that writes it; ``workbench report`` with no name writes them all, in this order.
"""

REPORTS: dict[str, str] = {
    "kernels": "workbench.report.kernels",
    "constants": "workbench.report.constants",
    "proofs": "workbench.report.proofs",
    "operator": "workbench.report.operator",
    "roa": "workbench.report.roa",
    "sharp": "workbench.report.sharp",
    "certify": "workbench.report.certificate",
}
