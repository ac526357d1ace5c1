"""The study behind the family section of the ``certify`` report (issue 22).

For each shipped family certificate (``models/NAME/certificate_*.json`` with ``kind: family``
(older files: ``family-certificate``), written by ``workbench certify MODEL --gamma LO:HI --out ...``):

* the certificate itself (its boxes' ε* and certified error bounds, its spot checks: plotted
  against γ by :func:`workbench.report.family.plot_family`);
* the loop closed per plant: at γ = lo, mid, hi of the range the empirical ROA boundary of the
  gs-operator loop with the family network and of the gs-exact loop (the true kernel), by
  bisection (:func:`workbench.roa.find_boundary`), next to the certified Ω₀ of the box holding
  γ (Theorem 3, `theorem:loc_stability_base`: every u₀ with Ω(u₀) ≤ Ω₀ converges).  A γ on a
  cut between two boxes is covered by both certificates; the larger certified Ω₀ is shown
  (both hold).

The ratio Ω(u₀)* / Ω₀ says how far the guarantee is from what the loop does; a gs-operator
boundary far from gs-exact's says the loop leaves the network's trained range of γ + ν (the
network is accurate, and certified, on |ν| ≤ B_ν only).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field

from .. import strict_json

MODELS = pathlib.Path(__file__).resolve().parents[2] / "models"
SHAPES = ("const", "sin:1")
CONTROLLERS = ("gs-operator", "gs-exact")


@dataclass(frozen=True)
class FamilyLoop:
    """The empirical ROA boundary at one γ, next to the certified Ω₀ of the box holding it."""

    gamma: float
    shape: str
    controller: str
    boundary: float | None  # A*: the largest stable amplitude found
    Omega_boundary: float | None  # Ω(u₀) at A*
    box: tuple[float, float] | None  # the box whose certificate gives Omega0 (None: no PASS box holds γ)
    Omega0: dict | None  # the certified Ω₀ (full-kernel, best c) of that box: {value, log10} (below double range)
    c: float | None

    @property
    def ratio_decades(self) -> float | None:
        """log10(Ω(u₀)* / Ω₀): how many decades the guarantee lies inside the loop's region."""
        if not self.Omega_boundary or not self.Omega0:
            return None
        return math.log10(self.Omega_boundary) - float(self.Omega0["log10"])


@dataclass(frozen=True)
class FamilyStudy:
    certificates: tuple  # (file relative to the repo, family certificate JSON), ...
    loops: tuple  # per certificate: (FamilyLoop, ...)
    notes: tuple = field(default_factory=tuple)


def shipped_family_certificates(models_dir: pathlib.Path = MODELS) -> list[tuple[str, dict]]:
    """[(file, JSON)] of every family certificate shipped under ``models_dir``, read by
    :func:`workbench.certify.check.read_certificate` (its boxes in the current format)."""
    from ..certify.check import is_family, read_certificate

    out = []
    if not models_dir.is_dir():
        return out
    for f in sorted(models_dir.glob("*/certificate*.json")):
        try:
            obj = strict_json.loads(f.read_text(), str(f))
        except (OSError, ValueError):
            continue
        if is_family(obj):  # format 6's kind family, or an older family file (migrated by read_certificate)
            out.append((str(f.relative_to(models_dir.parent)), read_certificate(f)))
    return out


def certified_region(cert: dict, gamma: float, approach: str = "full-kernel") -> tuple:
    """(box, Ω₀ as {value, log10}, c) of the PASS box holding ``gamma`` with the largest certified
    Ω₀ (compared by log10), or (None, None, None)."""
    from ..certify.family import family_curve

    best = (None, None, None)
    for row in family_curve(cert):
        lo, hi = row["range"]
        if row["approach"] != approach or row["verdict"] != "PASS" or not lo <= gamma <= hi:
            continue
        om = row["Omega0_certified"]
        if om is not None and (best[1] is None or float(om["log10"]) > float(best[1]["log10"])):
            best = ((lo, hi), om, row["c"])
    return best


def loops(model_path: str, cert: dict, quick: bool) -> list[FamilyLoop]:
    """The bisected ROA boundary at γ = lo, mid, hi (quick: lo only, const shape, coarse)."""
    from .. import plants
    from ..operator.family import FamilyRange
    from ..roa import RoaPoint, SimSettings, roa_sweep

    fam = FamilyRange.from_json(cert["family"])
    gammas = (fam.lo,) if quick else (fam.lo, (fam.lo + fam.hi) / 2, fam.hi)
    shapes = SHAPES[:1] if quick else SHAPES
    settings = SimSettings("accurate", 60 if quick else 100, model=model_path)
    runs = [(g, RoaPoint(plant=plants.to_spec(fam.plant_at(g)), shape=s, controller=ctrl, settings=settings,
                         rtol=5e-2 if quick else 1e-2))
            for g in gammas for s in shapes for ctrl in CONTROLLERS]
    res = roa_sweep([pt for _, pt in runs], workers=1, progress=False)
    out = []
    for (g, _), pr in zip(runs, res.results):
        box, om, c = certified_region(cert, g)
        out.append(FamilyLoop(g, pr.point.shape, pr.point.controller, pr.boundary, pr.Omega0_boundary, box, om, c))
    return out


def compute(quick: bool, models_dir: pathlib.Path = MODELS) -> FamilyStudy:
    from ..certify.certificate import model_path_of

    certs = shipped_family_certificates(models_dir)
    all_loops, notes = [], []
    for i, (file, cert) in enumerate(certs):
        path = model_path_of(cert, models_dir.parent / file)
        # quick: the loop of the first family file only (each file's loops cost a bisection per controller)
        all_loops.append(tuple(loops(str(path), cert, quick)) if not quick or i == 0 else ())
    if not certs:
        notes.append(f"no shipped family certificates under {models_dir}")
    return FamilyStudy(tuple(certs), tuple(all_loops), tuple(notes))


__all__ = ["FamilyLoop", "FamilyStudy", "certified_region", "compute", "loops", "shipped_family_certificates"]
