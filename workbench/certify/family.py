"""Certify one network for a whole plant family: every γ of a range, box by box (issue 22).

Each box [a, b] is :func:`.certificate.certify` of the plant at its centre with the
:class:`.recipe.PlantBox` {parameter: (a, b)}, whose route is picked from the box and the network:

* the shift route — a shift-invariant family (β, k and a ν-blind k̂ depend on (γ, ν) through
  γ + ν only: :mod:`workbench.operator.family`): a box with centre γ₀ and half-width
  h ≥ max(γ₀ − a, b − γ₀) is *exactly* the single plant γ₀ on |ν'| ≤ B_ν + h, so

  * ε*(c) of the box comes from B̆ enclosed on |ν'| ≤ B_ν + h — upper bounds of β's sups over
    every plant of the box, hence valid hypotheses of Theorems 3 (`theorem:loc_stability_base`)
    and 5 (`theorem:loc_stability_base_exact_k`) for each of them — with the constants' own B_ν;
  * the true kernel and the network are enclosed over (x, ν')-cells, which cover (x, ν, γ) of the box;
  * the box's verdict per (approach, c) is as for one plant;

* the enclosed route — any other parameter (the amplitude, the exponential family's a₀ … λ₁, a
  ``--beta`` formula's own ``--beta-param``), or γ with a network that reads ν: B̆, the true
  kernel and the branch input enclosed with the parameter as an interval, so every bound holds
  for each plant of the box (the cells are (x, ν)-cells × the box).  Sound, but loose: the
  intervals forget the parameter's correlation, so only very narrow boxes pass
  (:mod:`workbench.operator.family`).

The family verdict is PASS when every box passes (for each box some c and approach), FAIL
when some box fails — its error's lower bound is at least the box's ε* (a narrower box has a
larger ε*, up to the single plant's, so FAIL is a statement about the box as cut), and
UNDECIDED otherwise.

Spot checks (independent of every enclosure): at seeded random γ — ``spot_checks`` of them
inside every box (``command_inputs.spot_checks_per_box``; a file without it drew them over the
whole range, where they could miss boxes: the [3, 7] certificates of 453b041 had all three
draws in the lower half of each range) — the network's dense-grid error against the reference
kernel solver (:func:`workbench.kernels.solve_kernel`, Romberg), each of which must lie below
the upper bound of the box holding γ; a violation would mean an unsound enclosure and is
reported as ``consistent: false`` (and a note).

The JSON (``certificate`` schema, format_version 6, kind ``family``: the boxes' budget and recipe as
one object each) embeds each box's certificate (the same schema's kind ``single``;
:func:`.check.read_certificate` reads older files through the migrations of :mod:`.check`); ``--check`` re-runs every box on its
recorded partition and the spot checks, and compares every field (:mod:`.check`).

Boxes are independent work: with a Dask scheduler (``--scheduler``) each box is one task,
certified in a worker's process (its cells evaluated there), the boxes in parallel; the client
refuses a box whose worker read another checkpoint (weights sha256).  A worker runs the same
code on the same inputs with fresh providers, so the boxes and bounds are the local run's.
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..operator.family import FamilyRange, family_of_model
from ..verdict import Verdict
from .certificate import FORMAT_VERSION, Certificate, _versions, certify, model_path_of
from .range_bounds import range_boxes
from .recipe import Budget, PlantBox, Recipe

SPOT_GRID = 65  # the spot checks' dense grid: x = i/64, ν = linspace(−B_ν, B_ν, 65)


@dataclass(frozen=True)
class FamilyBox:
    """One γ-box: [lo, hi], the centre plant's γ₀ and half-width h, and its certificate."""

    lo: float
    hi: float
    centre: float
    half_width: float
    certificate: Certificate

    @property
    def verdict(self) -> Verdict:
        return self.certificate.verdict


@dataclass(frozen=True)
class FamilyCertificate:
    """A network's certificate over a plant family (see the module docstring)."""

    verdict: Verdict
    family: FamilyRange
    B_nu: float
    boxes: tuple[FamilyBox, ...]
    spot_checks: tuple[dict, ...]
    provenance: dict
    notes: tuple[str, ...] = ()
    seconds: float = 0.0
    reused: int = 0  # boxes taken from the box store (not part of the file: --check certifies every box)

    @property
    def exit_code(self) -> int:
        return self.verdict.exit_code

    def __repr__(self) -> str:
        counts = {v: sum(b.verdict is v for b in self.boxes) for v in Verdict}
        return (f"FamilyCertificate({self.verdict}, {self.family.plant} {self.family.text}, B_nu={self.B_nu:g}, "
                f"boxes: {counts[Verdict.PASS]} PASS, {counts[Verdict.FAIL]} FAIL, "
                f"{counts[Verdict.UNDECIDED]} UNDECIDED, seconds={self.seconds:.1f})")

    def to_json(self, model: str | None = None) -> dict:
        """The family certificate file; ``model``: the model path to record (also in every box)."""
        boxes = []
        for b in self.boxes:
            cert = b.certificate.to_json()
            if model is not None:
                cert["model"] = model
            boxes.append({"range": [b.lo, b.hi], "centre": b.centre, "half_width": b.half_width,
                          "verdict": str(b.verdict), "certificate": cert})
        out = {"kind": "family", "format_version": FORMAT_VERSION, "verdict": str(self.verdict),
               "family": self.family.to_json(), "B_nu": self.B_nu, "boxes": boxes,
               "spot_checks": [dict(s) for s in self.spot_checks], "notes": list(self.notes),
               "seconds": self.seconds, **self.provenance}
        if model is not None:
            out["model"] = model
        return out


def family_verdict(verdicts) -> Verdict:
    """PASS if every box passes, FAIL if any fails, UNDECIDED otherwise (no boxes: UNDECIDED)."""
    verdicts = list(verdicts)
    if not verdicts:
        return Verdict.UNDECIDED
    if any(v is Verdict.FAIL for v in verdicts):
        return Verdict.FAIL
    if all(v is Verdict.PASS for v in verdicts):
        return Verdict.PASS
    return Verdict.UNDECIDED


def spot_gammas(family: FamilyRange, n: int, seed: int, boxes=None) -> list[float]:
    """Seeded uniform values of the family's parameter, sorted: ``n`` over the whole range, or,
    with ``boxes`` (a sequence of (lo, hi)), ``n`` inside each box — so that every box has its
    own independent check."""
    rng = np.random.default_rng([int(seed), 22])
    if boxes is None:
        return sorted(float(v) for v in rng.uniform(family.lo, family.hi, int(n)))
    return sorted(float(v) for lo, hi in boxes for v in rng.uniform(float(lo), float(hi), int(n)))


def spot_check(model, family: FamilyRange, B_nu: float, value: float, boxes: tuple[FamilyBox, ...]) -> dict:
    """The network's dense-grid error at one parameter value, against the reference solver,
    and whether it lies below the certified upper bounds of the box holding ``value``."""
    from ..operator.single_plant import dense_sup_errors

    d = dense_sup_errors(model, family.plant_at(value), float(B_nu), SPOT_GRID)
    box = next(b for b in boxes if b.lo <= value <= b.hi)
    sums = box.certificate.bounds.sums
    est = d["reference_error_estimate"]
    ref_err = float(sum(est.values())) if isinstance(est, dict) else float(est)
    row = {family.parameter: value, "four_term": float(d["four_term"]), "two_term": float(d["two_term"]),
           "box": [box.lo, box.hi], "grid": [SPOT_GRID, SPOT_GRID], "reference_error_estimate": ref_err}
    ok = True
    for approach, key in (("full-kernel", "four_term"), ("gain-only", "two_term")):
        if approach in sums:  # the dense error, less the solver's own error, is a lower bound of the sup
            ok &= row[key] - ref_err <= sums[approach].upper
    row["consistent"] = bool(ok)
    return row


def certify_family(model, family: FamilyRange, B_nu: float, *, boxes: int = 5,
                   approaches=("full-kernel", "gain-only"), cs=(1.0,), variant: str = "printed",
                   budget: Budget | None = None, recipe: Recipe | None = None, progress="auto", seed: int = 0,
                   spot_checks: int = 3, scheduler=None, partitions: list | None = None, on_box=None,
                   spot_checks_per_box: bool = True, arithmetic: str = "exact",
                   boxes_path=None) -> FamilyCertificate:
    """Certify ``model`` for every plant of ``family`` on |ν| ≤ B_ν (see the module docstring).

    Parameters
    ----------
    model : str or path
        A checkpoint directory.  For a shift parameter (chebyshev γ) with a network whose branch
        ignores its ν entry (``workbench fit --gamma LO:HI``) each box is one plant on a widened
        ν-range; otherwise (any other parameter, or a network that reads ν) each box is
        certified with the parameter as an interval (:class:`.recipe.PlantBox`'s routes:
        sound, but only very narrow boxes pass).
    family : FamilyRange
        The parameter range, e.g. ``FamilyRange("chebyshev", "gamma", 3, 8)``.
    B_nu : float
        Half-width of the scheduling range (inside the model's training range).
    boxes : int, optional
        Number of equal parameter boxes (default 5).
    budget : Budget, optional
        The budget of *each* box (default 600 s).
    recipe : Recipe, optional
        The recipe of every box (default :meth:`.recipe.Recipe.default` for a box).
    spot_checks : int, optional
        Parameter values of the independent dense check (default 3), in every box.
    spot_checks_per_box : bool, optional
        True (default): ``spot_checks`` values drawn inside each box; False: over the whole
        range (how files without ``command_inputs.spot_checks_per_box`` were made).
    partitions : list of (int, int), optional
        Per box, the partition (uniform_cells, cells) to replay (``--check``).
    on_box : callable, optional
        Called as ``on_box(i, n, lo, hi)`` before box ``i`` of ``n`` starts (the CLI's status line;
        with a scheduler: when the client starts waiting for it).
    scheduler : str or distributed.Client, optional
        A Dask scheduler: each box is one task there (certified in a worker's process, the boxes
        in parallel), instead of one box after the other here.
    boxes_path : path, optional
        A JSONL store of finished boxes (:mod:`.box_store`): each box is appended as it finishes, and
        a box already there with the same inputs is reused, not certified again (an interrupted run
        resumes).  Not used when replaying ``partitions``.

    Other parameters are :func:`.certificate.certify`'s, used for every box.

    Returns
    -------
    FamilyCertificate

    Raises
    ------
    InputError
        A range outside the model's training family, a bad setting.
    """
    t0 = time.perf_counter()
    if variant == "sharp":
        raise InputError("variant sharp certifies one plant (Lemma S's kernel scalars are enclosed for a single "
                         "plant, not over a parameter box): certify a family range with --variant printed, "
                         "corrected or tightened, or one plant of it with --variant sharp")
    path, loaded = _family_model(model, family)
    if not (isinstance(spot_checks, int) and 0 <= spot_checks <= 100):
        raise InputError(f"spot_checks must be an integer in [0, 100], got {spot_checks!r}")
    budget = Budget() if budget is None else budget
    cuts = range_boxes(family, boxes, model=loaded)
    if partitions is not None and len(partitions) != len(cuts):
        raise InputError(f"partitions: {len(partitions)} partitions for {len(cuts)} boxes")
    jobs = [(lo, hi, h, box, budget if partitions is None else budget.replaying(*partitions[i]))
            for i, (lo, hi, h, box) in enumerate(cuts)]
    store = _Store(boxes_path if partitions is None else None, path, B_nu, approaches, cs, variant, arithmetic,
                   recipe, seed)
    todo = [j for j in jobs if store.get(j) is None]
    fresh = iter(_boxes_here(str(path), todo, B_nu, approaches, cs, variant, recipe, seed, progress, on_box, arithmetic,
                             store)
                 if scheduler is None else
                 _boxes_on_dask(scheduler, str(path), todo, B_nu, approaches, cs, variant, recipe, seed, on_box,
                                arithmetic, store))
    certs = [store.get(j) or next(fresh) for j in jobs]
    done = tuple(FamilyBox(lo, hi, dict(box.centre.params)[family.parameter], h, c)
                 for (lo, hi, h, box, _), c in zip(jobs, certs))
    draws = spot_gammas(family, spot_checks, seed, [(lo, hi) for lo, hi, _, _ in cuts] if spot_checks_per_box else None)
    spots = tuple(spot_check(loaded, family, B_nu, g, done) for g in draws)
    notes = []
    if not all(s["consistent"] for s in spots):
        notes.append("UNSOUND: a spot check's dense error exceeds its box's certified upper bound; report this")
    first = done[0].certificate.provenance["command_inputs"]
    prov = _family_provenance(path, loaded, B_nu, len(cuts), approaches, cs, variant, seed, spot_checks,
                              spot_checks_per_box, first)
    return FamilyCertificate(family_verdict(b.verdict for b in done), family, float(B_nu), done, spots, prov,
                             tuple(notes), time.perf_counter() - t0, len(jobs) - len(todo))


def _family_model(model, family: FamilyRange):
    """(the checkpoint's path, the loaded model), checked against the family it was trained on."""
    from ..operator.io import load_model

    if not isinstance(family, FamilyRange):
        raise InputError(f"family must be a FamilyRange, got {type(family).__name__}")
    path = pathlib.Path(model)
    if hasattr(model, "config") or not path.exists():
        raise InputError("certify_family: model must be a checkpoint directory (safetensors + model.json)")
    loaded = load_model(path)
    trained = family_of_model(loaded)
    if trained is not None and not trained.contains(family):
        raise InputError(f"{family.parameter} {family.lo:g}:{family.hi:g} leaves the model's training family "
                         f"{trained.parameter} {trained.lo:g}:{trained.hi:g} ({trained.plant}, {dict(trained.fixed)})")
    return path, loaded


def _family_provenance(path, loaded, B_nu, n_boxes, approaches, cs, variant, seed, spot_checks,
                       spot_checks_per_box, first: dict) -> dict:
    """The family certificate's record of its inputs; the budget and recipe are the boxes' (as
    the first box applied them)."""
    from ..operator.io import network_identity, weights_sha256

    return {"model_identity": network_identity(path), "model_sha256": weights_sha256(path),
            "model_activation": loaded.config.activation, "versions": _versions(),
            "command_inputs": {"B_nu": float(B_nu), "boxes": n_boxes, "approaches": list(approaches),
                               "cs": [float(c) for c in cs], "variant": variant, "seed": int(seed),
                               "spot_checks": int(spot_checks), "budget": first["budget"], "recipe": first["recipe"]}
            | ({"spot_checks_per_box": True} if spot_checks_per_box else {})
            | ({"arithmetic": first["arithmetic"]} if "arithmetic" in first else {})}


class _Store:
    """The family run's box store (:mod:`.box_store`), or none (``path`` None)."""

    def __init__(self, path, model_path, B_nu, approaches, cs, variant, arithmetic, recipe, seed):
        from ..operator.io import network_identity
        from . import box_store

        self.path = None if path is None else pathlib.Path(path)
        self.identity = network_identity(model_path)
        self.args = (B_nu, approaches, cs, variant, arithmetic, recipe, seed)
        self.done = box_store.load(self.path) if self.path is not None else {}

    def key(self, job) -> str:
        from .box_store import box_key

        lo, hi, _, box, budget = job
        B_nu, approaches, cs, variant, arithmetic, recipe, seed = self.args
        return box_key(self.identity, lo, hi, box.to_json(), B_nu, approaches, cs, variant, arithmetic, recipe,
                       budget, seed)

    def get(self, job):
        return self.done.get(self.key(job)) if self.path is not None else None

    def put(self, job, cert) -> None:
        if self.path is None:
            return
        from .box_store import append

        append(self.path, self.key(job), cert.to_json())


def _boxes_here(model: str, jobs, B_nu, approaches, cs, variant, recipe, seed, progress, on_box,
                arithmetic: str = "exact", store: _Store | None = None) -> list:
    """Every box of ``jobs`` certified in this process, one after the other (each kept in ``store``
    as it finishes)."""
    certs = []
    for i, job in enumerate(jobs):
        lo, hi, _, box, budget = job
        if on_box is not None:
            on_box(i, len(jobs), lo, hi)
        cert = certify(model, box.centre, B_nu, approaches, cs, variant, budget=budget, recipe=recipe, box=box,
                       progress=progress, seed=seed, arithmetic=arithmetic)
        if store is not None:
            store.put(job, cert)
        certs.append(cert)
    return certs


def certify_box_task(model: str, plant_spec: str, box_json: dict, B_nu: float, approaches, cs, variant: str,
                     budget: Budget, recipe: Recipe | None, seed, arithmetic: str = "exact") -> Certificate:
    """One family box as a Dask task: :func:`.certificate.certify` of the box (its centre plant
    ``plant_spec`` and ``box_json``, :meth:`.recipe.PlantBox.to_json`), silent, its cells
    evaluated in this (the worker's) process."""
    from ..plants import from_spec
    from ..scheduler import quiet_worker

    plant = from_spec(plant_spec)
    with quiet_worker():  # a worker's profiler and monitors off while the box runs: a plain process's time
        return certify(model, plant, B_nu, tuple(approaches), list(cs), variant, budget=budget, recipe=recipe,
                       box=PlantBox.from_json(plant, box_json), progress=None, seed=seed, arithmetic=arithmetic)


def _boxes_on_dask(scheduler, model: str, jobs, B_nu, approaches, cs, variant, recipe, seed, on_box,
                   arithmetic: str = "exact", store: _Store | None = None) -> list:
    """Every box of ``jobs`` as one task on ``scheduler``, results in box order (``on_box`` is
    called as each is waited for); a box whose worker read another checkpoint is refused."""
    from ..operator.io import weights_sha256
    from ..plants import to_spec
    from ..scheduler import connect

    sha = weights_sha256(model)
    client, owned = connect(scheduler)
    try:
        futures = [client.submit(certify_box_task, model, to_spec(box.centre), box.to_json(), B_nu, tuple(approaches),
                                 list(cs), variant, budget, recipe, seed, arithmetic, pure=False)
                   for lo, hi, _, box, budget in jobs]
        out = []
        for i, ((lo, hi, *_), fut) in enumerate(zip(jobs, futures)):
            if on_box is not None:
                on_box(i, len(jobs), lo, hi)
            try:
                c = fut.result()
            except InputError:
                raise
            except Exception as exc:  # KilledWorker, CommClosedError, a worker that cannot read MODEL ...
                raise RuntimeError(f"family box [{lo:g}, {hi:g}] failed on the Dask cluster: "
                                   f"{type(exc).__name__}: {exc}") from exc
            if c.provenance["model_sha256"] != sha:
                raise InputError(f"--scheduler: the worker that certified the box [{lo:g}, {hi:g}] read another "
                                 f"checkpoint at {model!r} (weights sha256 {c.provenance['model_sha256'][:12]}…, "
                                 f"here {sha[:12]}…); give the workers the same file")
            if store is not None:
                store.put(jobs[i], c)
            out.append(c)
    finally:
        if owned:
            client.close()
    return out


def recertify_family(cert: dict, *, cert_path=None, progress=None, scheduler=None,
                     partitions: list | None = None, on_box=None) -> FamilyCertificate:
    """Re-run a family certificate (format 6, kind family: read older files with
    :func:`.check.read_certificate`) from the inputs it records (``partitions``: per box, the
    partition to replay)."""
    from ..schemas import validate

    validate(cert, "certificate", "family certificate" if cert_path is None else f"family certificate {cert_path}")
    fam = FamilyRange.from_json(cert["family"])
    inp = cert["command_inputs"]
    return certify_family(str(model_path_of(cert, cert_path)), fam, inp["B_nu"], boxes=inp["boxes"],
                          approaches=tuple(inp["approaches"]), cs=inp["cs"], variant=inp["variant"],
                          budget=Budget.from_json(inp["budget"], "command_inputs.budget"),
                          recipe=Recipe.from_json(inp["recipe"], "command_inputs.recipe"), progress=progress,
                          seed=inp["seed"], spot_checks=inp["spot_checks"], scheduler=scheduler,
                          partitions=partitions, on_box=on_box,
                          spot_checks_per_box=inp.get("spot_checks_per_box", False),
                          arithmetic=inp.get("arithmetic", "exact"))


def family_curve(cert: dict) -> list[dict]:
    """Per box of a family certificate's JSON (boxes in format 6, as :func:`.check.read_certificate`
    gives them): the range, per approach the best row's c, ε* and certified Ω₀ (``eps_star``,
    ``Omega0_certified``: ``{value, log10}``, None if none) and the sum's certified [lower, upper]
    — what the report plots against γ."""
    rows = []
    for i, b in enumerate(cert["boxes"]):
        c = b["certificate"]
        if c.get("format_version") != FORMAT_VERSION:
            raise InputError(f"family_curve: boxes[{i}].certificate is format {c.get('format_version')!r}, not "
                             f"{FORMAT_VERSION}: read the file with workbench.certify.check.read_certificate "
                             "(it migrates formats 2 to 5)")
        for a in ("full-kernel", "gain-only"):
            best = (c.get("best") or {}).get(a)
            if best and a in c["sums"]:
                rows.append({"range": b["range"], "approach": a, "eps_star": best["eps_star"],
                             "Omega0_certified": best["Omega0_certified"], "c": best["c"],
                             "lower": c["sums"][a]["lower"], "upper": c["sums"][a]["upper"], "verdict": best["verdict"]})
    return rows


__all__ = ["FamilyBox", "FamilyCertificate", "certify_family", "family_curve", "family_verdict", "recertify_family",
           "spot_gammas"]
del math
