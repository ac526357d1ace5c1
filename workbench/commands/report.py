"""``workbench report [NAME ...]``: write the reports (default: all) into ``reports/``, and the index.

``reports/README.md`` is the index: one table of headline numbers, then a link to every
report and every figure in the folder.  The headline rows come from small JSON files the
reports write next to their Markdown, read here if present:

* ``constants_summary.json`` (report ``constants``): ε*, Ω₀ per approach and variant;
* ``operator_summary.json`` (report ``operator``): the committed networks' test MSE;
* ``speedup.json`` (written with report ``operator``): Table I and the equal-accuracy times;
* ``certificate_summary.json``, ``proofs_summary.json``, ``roa_summary.json``: any report may
  write ``<name>_summary.json`` = ``{"headline": [[quantity, value, note], ...]}``; its rows
  are shown as they are.  A report whose summary is not there has no row (no placeholders, issue
  43): the index names it once under the table, and leaves out a findings section with nothing in it.
"""

from __future__ import annotations

import importlib
import json
import pathlib
import sys
import time

from ..atomic_write import write_text
from .. import strict_json
from ..errors import InputError
from ..report import REPORTS

SUMMARY_REPORTS = {  # reports whose headline rows come from NAME_summary.json (what each holds)
    "certificate": "certificate verdicts (PASS / FAIL / UNDECIDED per network and approach)",
    "proofs": "lemma checks (verdict counts)",
    "roa": "ROA boundaries against Ω₀ (per γ and approach)",
    "sharp": "certified sharp Ω₀ (Lemma S) against the simulated boundary",
}
EXTRA_PAGES = ("speedup", "certificate")  # Markdown pages written by another report module or job


def register(sub) -> None:
    p = sub.add_parser("report", help="write Markdown + PNG reports (default: all of them) and reports/README.md")
    p.add_argument("names", nargs="*", metavar="NAME", help=f"which reports: {', '.join(REPORTS)} (default: all)")
    p.add_argument("--out", default="reports", help="output folder (default: reports/)")
    p.add_argument("--quick", action="store_true", help="small sizes, for CI and a first look")
    p.add_argument("--json", action="store_true", help="print the list of written files as JSON")
    from .common import add_plant_arguments

    add_plant_arguments(p, default=None)
    p.add_argument("--B-nu", dest="B_nu", type=float, default=0.1,
                   help="with plant flags: the scheduling range B_ν of the plant's pages (default 0.1)")
    p.add_argument("--model", default=None, metavar="DIR",
                   help="with `report roa` and `report certify`: a network (checkpoint directory, as `roa --model` "
                        "and `certify MODEL` take it) for the plant's pages: its gs-operator loop on the ROA page, its "
                        "certificate on the certify page (required there); without plant flags the plant (or range) "
                        "its sidecar records")
    p.set_defaults(func=run)


PLANT_REPORTS = ("constants", "roa", "certify")
MODEL_REPORTS = ("roa", "certify")


def _own_plant(args):
    """(plant, family, model) for the plant pages: the plant the flags name (or, for ``certify``, the
    range a ``LO:HI`` parameter names: ``family``), else the one the ``--model``'s sidecar records;
    (None, None, None) when neither a plant flag nor ``--model`` was given (the paper's reports)."""
    from .common import _checkpoint_plant_or_family, family_from_args, plant_from_args, positive_float, plant_flags_given

    given = plant_flags_given(args)
    if not given and args.model is None:
        if args.B_nu != 0.1:
            raise InputError("--B-nu is used only with plant flags (--plant/--beta/...) or --model")
        return None, None, None
    positive_float("--B-nu", args.B_nu)
    model = None
    if args.model is not None:
        from ..operator.io import load_model

        if not pathlib.Path(args.model).exists():
            raise InputError(f"--model {args.model!r} does not exist")
        load_model(args.model)  # refused here, with the loader's message, before any page is written
        model = args.model
    if not given:
        plant, family = _checkpoint_plant_or_family(args.model, "--model")
        return plant, family, model
    if args.plant is None and args.beta is None:
        args._plant_default = "chebyshev"
    family = family_from_args(args)
    return (plant_from_args(args) if family is None else None), family, model


def run(args) -> int:
    names = args.names or list(REPORTS)
    unknown = [n for n in names if n not in REPORTS]
    if unknown:
        raise InputError(f"unknown report {unknown[0]!r}; expected one of {', '.join(REPORTS)}")
    if args.model is not None:  # named before the checkpoint is read
        other = [n for n in (args.names or ()) if n not in MODEL_REPORTS]
        if not args.names or other:
            raise InputError(f"--model applies to the reports {', '.join(MODEL_REPORTS)} only; name them (e.g. "
                             f"`workbench report roa --beta ... --model DIR`){f', not {other[0]!r}' if other else ''}")
    plant, family, model = _own_plant(args)
    if plant is not None or family is not None:
        allowed = MODEL_REPORTS if model is not None else PLANT_REPORTS
        other = [n for n in (args.names or ()) if n not in allowed]
        if not args.names or other:
            what = "--model applies" if model is not None else "plant flags apply"
            raise InputError(f"{what} to the reports {', '.join(allowed)} only; name them "
                             f"(e.g. `workbench report roa --beta ... --model DIR`){f', not {other[0]!r}' if other else ''}")
        if family is not None and names != ["certify"]:
            raise InputError(f"a range ({family.parameter} {family.text}) applies to `report certify` only (one "
                             "network certified box by box); give a single number for the constants and roa pages")
        if "certify" in names and model is None:
            raise InputError("`report certify` with plant flags needs --model DIR, the network to certify")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, list[str]] = {}
    seconds: dict[str, float] = {}
    for name in names:
        t0 = time.perf_counter()
        print(f"[report] {name} ...", file=sys.stderr, flush=True)
        if plant is not None or family is not None:
            from ..report.own_plant import WRITERS

            if name == "certify":
                files = WRITERS[name](out, args.quick, plant, args.B_nu, model=model, family=family)
            else:
                files = WRITERS[name](out, args.quick, plant, args.B_nu, model=model)
        else:
            files = importlib.import_module(REPORTS[name]).write(out, args.quick)
        written[name] = [str(f) for f in files]
        seconds[name] = time.perf_counter() - t0
        print(f"[report] {name}: {len(files)} files in {seconds[name]:.1f} s", file=sys.stderr)
    index = write_index(out, seconds)
    written["index"] = [str(index)]
    if args.json:
        print(json.dumps(written))
    return 0


def _read(out: pathlib.Path, name: str) -> dict | None:
    path = out / name
    if not path.exists():
        return None
    try:
        return strict_json.loads(path.read_text(), str(path))
    except (OSError, ValueError):
        return None


def _dec(q) -> str:
    """A quantity ``{"value", "log10"}`` (or null) as 10^x."""
    return "—" if q is None else f"10^{float(q['log10']):.2f}"


def _constants_rows(d: dict) -> list[tuple[str, str, str]]:
    from ..report.constants import read_summary

    d = read_summary(d)  # read through the version field, never guessed
    rows = []
    for ap in ("full-kernel", "gain-only"):
        pr, ti = d["constants"].get(ap, {}).get("printed"), d["constants"].get(ap, {}).get("tightened")
        if not pr or not ti:
            continue
        rows.append((f"ε* at c = 1, {ap} (printed → tightened)",
                     f"{_dec(pr['c1_issue_bounds']['eps_star'])} → {_dec(ti['c1_issue_bounds']['eps_star'])}",
                     "issue bounds, B_ν = 0.1 ([constants](constants.md))"))
        rows.append((f"Ω₀ at c = 1, {ap} (printed → tightened)",
                     f"{_dec(pr['c1_issue_bounds']['Omega0'])} → {_dec(ti['c1_issue_bounds']['Omega0'])}",
                     "issue bounds, B_ν = 0.1"))
        po, to = pr["optimal_c_measured_bounds"], ti["optimal_c_measured_bounds"]
        rows.append((f"Ω₀ at the optimal c, {ap} (printed → tightened)",
                     f"{_dec(po['Omega0'])} (c = {po['c']:.3g}) → {_dec(to['Omega0'])} (c = {to['c']:.3g})",
                     f"{d.get('plant', '')}, measured bounds"))
    return rows


def _operator_rows(d: dict) -> list[tuple[str, str, str]]:
    rows = []
    for name, c in d.get("committed", {}).items():
        if c.get("test_mse_k") is not None:
            rows.append((f"test MSE of the committed network ({name} targets)",
                         f"{c['test_mse_k']:.3e} (paper {d.get('paper_test_mse', 2.04e-3):.3g})",
                         f"`{c['path']}`; vs true k on fresh samples {c['fresh_mse_true_k']:.3g} ([operator](operator.md))"))
    if d.get("target_gap_mse") is not None:
        rows.append(("MSE of the notebook's targets against the true kernel", f"{d['target_gap_mse']:.3g}",
                     "the floor under the paper network's error against k"))
    return rows


def _speedup_rows(d: dict) -> list[tuple[str, str, str]]:
    rows = []
    eq = d.get("equal_accuracy", {})
    if eq:
        best = eq.get("fastest")

        def t(m):
            v = eq.get(m, {}).get("s")
            return "never" if v is None else (f"{v * 1e3:.3g} ms" if v < 1 else f"{v:.3g} s")

        rows.append(("kernel time at equal accuracy (max error 1e-3): FFT / gs-table / notebook loop / network",
                     f"{t('fft')} / {t('table')} / {t('notebook')} / {t('operator')}",
                     f"fastest: {best}{' (QUICK size)' if d.get('quick') else ''} ([speedup](speedup.md))"))
    r = next((x for x in d.get("rows", []) if x.get("dx") == min(y["dx"] for y in d["rows"])), None) if d.get("rows") else None
    if r:
        rows.append((f"speedup of the network over the notebook loop at dx = {r['dx']:g} (paper: {r['paper_speedup']:g}×)",
                     f"{r['speedup_operator_vs_notebook']:.3g}× (FFT over the loop: {r['speedup_fft_vs_notebook']:.3g}×)",
                     f"network error {r['operator_err']:.2g}, FFT error {r['fft_err']:.2g}"))
    cl = d.get("closed_loop", {}).get("runs", {})
    if cl:
        rows.append(("closed loop, 400k steps (dt = 1e-5, T = 4): gs-exact / gs-table / gs-operator wall time",
                     " / ".join(f"{cl[k]['wall_s_scaled']:.3g} s" for k in ("gs-exact", "gs-table", "gs-operator") if k in cl),
                     "notebook's kernel time: ≈177 s exact, ≈101 s operator"))
    return rows


def _cell(v) -> str:
    """A table cell: a dict or list as "key = value, ..." (never a raw Python repr), no pipes or newlines."""
    if isinstance(v, dict):
        v = ", ".join(f"{k} = {_cell(x)}" for k, x in v.items())
    elif isinstance(v, (list, tuple)):
        v = ", ".join(_cell(x) for x in v)
    return " ".join(str(v).split()).replace("|", "/")


def _generic_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    for row in d.get("headline", []):
        row = list(row) + ["", "", ""]
        out.append((_cell(row[0]), _cell(row[1]), _cell(row[2])))
    return out


def _certificate_rows(d: dict) -> list[tuple[str, str, str]]:
    """``certificate_summary.json`` as the certify report writes it: a list of certificates."""
    certs = d.get("certificates")
    if not isinstance(certs, list):
        return []
    if not certs:
        return [("certificate verdicts", "none yet", "the certificate report lists no certificates ([certificate](certificate.md))")]
    rows = []
    for c in certs:
        if not isinstance(c, dict):
            continue
        label = c.get("model") or c.get("name") or c.get("path") or "certificate"
        verdict = c.get("verdict") or c.get("overall") or "—"
        rest = ", ".join(f"{k} = {v}" for k, v in c.items()
                         if k not in ("model", "name", "path", "verdict", "overall") and isinstance(v, (str, int, float)))
        rows.append((f"certificate: {label}", f"**{verdict}**", rest[:200]))
    return rows


def headline_rows(out: pathlib.Path, missing: list | None = None) -> list[tuple[str, str, str, str]]:
    """(report, quantity, value, note) rows for the index table, from the summaries that are there;
    the reports whose summary is not there are appended to ``missing`` (no placeholder rows: a
    page has no holes, issue 43)."""
    rows: list[tuple[str, str, str, str]] = []
    missing = [] if missing is None else missing
    readers = (("constants", "constants_summary.json", _constants_rows),
               ("operator", "operator_summary.json", _operator_rows),
               ("speedup", "speedup.json", _speedup_rows))
    for name, fname, fn in readers:
        d = _read(out, fname)
        if d is None:
            missing.append("operator (speedup)" if name == "speedup" else name)
            continue
        try:
            got = fn(d) + _generic_rows(d)
        except (KeyError, TypeError, ValueError) as exc:  # a summary of another format: say so, do not fail
            got = [("(unreadable summary)", "—", f"{fname}: {type(exc).__name__} {_cell(exc)}")]
        rows += [(name, *r) for r in got]
    for name in SUMMARY_REPORTS:
        d = _read(out, f"{name}_summary.json")
        got = (_generic_rows(d) + (_certificate_rows(d) if name == "certificate" else [])) if d else []
        if got:
            rows += [(name, *r) for r in got]
        else:
            missing.append(name)
    return rows


def write_index(out: pathlib.Path, seconds: dict[str, float] | None = None) -> pathlib.Path:
    """reports/README.md: the headline table, every report, every figure."""
    L = ["# Workbench reports", "",
         "Regenerate with `workbench report` (or `make report`; `workbench report --quick` for small sizes). "
         "Each report says which of its numbers are sensitive to rounding, threads or machine load.", ""]
    from ..report.findings import paragraphs

    found = paragraphs(out)
    if found:  # a section with nothing to say is left out
        L += ["## What the workbench found", ""]
        for para in found:
            L += [para, ""]
    missing: list = []
    rows = headline_rows(out, missing)
    if rows:
        L += ["## Headline numbers", "", "| report | quantity | value | note |", "|---|---|---|---|"]
        for rep, q, v, note in rows:
            L.append(f"| {rep} | {q} | {v} | {note} |")
    if missing:
        L += ["", "Not written in this folder: " + ", ".join(missing) + " (`workbench report NAME --out` this folder "
              "adds them)."]
    L += ["", "## Reports", ""]
    pages = list(REPORTS) + [p for p in EXTRA_PAGES if p not in REPORTS]
    mds = sorted(p.stem for p in out.glob("*.md") if p.name != "README.md")
    order = {n: i for i, n in enumerate(pages)}
    mds.sort(key=lambda m: (min([order[n] for n in pages if m.startswith(n[:5])] or [len(pages)]), m))
    for m in mds:
        key = next((n for n in pages if m.startswith(n[:5])), None)
        took = f" (written in {seconds[key]:.0f} s this run)" if seconds and key in seconds else ""
        L.append(f"- [{m}]({m}.md){took}")
    if seconds:
        L.append(f"\nThis run: {', '.join(seconds)} in {sum(seconds.values()):.0f} s.")
    figs = sorted(p.name for p in out.glob("*.png"))
    L += ["", "## Figures", ""]
    listed: set[str] = set()
    for name in pages:  # each figure once, under the first page whose name it starts with
        mine = [f for f in figs if f.startswith(name[:5]) and f not in listed]
        listed.update(mine)
        if mine:
            L.append(f"- {name}: " + ", ".join(f"[{f}]({f})" for f in mine))
    rest = [f for f in figs if not any(f.startswith(n[:5]) for n in pages)]
    if rest:
        L.append("- other: " + ", ".join(f"[{f}]({f})" for f in rest))
    path = out / "README.md"
    write_text(path, "\n".join(L) + "\n", "report")
    return path
