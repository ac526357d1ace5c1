"""``workbench certify MODEL``: is a trained network accurate enough for ε*(c)?  (Theorems 3 and 5)

    workbench certify models/chebyshev_g3_fullkernel --plant chebyshev --gamma 3 --B-nu 0.1 \\
        --approach both --c 0.5:10:40 --variant printed --json --out cert
    workbench certify --check cert.json
    workbench certify models/chebyshev_family_g3-4 --plant chebyshev --gamma 3:4 --boxes 4 --out fam
                                                              # every γ in [3, 4] (a family network)
    workbench certify MODEL ... --scheduler tcp://host:8786     # the cells on a Dask cluster

Writes ``OUT.json`` (the certificate) and ``OUT.md`` (a readable summary) with ``--out``.
Exit code: 0 if some requested c passes, 1 if all fail, 2 otherwise (undecided), 3 on bad
input.  ``--check CERT.json`` re-runs a certificate from its recorded inputs and exits 0 if
every verdict and bound reproduces, 1 if not.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys

import numpy as np

from ..errors import InputError
from ..verdict import EXIT_FAIL, EXIT_PASS

MAX_CS = 1000  # = workbench.certify.certificate.MAX_CS (not imported: --help stays light)
from .common import add_plant_arguments, family_from_args, plant_from_args, positive_float, print_json


def register(sub) -> None:
    p = sub.add_parser("certify", help="certify a network against ε*(c) of Theorems 3 and 5 (sound: PASS/FAIL/UNDECIDED)")
    p.add_argument("model", nargs="?", metavar="MODEL", help="checkpoint directory (safetensors + model.json)")
    add_plant_arguments(p)
    p.add_argument("--B-nu", dest="B_nu", type=float, default=0.1, help="scheduling range B_ν (default 0.1)")
    p.add_argument("--approach", choices=["full-kernel", "gain-only", "both"], default="both",
                   help="which theorem's condition (default both)")
    p.add_argument("--c", default="0.5:10:40", help="c values: one number, a comma list, or LO:HI:N (default 0.5:10:40)")
    p.add_argument("--variant", choices=["printed", "corrected", "tightened", "sharp"], default="printed",
                   help="constants as printed in the paper, corrected, or tightened (default printed); sharp: "
                        "Lemma S of docs/sharp_roa.md (eps* its threshold at each c, any c > 0 for both approaches, "
                        "and a PASS row's certified region for this network's error; one plant only)")
    p.add_argument("--arithmetic", choices=["exact", "float32", "float64"], default="exact",
                   help="certify the network as it will be run: exact (default; the real-arithmetic network), or "
                        "float32/float64 inference (each term's upper adds a rigorous rounding allowance of the "
                        "workbench's evaluation, each lower comes from real evaluations in that format)")
    p.add_argument("--ratio", type=float, default=1.05,
                   help="refine until upper ≤ RATIO × lower or every verdict is decided (default 1.05)")
    p.add_argument("--tight", action="store_true",
                   help="keep refining after every verdict is decided, to upper ≤ RATIO × lower for every term "
                        "(or the budget): two-sided bounds of each error term; the split cells are bounded with the "
                        "network's centre values from an Arb pass (recorded, so --check replays it)")
    p.add_argument("--max-seconds", type=float, default=None,
                   help="time budget in seconds of the whole certification, set-up and search, which ends "
                        "within it (default 600; a family range: the whole run, see --boxes; --check replays the "
                        "recorded partition instead)")
    p.add_argument("--max-cells", dest="max_cells", type=int, default=None,
                   help="also stop at this many cells of the final partition (a budget of work, the same on any "
                        "machine; recorded, and --check replays the partition reached)")
    p.add_argument("--start", default="64:8", metavar="NX:NNU", help="initial cell grid (default 64:8)")
    p.add_argument("--quick", action="store_true",
                   help="a first look: the default recipe within 60 s, the whole run (= --max-seconds 60; it decides "
                        "what the defaults decide when they decide within that)")
    p.add_argument("--out", default=None, metavar="PREFIX",
                   help="write PREFIX.json and PREFIX.md (a PREFIX ending in .json or .md: that suffix is dropped)")
    p.add_argument("--check", default=None, metavar="CERT.json",
                   help="re-run a certificate and re-derive every number it prints (refused if any differs)")
    p.add_argument("--boxes", type=int, default=None,
                   help="a family range (e.g. --gamma 3:8): the number of equal parameter boxes, each certified "
                        "for every plant in it (default 5); an explicit --max-seconds is the whole run's, each "
                        "box getting an equal share (default: 600 s per box)")
    p.add_argument("--no-linear-jet", dest="linear_jet", action="store_false",
                   help="bound a tanh network on cells by its Taylor/affine forms only, without the rounding-safe "
                        "linear back-substitution (on by default: 10-100x tighter; recorded, so --check replays it)")
    p.add_argument("--no-kernel-anchors", dest="kernel_anchors", action="store_false",
                   help="build the true kernel's series model at every new nu (about 70 ms each) instead of shifting "
                        "the model of the nearest point of a 2^-8 nu-lattice by a rigorous Taylor step (about 1 ms; "
                        "enclosures about 1e-12 wider; on by default, recorded, so --check replays it)")
    p.add_argument("--taylor-order", type=int, choices=(2, 3), default=None,
                   help="the Taylor form bounding each cell: 3 (the default for a tanh network on a plant whose "
                        "kernel is enclosed to x-order 4) takes the second derivatives of k - khat at the cell's "
                        "centre and the third over the cell, 2 the second over the cell; recorded, so --check "
                        "replays it")
    p.add_argument("--linear-jet-order", type=int, choices=(3, 4), default=None,
                   help="with the linear jet bounds, the orders a, b <= this of d_x^a d_nu^b khat get them: 4 "
                        "(the default with the third-order form under --tight or on a family range's boxes) also "
                        "bounds the form's fourth-order remainder terms so, at ~1.8x the cost per cell; 3 "
                        "otherwise; recorded, so --check replays it")
    p.add_argument("--json", action="store_true", help="print the certificate as one JSON object")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="evaluate the cell partition on this Dask scheduler (tcp://host:8786); the workers must "
                        "read MODEL at the same path")
    p.set_defaults(func=run)


def parse_cs(text: str) -> list[float]:
    """``1.5``, ``0.5,1,2`` or ``LO:HI:N`` → list of c."""
    text = str(text).strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n > MAX_CS:
                raise InputError(f"--c {text!r}: at most {MAX_CS} values of c, got N = {n}")
            if n < 1 or not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo or lo <= 0:
                raise ValueError
            return [float(v) for v in np.linspace(lo, hi, n)]
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--c must be a positive number, a comma list or LO:HI:N with 0 < LO ≤ HI, N ≥ 1; "
                         f"got {text!r}") from None
    if len(vals) > MAX_CS:
        raise InputError(f"--c: at most {MAX_CS} values of c, got {len(vals)}")
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise InputError(f"--c must list positive finite numbers, got {text!r}")
    return vals


def _start(text: str) -> tuple[int, int]:
    try:
        a, b = (int(v) for v in text.split(":"))
    except ValueError:
        raise InputError(f"--start must be NX:NNU with integers, got {text!r}") from None
    return a, b


def _out_prefix(text: str) -> pathlib.Path:
    """--out PREFIX: checked before any work (a folder that exists and can be written; PREFIX
    itself not a folder). A PREFIX that ends in ``.json`` or ``.md`` names one of the two files,
    so the suffix is dropped: ``--out cert.json`` writes cert.json and cert.md, not cert.json.json."""
    import os
    import tempfile

    out = pathlib.Path(text)
    if text.endswith(("/", os.sep)) or out.is_dir():
        raise InputError(f"--out {text!r} is a folder: give a file prefix, e.g. {str(out / 'certificate')!r}")
    parent = out.parent
    if not parent.is_dir():
        raise InputError(f"--out {text!r}: folder {str(parent)!r} does not exist")
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".workbench-write-test-"):
            pass
    except OSError as exc:
        raise InputError(f"--out {text!r}: cannot write in {str(parent)!r} ({exc.strerror})") from None
    from ..atomic_write import refuse_non_regular

    if out.suffix in (".json", ".md"):  # names one of the two files (pathlib: ".json" alone has no suffix)
        out = out.with_suffix("")
    for suffix in (".json", ".md"):  # a FIFO there would block the write after all the work
        refuse_non_regular("--out", out.with_name(out.name + suffix))
    return out


_BAR: list = []  # the progress bar of the running refinement (one per process)


def _progress(row: dict) -> None:
    """A tqdm bar on stderr over the time budget: [lower, upper] per approach (or per term), cells, time left.
    A replay (``--check``: bounded by the recorded partition, not by time) shows the seconds elapsed
    and says so, instead of a week-long budget."""
    from tqdm import tqdm

    from ..certify.certificate import bar_budget, bar_position, bar_text

    quantities = [q for q in ("full-kernel", "gain-only") if isinstance(row.get(q), list)]
    quantities = quantities or [q for q, v in row.items() if isinstance(v, list)]
    desc, parts = bar_text(row, quantities)
    total, fmt, tail = bar_budget(row)
    if not _BAR or bar_position(row) < _BAR[0].n:  # a new certification (or the first)
        if _BAR:
            _BAR.pop().close()
        _BAR.append(tqdm(total=total, unit="s", file=sys.stderr, leave=False, dynamic_ncols=True, bar_format=fmt))
    bar = _BAR[0]
    bar.total, bar.bar_format = total, fmt
    bar.set_description_str(desc)
    bar.set_postfix_str((parts + tail) if parts else tail.lstrip("; "))
    bar.update(bar_position(row) - bar.n)


FAMILY_SHARE = 0.9  # of an explicit --max-seconds, what a family's boxes share (bench budget: 1.105× without)


def _recipe_and_budget(args, model: str, plant, box: bool, share: int = 1):
    """The :class:`~workbench.certify.recipe.Recipe` and :class:`~workbench.certify.recipe.Budget`
    of the flags: :meth:`Recipe.default` for the network's activation and the plant (``--tight``;
    ``box``: a family range), with --ratio, --start, --taylor-order, --linear-jet-order,
    --no-linear-jet and --no-kernel-anchors as overrides; --max-seconds the budget of the whole run
    (``share`` certifications of it — a family's boxes — get an equal part each; without the flag,
    600 s each); --quick a first look: the default recipe within 60 s (the whole run).

    --quick used to be a recipe of its own (start 16:4, ratio ≥ 1.5): on a user's network it gave
    UNDECIDED in 336 s where the defaults gave PASS in 125 s, because the coarse start grid needs
    many more refinement rounds than the default one decides in (issue 42).  With the default
    recipe and a budget that holds, it decides what the defaults decide whenever they decide within
    60 s, and never runs longer."""
    from ..certify.recipe import QUICK_SECONDS, Budget, Recipe

    if args.max_cells is not None and args.max_cells < 1:  # (argparse made it an int)
        raise InputError(f"--max-cells must be a positive integer, got {args.max_cells!r}")

    over = {"ratio": positive_float("--ratio", args.ratio), "start": _start(args.start)}
    if args.taylor_order is not None:
        over["taylor_order"] = args.taylor_order
    if args.linear_jet_order is not None:
        over["linear_jet_order"] = args.linear_jet_order
    if not args.linear_jet:
        over["linear_jet"] = False
    if not args.kernel_anchors:
        over["kernel_anchor_spacing"] = None
    try:
        recipe = Recipe.for_model(pathlib.Path(model), plant, tight=args.tight, box=box, **over)
        whole = None if args.max_seconds is None else positive_float("--max-seconds", args.max_seconds)
        if args.quick:
            whole = QUICK_SECONDS if whole is None else min(whole, QUICK_SECONDS)
        # a family keeps a tenth of the whole for its own work (the model, the spot checks, the file) and
        # the boxes' last moments; one certification gets it all
        budget = Budget(600.0 if whole is None else whole * (1.0 if share == 1 else FAMILY_SHARE) / share,
                        args.max_cells)
    except InputError as exc:
        raise InputError(f"--ratio/--start/--max-seconds/--taylor-order/--linear-jet-order: {exc}") from None
    _say_weaker_form(recipe, plant, model)
    return recipe, budget


def _say_weaker_form(recipe, plant, model: str) -> None:
    """A tanh network on a plant whose kernel is enclosed to x-order 3 only (a --beta formula or a
    polynomial: the general enclosure) gets the second-order Taylor form, where a built-in family gets
    the third: say so on stderr (the bounds are sound either way, only wider)."""
    if recipe.taylor_order != 2:
        return
    from ..certify.enclose.kernel_provider import kernel_max_x_order
    from ..operator.io import SIDECAR, read_json

    path = pathlib.Path(model)
    side = read_json((path if path.is_dir() else path.parent) / SIDECAR, "model sidecar")
    if (side.get("architecture") or {}).get("activation") != "tanh" or kernel_max_x_order(plant) >= 4:
        return
    print(f"[certify] the {plant.name} plant's kernel is enclosed to x-order {kernel_max_x_order(plant)} only, "
          "so the cells use the second-order Taylor form (a built-in family gets the third: tighter, "
          "fewer cells); the bounds are sound either way", file=sys.stderr)


def run(args) -> int:
    if args.check:
        return _check(args)
    if not args.model:
        raise InputError("MODEL (a checkpoint directory) is required, or --check CERT.json")
    if not pathlib.Path(args.model).exists():
        raise InputError(f"MODEL {args.model!r} does not exist")
    family = family_from_args(args) if not _no_plant_flags(args) else _checkpoint_family(args.model)
    if family is not None:
        return _run_family(args, family)
    if args.boxes is not None:
        raise InputError("--boxes needs a parameter range (a plant family), e.g. --plant chebyshev --gamma 3:8")
    plant = _checkpoint_plant(args.model) if _no_plant_flags(args) else None
    if plant is not None:
        from ..plants import to_spec

        print(f"[certify] plant from the checkpoint's sidecar: {to_spec(plant)} "
              "(give --plant/--beta to certify another plant)", file=sys.stderr)
    else:
        plant = plant_from_args(args)
    from ..certify import certify

    B_nu = positive_float("--B-nu", args.B_nu)
    approaches, cs = _settings(args)
    recipe, budget = _recipe_and_budget(args, args.model, plant, box=False)
    out = _out_prefix(args.out) if args.out else None
    cert = certify(args.model, plant, B_nu, approaches, cs, args.variant, budget=budget, recipe=recipe,
                   scheduler=args.scheduler, progress=_progress, arithmetic=args.arithmetic)
    obj = cert.to_json() | {"model": _recorded_model_path(args.model, out)}
    if out is not None:
        from ..report.certificate import certificate_markdown
        from ..schemas import validate

        validate(obj, "certificate", "the certificate to write")  # the schema --check reads with
        _write_json_and_markdown(out, obj, certificate_markdown(obj))
    if args.json:
        print_json(obj)
    else:
        _summary(obj)
    return cert.exit_code


def _write_json_and_markdown(out: pathlib.Path, obj: dict, markdown: str) -> None:
    """OUT.json (the certificate) and OUT.md (its page), both or neither
    (:func:`workbench.atomic_write.write_together`); the Markdown is rendered before either is written."""
    from ..atomic_write import write_together

    jpath, mpath = out.with_name(out.name + ".json"), out.with_name(out.name + ".md")
    jtext = (json.dumps(obj, indent=1, allow_nan=False) + "\n").encode("utf-8")
    mtext = markdown.encode("utf-8")
    write_together([(jpath, lambda fh: fh.write(jtext)), (mpath, lambda fh: fh.write(mtext))], "--out")
    print(f"wrote {jpath} and {mpath}", file=sys.stderr)


def _settings(args):
    """(approaches, cs) from the flags, checked (and --scheduler's address)."""
    approaches = ("full-kernel", "gain-only") if args.approach == "both" else (args.approach,)
    cs = parse_cs(args.c)
    if args.scheduler is not None:
        from ..scheduler import check_address

        check_address(args.scheduler)
    return approaches, cs


def _run_family(args, family) -> int:
    """``certify MODEL --gamma LO:HI``: every plant of the range, box by box (workbench.certify.family)."""
    from ..certify.family import certify_family

    B_nu = positive_float("--B-nu", args.B_nu)
    boxes = 5 if args.boxes is None else args.boxes
    if not (isinstance(boxes, int) and 1 <= boxes <= 1000):
        raise InputError(f"--boxes must be an integer in [1, 1000], got {boxes!r}")
    approaches, cs = _settings(args)
    recipe, budget = _recipe_and_budget(args, args.model, family.plant_at(family.lo), box=True, share=boxes)
    out = _out_prefix(args.out) if args.out else None

    def on_box(i, n, lo, hi):
        if _BAR:
            _BAR.pop().close()
        print(f"[certify] box {i + 1}/{n}: {family.parameter} ∈ [{lo:.12g}, {hi:.12g}]", file=sys.stderr)

    from ..errors import BudgetTooSmall

    try:
        cert = certify_family(args.model, family, B_nu, boxes=boxes, approaches=approaches, cs=cs,
                              variant=args.variant, budget=budget, recipe=recipe, progress=_progress,
                              scheduler=args.scheduler, on_box=on_box, arithmetic=args.arithmetic,
                              boxes_path=None if out is None else out.with_name(out.name + ".boxes.jsonl"))
    except BudgetTooSmall as exc:
        if _BAR:
            _BAR.pop().close()
        kept = f"; the boxes finished are kept in {out.name}.boxes.jsonl, and a rerun resumes" if out else ""
        raise BudgetTooSmall(f"{budget.seconds:.3g} s per box ({boxes} boxes sharing the budget) is too little for one "
                             f"box: {exc}; for the range, multiply by the number of boxes (or take fewer){kept}") from None
    if _BAR:
        _BAR.pop().close()
    if cert.reused:
        print(f"[certify] {cert.reused} finished box(es) reused from {out.name}.boxes.jsonl (move it away to "
              "certify them again)", file=sys.stderr)
    obj = cert.to_json(model=_recorded_model_path(args.model, out))
    from ..schemas import validate

    validate(obj, "certificate", "the family certificate to write")
    if out is not None:
        from ..report.family import family_markdown

        _write_json_and_markdown(out, obj, family_markdown(obj))
    if args.json:
        print_json(obj)
    else:
        from ..report.markdown import short_number as _g_short

        print(f"family verdict: {obj['verdict']} ({family.plant}, {family.text}, B_ν = {B_nu:g})", file=sys.stderr)
        for b in obj["boxes"]:
            c = b["certificate"]
            sums = "; ".join(f"{a} sum ∈ [{v['lower']:.3g}, {v['upper']:.3g}]" for a, v in c["sums"].items())
            best = "; ".join(f"{a}: ε* = {_g_short(p['eps_star'] and p['eps_star']['value'])} at c = {p['c']:.3g}" for a, p in c["best"].items() if p)
            print(f"  {family.parameter} ∈ [{b['range'][0]:.12g}, {b['range'][1]:.12g}]: {b['verdict']}  ({sums}; {best})",
                  file=sys.stderr)
        for s in obj["spot_checks"]:
            print(f"  spot check {family.parameter} = {s[family.parameter]:.10g}: dense four-term error "
                  f"{s['four_term']:.3e} ({'below' if s['consistent'] else 'ABOVE'} the box's certified upper bound)",
                  file=sys.stderr)
    return cert.exit_code


def _checkpoint_family(model: str):
    """The family a checkpoint was fitted for (its sidecar's ``family``), or None."""
    from .common import checkpoint_family

    got = checkpoint_family(model, "MODEL")
    if got is not None:
        print(f"[certify] family from the checkpoint's sidecar: {got.plant} {got.text} "
              f"(give the plant flags, e.g. {got.flag_with('LO:HI')}, to certify another range or one plant)", file=sys.stderr)
    return got


def _summary(obj: dict) -> None:
    from ..report.certificate import _g

    print(f"verdict: {obj['verdict']}", file=sys.stderr)
    for t, b in obj["terms"].items():
        print(f"  sup|{t}~| in [{b['lower']:.4g}, {b['upper']:.4g}]", file=sys.stderr)
    for a, b in obj["sums"].items():
        best = obj["best"].get(a)
        extra = (f"; best c = {best['c']:.4g}: ε* = {_g(best['eps_star'] and best['eps_star']['value'])}, {best['verdict']}, "
                 f"margin {best['margin_decades']:+.2f} decades") if best else ""
        if best and best["verdict"] == "PASS" and best.get("sharp") and best["Omega0_certified"]:
            extra += f"; certified region Ω(u₀) ≤ {_g(best['Omega0_certified']['value'])} (Lemma S)"
        print(f"  {a}: sum in [{b['lower']:.4g}, {b['upper']:.4g}]{extra}", file=sys.stderr)
    for a, why in obj.get("refused", {}).items():
        print(f"  {a}: refused ({why})", file=sys.stderr)


def _no_plant_flags(args) -> bool:
    from .common import plant_flags_given

    return not plant_flags_given(args)


def _checkpoint_plant(model: str):
    """The single plant a checkpoint was fitted for (:func:`.common.checkpoint_plant`), or None."""
    from .common import checkpoint_plant

    return checkpoint_plant(model, "MODEL")


def _recorded_model_path(model: str, out: pathlib.Path | None) -> str:
    """The model path a certificate records: relative to the certificate's folder when it is
    written with --out (so the pair can be moved together), else absolute."""
    import os

    m = pathlib.Path(model).resolve()
    if out is None:
        return str(m)
    return os.path.relpath(m, out.resolve().parent)


def _check(args) -> int:
    from ..certify.check import check_certificate

    result = check_certificate(args.check, progress=_progress, scheduler=args.scheduler)
    if args.json:
        print_json(result.to_json())
    if not result.reproduces:
        print("certificate does NOT reproduce:\n  " + "\n  ".join(result.problems[:50]), file=sys.stderr)
        if len(result.problems) > 50:
            print(f"  … and {len(result.problems) - 50} more", file=sys.stderr)
        return EXIT_FAIL
    print(f"certificate reproduces: verdict {result.verdict}; every field re-derived on the recorded partition",
          file=sys.stderr)
    return EXIT_PASS
