"""Report `proofs`: the numerical claim checks of ``proofs_numeric`` as a Markdown table."""

from __future__ import annotations

import importlib
import pathlib


def write(out_dir: pathlib.Path, quick: bool) -> list[pathlib.Path]:
    from proofs_numeric import MODULES

    claims = []
    for name in MODULES:
        claims += importlib.import_module(name).check(quick)
    L = [
        "# Numerical checks of the paper's lemmas",
        "",
        "Each row checks one inequality or identity on the paper's plant. Status is three-valued: "
        "`holds` (with the numerical error added), `attained` (met with equality within the error: the "
        "bound is tight there), `violated`. Regenerate: `workbench report proofs` or `python -m proofs_numeric`.",
        "",
        "| label | claim | status | margin (bound-measured)/bound | detail |",
        "|---|---|---|---|---|",
    ]
    for c in claims:
        L.append(f"| `{c.label}` | {c.statement} | {c.status} | {c.margin:.3g} | {c.detail} |")
    L += [
        "",
        "Notes: Lemma 1's k_ν bound is attained at x = 0, where k_ν(0, ν) = -β_ν(0, ν) and "
        "|β_ν(0, ν)| = A(π/2)|sin((γ+ν)π/2)| reaches B_βν. On a wide ν-range the k bound is attained "
        "too: at γ + ν = 0 the Chebyshev β is the constant A and k = -A e^{Ax} = B_β e^{B_β x} in modulus.",
    ]
    md = pathlib.Path(out_dir) / "proofs.md"
    md.write_text("\n".join(L) + "\n")
    return [md]
