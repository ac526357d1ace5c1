"""What a certificate file implies about itself, checked before any replay (issue 38).

``--check`` replays a certificate's partition, which takes minutes per box.  Much of what a
file prints follows from other fields of the same file, and a file that contradicts itself
is refused at once, in well under a second (:func:`check_certificate` runs these first):

For every certificate (and every box certificate of a family file), :func:`certificate_problems`:

* each ``per_c``/``best`` row: ε*'s printed value lies in its printed enclosure and its
  ``log10`` is that value's; the row's verdict is *possible* for the sum's recorded bounds
  against that enclosure (PASS needs ``upper`` below the enclosure's upper end, FAIL ``lower``
  at least its lower end, UNDECIDED neither ``upper`` below the lower end nor ``lower`` at least
  the upper end — exact decimal comparisons; the enclosure strings are rounded outwards, so a
  true verdict always passes); a row without ε* is FAIL; ``margin_decades`` is
  log10 ε* − log10 of the bound it is measured from (to 1e-6 decades);
* the certificate's verdict is :func:`workbench.verdict.best` of its rows, and each approach's
  ``best`` row is the row :func:`.certificate.best_rows` picks;
* variant ``sharp`` (format 5, Lemma S: docs/sharp_roa.md): ε* is the Arb bracket's certified end
  ε_lo = the enclosure's lower end, a row has a certified Ω₀ exactly when it is a PASS, a FAIL's
  margin is measured from the bracket's upper end, and the best PASS row is the one with the
  largest certified Ω₀;
* every recorded interval has lower ≤ upper.

For a family file, :func:`family_problems` besides:

* box geometry: ``command_inputs.boxes`` boxes, the ranges exactly
  :meth:`~workbench.operator.family.FamilyRange.boxes` of the family's range (no gap, overlap
  or reordering), each box's centre and half-width :meth:`~.FamilyRange.box_plant`'s, its
  certificate's plant the centre plant and its ``command_inputs.box`` the box
  (:class:`.recipe.PlantBox` resolved for the network the file names: the shift route only
  for a ν-blind network — a file pointed at another network is refused here), its
  ``B_nu``, approaches, c values, variant and recipe the family's, its identity the family's;
* each box's verdict is its certificate's, the family verdict :func:`.family.family_verdict`
  of the boxes';
* spot checks: as many as recorded, at exactly the parameter values the recorded seed draws
  (:func:`.family.spot_gammas`, cheap), each in the box it names, on the recorded grid, its
  ``consistent`` flag what its errors and that box's upper bounds give, and the UNSOUND note
  present exactly when one is not consistent;
* ε* of each box's ``best`` rows re-derived from the box's recorded β bounds by the constants
  engine (about 10 ms a row; the printed and corrected variants: the tightened one also takes
  the replay's kernel sups).

What is not checked here (the replay does it): the β bounds, the sups' bounds and the partition.
"""

from __future__ import annotations

import math
from decimal import Decimal, InvalidOperation

from ..verdict import Verdict, best

MARGIN_TOL = 1e-6  # decades: margin_decades against log10 ε* − log10 bound
LOG10_TOL = 1e-9  # an ε* value's log10 against the printed log10


def _dec(s) -> Decimal | None:
    try:
        d = Decimal(str(s))
    except (InvalidOperation, ValueError):
        return None
    return d if d.is_finite() else None


def _log10(d: Decimal) -> float:
    return float(d.log10()) if d > 0 else -math.inf


def _row_problems(row: dict, sums: dict, refused: dict, where: str, sharp: bool = False) -> list[str]:
    out = []
    a = row["approach"]
    verdict = row["verdict"]
    eps, enc = row.get("eps_star"), row.get("eps_star_enclosure")
    keys = ("eps_star", "eps_star_enclosure") + (("Omega0", "Omega0_certified") if not sharp else ())
    present = [row.get(k) is not None for k in keys]
    if sharp and row.get("eps_star") is not None:
        has_region = [row.get(k) is not None for k in ("Omega0", "Omega0_certified")]
        if has_region != [verdict == "PASS"] * 2:
            out.append(f"{where}: a sharp row has a certified Ω₀ exactly when it is a PASS (Lemma S at the sum's "
                       "upper bound)")
    if any(present) and not all(present):
        return [f"{where}: ε*, its enclosure, Ω₀ and the certified Ω₀ are all given or all null (no ε* at this c)"]
    if not all(present):
        # sharp: a c whose threshold is below 1e-300 is UNDECIDED when the sum's lower bound is below it too
        allowed = ("FAIL", "UNDECIDED") if sharp else ("FAIL",)
        if verdict not in allowed or row.get("margin_decades") is not None:
            out.append(f"{where}: no ε* at this c, but the verdict is {verdict} (must be FAIL, with no margin)")
        return out
    if row.get("margin_decades") is None and not (a in refused and verdict == "UNDECIDED"):
        out.append(f"{where}.margin_decades: null, but this row has ε* and a bound to measure it from")
    value, lo, hi = _dec(eps["value"]), _dec(enc[0]), _dec(enc[1])
    if value is None or lo is None or hi is None or not lo <= value <= hi:
        out.append(f"{where}.eps_star: {eps['value']} is not in its enclosure {enc}")
        return out
    if value > 0 and abs(_log10(value) - float(eps["log10"])) > LOG10_TOL * max(1.0, abs(_log10(value))):
        out.append(f"{where}.eps_star.log10: {eps['log10']!r} is not log10 of {eps['value']}")
    if a in refused:
        if "gain-only" not in sums:
            return out
        lower, upper = Decimal(sums["gain-only"]["lower"]), None
    elif a in sums:
        lower, upper = Decimal(sums[a]["lower"]), Decimal(sums[a]["upper"])
    else:
        return out + [f"{where}: approach {a!r} has no sum bounds"]
    possible = {
        "PASS": upper is not None and upper < hi,
        "FAIL": lower >= lo,
        "UNDECIDED": not (upper is not None and upper < lo) and not lower >= hi,
    }
    if not possible.get(verdict, False):
        out.append(f"{where}.verdict: {verdict} is impossible for the sum's bounds "
                   f"[{float(lower)!r}, {'inf' if upper is None else repr(float(upper))}] against ε* ∈ [{enc[0]}, {enc[1]}]")
    margin = row.get("margin_decades")
    if margin is not None:
        ref = upper if verdict != "FAIL" else max(lower, Decimal("1e-300"))
        top = hi if sharp and verdict == "FAIL" else value  # sharp: a FAIL is measured from ε_hi
        if ref is not None and ref > 0:
            want = _log10(top) - _log10(max(ref, Decimal("1e-300")))
            if abs(want - float(margin)) > MARGIN_TOL:
                out.append(f"{where}.margin_decades: {margin!r}, but log10 ε* − log10 bound = {want:.9g}")
    return out


def certificate_problems(cert: dict, where: str = "") -> list[str]:
    """Every contradiction of a (format-6, kind single) certificate with itself (see the module docstring)."""
    out = []
    sums, refused = cert.get("sums", {}), cert.get("refused", {}) or {}
    for group in ("terms", "sums"):
        for name, b in (cert.get(group) or {}).items():
            if b.get("upper") is not None and not b["lower"] <= b["upper"]:
                out.append(f"{where}.{group}.{name}: lower {b['lower']!r} > upper {b['upper']!r}")
            ratio = b["upper"] / b["lower"] if b.get("upper") is not None and b["lower"] > 0 else None
            if not _same(b.get("ratio"), ratio):  # upper / lower, as the writer computes it
                out.append(f"{where}.{group}.{name}.ratio: {b.get('ratio')!r}, but upper / lower = {ratio!r}")
    if (cert.get("tightened_sups") is None) != (cert.get("variant") != "tightened"):
        out.append(f"{where}.tightened_sups: recorded exactly when the variant is tightened")
    for name, b in (cert.get("beta_bounds") or {}).items():
        if not b["lower"] <= b["upper"] or (_dec(b["upper_decimal"]) or Decimal(0)) < Decimal(b["upper"]):
            out.append(f"{where}.beta_bounds.{name}: not lower ≤ upper ≤ upper_decimal")
    rows = cert.get("per_c", [])
    sharp = cert.get("variant") == "sharp"
    for i, row in enumerate(rows):
        out += _row_problems(row, sums, refused, f"{where}.per_c[{i}]", sharp)
    verdicts = [Verdict(r["verdict"]) for r in rows]
    want = best(verdicts) if verdicts else Verdict.UNDECIDED
    if cert.get("verdict") != str(want):
        out.append(f"{where}.verdict: {cert.get('verdict')}, but its rows give {want}")
    for a, chosen in (cert.get("best") or {}).items():
        mine = [r for r in rows if r["approach"] == a]
        wanted = best([Verdict(r["verdict"]) for r in mine]) if mine else None
        cands = [r for r in mine if r["verdict"] == str(wanted) and r.get("margin_decades") is not None]
        if sharp and wanted is Verdict.PASS and cands:  # .certificate.best_rows(by_region=True)
            expect = max(cands, key=lambda r: (r["Omega0_certified"]["log10"], r["margin_decades"]))
        else:
            expect = None if a in refused or not cands else max(cands, key=lambda r: r["margin_decades"])
        if chosen != expect:
            what = "largest certified Ω₀" if sharp and wanted is Verdict.PASS else "largest margin"
            out.append(f"{where}.best.{a}: not the row of the {what} among the {wanted} rows")
    return out


def _same(a, b) -> bool:
    """JSON equality that keeps int, float and bool apart."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def family_problems(cert: dict, model=None) -> list[str]:
    """Every contradiction of a family certificate (format 6, kind family; its boxes kind single) with
    itself and, with ``model`` (the loaded network it names; None: not checked), with that
    network (see the module docstring)."""
    from ..operator.family import FamilyRange
    from ..plants import to_spec
    from .family import SPOT_GRID, family_verdict, spot_gammas
    from .recipe import PlantBox

    out = []
    fam = FamilyRange.from_json(cert["family"], ".family")
    inp = cert["command_inputs"]
    boxes = cert["boxes"]
    if len(boxes) != inp["boxes"]:
        return [f".boxes: {len(boxes)} boxes, command_inputs.boxes says {inp['boxes']}"]
    cuts = fam.boxes(inp["boxes"])
    for i, (b, (lo, hi)) in enumerate(zip(boxes, cuts)):
        w = f".boxes[{i}]"
        if not _same(b["range"], [lo, hi]):
            out.append(f"{w}.range: {b['range']}, but box {i + 1} of {len(cuts)} of {fam.text} is [{lo!r}, {hi!r}]")
            continue
        plant0, h = fam.box_plant(lo, hi)
        g0 = dict(plant0.params)[fam.parameter]
        if not (_same(b["centre"], float(g0)) and _same(b["half_width"], h)):
            out.append(f"{w}: centre {b['centre']!r} and half_width {b['half_width']!r}, but the box gives "
                       f"{float(g0)!r} and {h!r}")
        c = b["certificate"]
        out += certificate_problems(c, f"{w}.certificate")
        if b["verdict"] != c["verdict"]:
            out.append(f"{w}.verdict: {b['verdict']}, but its certificate's is {c['verdict']}")
        if c["plant"].get("spec") != to_spec(plant0):
            out.append(f"{w}.certificate.plant: {c['plant'].get('spec')!r}, but the box's centre plant is "
                       f"{to_spec(plant0)!r}")
        ci = c["command_inputs"]
        for k in ("B_nu", "approaches", "cs", "variant", "recipe", "budget"):
            if not _same(ci.get(k), inp.get(k)):
                out.append(f"{w}.certificate.command_inputs.{k}: not the family's command_inputs.{k}")
        if not _same(c.get("B_nu"), cert["B_nu"]):
            out.append(f"{w}.certificate.B_nu: not the family's B_nu")
        if not _same(c.get("seed"), inp["seed"]):
            out.append(f"{w}.certificate.seed: not the family's command_inputs.seed")
        for k in ("model_identity", "model_sha256", "model_activation"):
            if c.get(k) != cert.get(k):
                out.append(f"{w}.certificate.{k}: not the family's {k} (another network)")
        box = ci.get("box")
        if box is None or not _same(box.get("parameters"), {fam.parameter: [lo, hi]}):
            out.append(f"{w}.certificate.command_inputs.box: not the box {fam.parameter} ∈ [{lo!r}, {hi!r}]")
        elif model is not None:
            from ..errors import InputError

            try:
                expect = PlantBox.of(plant0, {fam.parameter: (float(lo), float(hi))}).resolve(model).to_json()
            except InputError as exc:
                expect = f"refused ({exc})"
            if not _same(box, expect):
                out.append(f"{w}.certificate.command_inputs.box: {box}, but for the network the file names the "
                           f"box is {expect} (another network?)")
        out += _eps_problems(c, w)
    want = family_verdict(Verdict(b["verdict"]) for b in boxes)
    if cert["verdict"] != str(want):
        out.append(f".verdict: {cert['verdict']}, but the boxes give {want}")
    out += _spot_problems(cert, fam, cuts, spot_gammas, SPOT_GRID)
    return out


def _spot_problems(cert, fam, cuts, spot_gammas, grid) -> list[str]:
    inp = cert["command_inputs"]
    per_box = inp.get("spot_checks_per_box", False)
    draws = spot_gammas(fam, inp["spot_checks"], inp["seed"], cuts if per_box else None)
    spots = cert["spot_checks"]
    if len(spots) != len(draws):
        return [f".spot_checks: {len(spots)} rows, the seed and command_inputs.spot_checks give {len(draws)}"]
    out = []
    boxes = cert["boxes"]
    for i, (s, g) in enumerate(zip(spots, draws)):
        w = f".spot_checks[{i}]"
        if not _same(s.get(fam.parameter), g):
            out.append(f"{w}.{fam.parameter}: {s.get(fam.parameter)!r}, but seed {inp['seed']} draws {g!r}")
            continue
        holder = next((b for b in boxes if b["range"][0] <= g <= b["range"][1]), None)
        if holder is None or not _same(s.get("box"), holder["range"]):
            out.append(f"{w}.box: {s.get('box')}, but {fam.parameter} = {g!r} lies in "
                       f"{None if holder is None else holder['range']}")
            continue
        if not _same(s.get("grid"), [grid, grid]):
            out.append(f"{w}.grid: {s.get('grid')}, the spot checks' grid is [{grid}, {grid}]")
        sums = holder["certificate"]["sums"]
        ok = True
        for approach, key in (("full-kernel", "four_term"), ("gain-only", "two_term")):
            if approach in sums:
                ok &= s[key] - s["reference_error_estimate"] <= sums[approach]["upper"]
        if s.get("consistent") is not bool(ok):
            out.append(f"{w}.consistent: {s.get('consistent')}, but its errors against the box's upper bounds give {ok}")
    unsound = any(not s.get("consistent") for s in spots)
    noted = any(n.startswith("UNSOUND") for n in cert.get("notes", []))
    if unsound != noted:
        out.append(".notes: the UNSOUND note must be present exactly when a spot check is not consistent")
    return out


def _eps_problems(c: dict, where: str) -> list[str]:
    """ε* of the box's best rows re-derived from its recorded β bounds (printed, corrected)."""
    from ..bounds import FUNCTIONS
    from ..constants import constants

    if c["variant"] == "tightened":
        return []
    try:
        bounds = tuple(c["beta_bounds"][f"B_{f}"]["upper_decimal"] for f in FUNCTIONS)
    except KeyError:
        return [f"{where}.certificate.beta_bounds: not the four bounds {', '.join('B_' + f for f in FUNCTIONS)}"]
    out = []
    for a, row in (c.get("best") or {}).items():
        if row is None or row.get("eps_star") is None:
            continue
        r = constants(a, row["c"], bounds, repr(c["B_nu"]), c["variant"], None)
        got = None if r.failure is not None else r.eps_star.value
        if got != row["eps_star"]["value"]:
            out.append(f"{where}.certificate.best.{a}.eps_star: {row['eps_star']['value']}, but the recorded β bounds "
                       f"give {got} at c = {row['c']!r}")
    return out


__all__ = ["certificate_problems", "family_problems"]
