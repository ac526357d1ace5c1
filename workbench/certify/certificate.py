"""Certify a trained DeepONet against ε*(c) of Theorems 3 and 5, soundly.

Theorem 3 (`theorem:loc_stability_base`, full-kernel) and Theorem 5
(`theorem:loc_stability_base_exact_k`, gain-only) guarantee local exponential stability of
the closed loop with the network's gain if, over (x, ν) ∈ [0, 1] × [-B_ν, B_ν],

    full-kernel:  sup (|k̃| + |k̃_ν| + |k̃_x| + |k̃_xν|) < ε*(c)      (eq. `khat_property`)
    gain-only:    sup (|k̃| + |k̃_ν|) < ε*(c)                         (Theorem 4 `theorem:NO_k_weak`)

with k̃ = k − k̂, and then Ω(u₀) ≤ Ω₀(c) is the certified region.  Every number behind a
verdict is an enclosure:

1. B̆ = (B_β, B_βν, B_βx, B_βxν): guaranteed upper bounds by Arb branch and bound over
   boxes (:func:`.search.beta_sups.rigorous_bounds`).  Any upper bounds are valid hypotheses
   of the theorems, so ε*(c) evaluated at them (the constants engine, Arb balls) is a
   certified ε* for this plant.
2. The true kernel and its derivatives: :mod:`.enclose.kernel` (proved error bounds).
3. The network and its derivatives: :mod:`.enclose.network` (interval Taylor mode, rounding
   covered).
4. The sups: :mod:`.search.branch_bound` (rigorous lower and upper bounds, refined by branch and bound).
5. Under ``tightened``, every sup the chain uses is an enclosure too: sup|k|, |k_ν|, |k_x|,
   |k_xν| are upper bounds from (2) on the same partition (network = 0), and l = -β
   (`lemma_l_bound`: the gain-only l of the exact kernel) gives sup|l| = B_β, sup|l_ν| = B_βν.

Verdict per (approach, c): PASS if the sum's upper bound < the lower end of ε*'s ball,
FAIL if its lower bound ≥ the upper end, UNDECIDED otherwise; a chain whose precondition
fails (no ε* exists at that c) is FAIL with the reason.  ``margin_decades`` =
log10 ε* − log10 upper (> 0: room to spare; a FAIL row's is log10 ε* − log10 lower, < 0).
ReLU networks: ∂_x∂_ν k̂ is zero almost everywhere plus jumps, so the full-kernel condition is
refused; the gain-only one is bounded through Clarke-Jacobian enclosures and flagged (the
theorems assume a C¹ gain).

:func:`certify` runs these as named steps — :func:`settings` (the inputs checked, the recipe
applied to the network), :func:`enclosures` (1–3 and 5), :func:`chain_constants` (ε*(c)),
:func:`search_sups` (4), :func:`verdicts`, :func:`provenance` — with the choices that change the
bounds in one :class:`.recipe.Recipe`, the work in a :class:`.recipe.Budget` and the plants in a
:class:`.recipe.PlantBox`, all three recorded in the certificate (docs/recipe.md).
"""

from __future__ import annotations

import math
import pathlib
import platform
import time
from dataclasses import dataclass, field

import flint

from ..balls import decide_less, enclosure_strings, log10_of
from ..bounds import FUNCTION_BOUNDS, FUNCTIONS
from ..constants import Quantity, constants
from ..constants.chain import APPROACHES, VARIANTS
from ..errors import InputError
from ..plants import Plant, to_spec
from ..verdict import Verdict, best
from .enclose.kernel_provider import kernel_provider_for
from .enclose.network.provider import NetworkProvider
from .float_error import ARITHMETICS, EXACT
from .recipe import QUICK_RATIO, QUICK_SECONDS, QUICK_START, REPLAY_SECONDS, Budget, PlantBox, Recipe
from .search.branch_bound import SupBounds, sup_bounds
from .search.cells import SUMS, TERMS, ZeroProvider
from .search.runners import ProviderSpec, dask_runners
from .sharp import region as _sharp_region


# 2: `model` relative to the certificate's folder; `model_identity` (weights + architecture).
# 3: the one vocabulary (docs/vocabulary.md): rows' eps_star, Omega0, Omega0_certified as {value, log10};
#    beta_bounds keyed B_beta, B_beta_nu, B_beta_x, B_beta_xnu (format 2 is read through
#    check.migrate_certificate_v2)
# 4: command_inputs.recipe, .budget and .box, one object each (.recipe), in place of the scattered
#    ratio, max_seconds, start, stop_when_decided, search, linear_jet, ... (format 3 is read through
#    check.migrate_certificate_v3)
# 5: variant "sharp" (Lemma S, docs/sharp_roa.md): command_inputs.sharp {eta, t_cells} and a per_c
#    row's "sharp" {b, eta, t_cells, eps_bracket, eps, level, kappa, binding}; nothing else changes
#    (format 4 is read through check.migrate_certificate_v4)
FORMAT_VERSION = 6  # 6: one format for both kinds, single and family (5: no kind; check.migrate_certificate_v5)
C_MIN = {"full-kernel": 0.0, "gain-only": 1.0}  # gain-only needs c ≥ 1 (Lemma 9 `lemma:loc_exp_stability_target_pbc`)
SHARP = "sharp"  # Lemma S (docs/sharp_roa.md): any c > 0 for both approaches
SHARP_ETA, SHARP_T_CELLS, SHARP_C_MAX = _sharp_region.DEFAULT_ETA, _sharp_region.DEFAULT_T_CELLS, _sharp_region.C_MAX
CERTIFY_VARIANTS = VARIANTS + (SHARP,)
MAX_CS = 1000  # c values per certificate (each costs one Arb evaluation of the chain per approach)
# certify --quick: a first look (coarse start, loose ratio, short budget; verdicts stay sound, bounds looser)
QUICK_SETTINGS = {"ratio": QUICK_RATIO, "max_seconds": QUICK_SECONDS, "start": QUICK_START}

@dataclass(frozen=True)
class PerC:
    """The verdict of one (approach, c).

    ``eps_star`` and ``Omega0`` are ε*(c) and Ω₀(c) (:class:`~workbench.constants.Quantity`: the
    ball's midpoint as a decimal string and its log10); ``eps_star_enclosure`` the ends of ε*'s
    ball; ``Omega0_certified`` the lower end of Ω₀'s ball, the certified region Ω(u₀) ≤ it.  A
    chain that fails at this c has none of them (``Quantity.none()``, JSON ``null``).
    """

    approach: str
    c: float
    eps_star: Quantity
    eps_star_enclosure: tuple[str, str] | None
    Omega0: Quantity
    Omega0_certified: Quantity
    verdict: Verdict
    margin_decades: float | None
    reason: str = ""
    sharp: dict | None = None  # variant sharp: Lemma S's (b, η, t-cells, ε bracket, ε used, level, κ, binding)

    def _deprecated(self, old: str, new: str):
        import warnings

        warnings.warn(f"PerC.{old} is deprecated: use PerC.{new} (certificate format 3)", DeprecationWarning,
                      stacklevel=3)

    @property
    def eps_star_log10(self) -> float | None:
        """Deprecated alias of ``eps_star.log10`` (None for no ε*), the name of certificate format 2."""
        self._deprecated("eps_star_log10", "eps_star.log10")
        return self.eps_star.log10 if math.isfinite(self.eps_star.log10) else None

    @property
    def Omega0_log10(self) -> float | None:
        """Deprecated alias of ``Omega0.log10`` (None for no Ω₀)."""
        self._deprecated("Omega0_log10", "Omega0.log10")
        return self.Omega0.log10 if math.isfinite(self.Omega0.log10) else None

    @property
    def Omega0_lower(self) -> str | None:
        """Deprecated alias of ``Omega0_certified.value`` (None for no Ω₀)."""
        self._deprecated("Omega0_lower", "Omega0_certified.value")
        return self.Omega0_certified.value if math.isfinite(self.Omega0_certified.log10) else None

    def to_json(self) -> dict:
        return {"c": self.c, "approach": self.approach, "eps_star": self.eps_star.to_json(),
                "eps_star_enclosure": list(self.eps_star_enclosure) if self.eps_star_enclosure else None,
                "Omega0": self.Omega0.to_json(), "Omega0_certified": self.Omega0_certified.to_json(),
                "verdict": str(self.verdict), "margin_decades": self.margin_decades, "reason": self.reason} \
            | ({"sharp": self.sharp} if self.sharp is not None else {})


@dataclass(frozen=True)
class Certificate:
    """A network's certificate on one plant and scheduling range (see the module docstring)."""

    verdict: Verdict
    bounds: SupBounds
    per_c: tuple[PerC, ...]
    best: dict  # approach → PerC with the largest margin (or None)
    approaches: tuple[str, ...]
    variant: str
    B_nu: float
    beta_bounds: dict  # B_beta, B_beta_nu, B_beta_x, B_beta_xnu → {lower, upper} (floats), upper_decimal (used)
    tightened_sups: dict | None
    provenance: dict
    notes: tuple[str, ...] = ()
    seconds: float = 0.0
    refused: dict = field(default_factory=dict)  # approach → reason
    rounding: dict | None = None  # arithmetic float32/float64: the rounding allowance (:mod:`.float_error`)

    @property
    def exit_code(self) -> int:
        return self.verdict.exit_code

    def __repr__(self) -> str:  # short: verdict, settings and the best row per approach (issue 23)
        best = "; ".join(f"{a}: {p.verdict} at c={p.c:g}" + (f", margin {p.margin_decades:.3g} decades"
                                                              if p.margin_decades is not None else "")
                         for a, p in self.best.items() if p is not None)
        return (f"Certificate({self.verdict}, approaches={self.approaches}, variant={self.variant!r}, "
                f"B_nu={self.B_nu:g}, cells={self.bounds.cells}, seconds={self.seconds:.1f}"
                f"{', best: ' + best if best else ''}{', refused: ' + ', '.join(self.refused) if self.refused else ''})")

    def to_json(self) -> dict:
        terms = {t: b.to_json() for t, b in self.bounds.terms.items()}
        sums = {s: b.to_json() for s, b in self.bounds.sums.items()}
        return {
            "verdict": str(self.verdict),
            "approaches": list(self.approaches),
            "variant": self.variant,
            "B_nu": self.B_nu,
            "terms": terms,
            "sums": sums,
            "per_c": [p.to_json() for p in self.per_c],
            "best": {a: (p.to_json() if p else None) for a, p in self.best.items()},
            "refused": dict(self.refused),
            "beta_bounds": self.beta_bounds,
            "tightened_sups": self.tightened_sups,
            "branch_and_bound": {"cells": self.bounds.cells, "converged": self.bounds.converged,
                                 "taylor_order": self.bounds.taylor_order, "rounds": list(self.bounds.rounds),
                                 "stopped": self.bounds.stopped,
                                 "seconds": self.bounds.seconds},
            "notes": list(self.notes),
            "seconds": self.seconds,
            **({"rounding": self.rounding} if self.rounding is not None else {}),
            **self.provenance,
        }


def _check_cs(approach: str, cs, variant: str = "printed") -> list[float]:
    out = []
    for c in cs:
        try:
            v = float(c)
        except (TypeError, ValueError):
            raise InputError(f"c must be positive numbers, got {c!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise InputError(f"c must be positive and finite, got {c!r}")
        if variant == SHARP and v > SHARP_C_MAX:
            raise InputError(f"c = {v:g}: variant sharp takes c ≤ {SHARP_C_MAX:g} (Lemma S's weights e^(cx) stay in "
                             "double range; its region is ~10^-125 there already)")
        if variant != SHARP and v < C_MIN[approach]:
            raise InputError(f"c = {v:g} is outside the {approach} approach's domain: it needs c ≥ {C_MIN[approach]:g} "
                             "(Lemma 9 `lemma:loc_exp_stability_target_pbc`)")
        out.append(v)
    if not out:
        raise InputError("cs must list at least one c")
    if len(out) > MAX_CS:
        raise InputError(f"cs: at most {MAX_CS} values of c, got {len(out)}")
    return out


def training_nu_range(model) -> tuple[float, float] | None:
    """The ν-range the model was trained on, from its sidecar (None if not recorded)."""
    meta = model.metadata or {}
    for path in (("training_ranges", "nu"), ("data", "config", "nu_range"), ("training", "nu_range"), ("nu_range",)):
        d = meta
        for k in path:
            d = d.get(k) if isinstance(d, dict) else None
        if isinstance(d, (list, tuple)) and len(d) == 2:
            return float(d[0]), float(d[1])
    return None


def sum_verdict(upper: float, lower: float, eps) -> tuple[Verdict, float]:
    """The verdict of a sum with bounds lower ≤ sup ≤ upper (floats) against the ε* ball ``eps``.

    PASS iff upper < every point of the ball (the sum is certainly below ε*); FAIL iff
    lower ≥ every point of it (certainly not below); UNDECIDED otherwise (the bounds or the
    ball straddle).  The margin is log10 ε* − log10 upper (log10 lower for a FAIL), in decades.
    """
    up = flint.arb(upper)
    lo = flint.arb(lower)
    if decide_less(up, eps) is True:
        v = Verdict.PASS
    elif decide_less(lo, eps) is False:
        v = Verdict.FAIL
    else:
        v = Verdict.UNDECIDED
    ref = upper if v is not Verdict.FAIL else max(lower, 1e-300)
    margin = log10_of(eps) - math.log10(max(ref, 1e-300))
    return v, margin


_verdict = sum_verdict  # the name used inside this module


def _row(approach: str, c: float, r, lower: float, upper: float, undecided_reason: str = "") -> PerC:
    """The verdict of one (approach, c) from the constants ``r`` and the sum's [lower, upper]
    (upper = inf: no sound upper bound, only FAIL can be decided)."""
    if r.failure is not None:
        none = Quantity.none()
        return PerC(approach, c, none, None, none, none, Verdict.FAIL, None, f"no ε* at this c: {r.failure.message()}")
    eps = r.ball("eps_star")
    v, margin = _verdict(upper, lower, eps)
    margin, reason = _without_upper(v, upper, margin, undecided_reason)
    return PerC(approach, c, Quantity.of(r.eps_star), enclosure_strings(eps), Quantity.of(r.Omega0),
                Quantity.of_decimal(enclosure_strings(r.ball("Omega0"))[0]), v, margin, reason)


def _without_upper(v: Verdict, upper: float, margin, undecided_reason: str) -> tuple:
    """(margin, reason) of a row whose sum may have no upper bound (upper = inf: a refused
    approach): UNDECIDED has no margin and the refusal's reason; FAIL says it came from the lower
    bound alone."""
    if v is Verdict.UNDECIDED and not math.isfinite(upper):
        return None, undecided_reason
    if v is Verdict.FAIL and not math.isfinite(upper):
        return margin, "lower bound only: already |k̃| + |k̃_ν| ≥ ε*"
    return margin, ""


def verdict_rows(consts: dict, sums: dict, refused: dict) -> list[PerC]:
    """The per-(approach, c) verdicts from the constants ``consts`` ({(approach, c): result}, in
    order) and each approach's sum bounds ``sums`` ({approach: (lower, upper)}).  A refused
    approach (a ReLU network's full-kernel sum) has no upper bound; its lower bound is the
    gain-only sum's, so only FAIL can be decided."""
    rows = []
    for (a, c), r in consts.items():
        if a in refused:
            rows.append(_row(a, c, r, sums["gain-only"][0], math.inf, refused[a]))
        else:
            rows.append(_row(a, c, r, *sums[a]))
    return rows


def best_rows(per_c, approaches, refused, by_region: bool = False) -> dict:
    """Per approach, the row that decides its verdict: among the rows whose verdict is the
    approach's (:func:`workbench.verdict.best` of its rows: PASS if one passes, else UNDECIDED if
    one is undecided), the one with the largest margin (None for a refused approach or no
    margin).  The verdict comes first because margins are not comparable across verdicts: a
    FAIL row's margin is measured from the lower bound, the others' from the upper, so a FAIL at
    the c of the smallest ε* could out-score every UNDECIDED row and be shown as "best" of an
    UNDECIDED box (it was, on γ ∈ [7.75, 8]: FAIL at c = 8.78 reported beside ε* = 6.0e-4 at
    c = 1.72).  ``by_region`` (variant sharp): among PASS rows, the one with the largest certified
    Ω₀ (the region is what Lemma S's row buys; its margin is in ε, which no longer sets Ω₀)."""
    best_by = {}
    for a in approaches:
        mine = [p for p in per_c if p.approach == a]
        want = best([p.verdict for p in mine]) if mine else None
        rows = [p for p in mine if p.verdict is want and p.margin_decades is not None]
        if by_region and want is Verdict.PASS:
            best_by[a] = max(rows, key=lambda p: (p.Omega0_certified.log10, p.margin_decades)) if rows else None
        else:
            best_by[a] = max(rows, key=lambda p: p.margin_decades) if rows else None
    for a in refused:
        best_by[a] = None
    return best_by


BAR_FORMAT = "{l_bar}{bar}| {n:.0f}/{total:.0f} s{postfix}"


def bar_budget(row: dict) -> tuple:
    """(total seconds or None, tqdm bar_format, postfix tail) of a refinement round's progress
    ``row``: the time budget and the seconds left, or, for a replay (``--check``: bounded by the
    recorded partition, not by time, whose deadline is :data:`.recipe.REPLAY_SECONDS` away), the
    seconds elapsed and a word that it replays."""
    if "budget" in row:  # a row of :func:`certify`'s clock (:func:`_clocked`): the whole run's budget
        if row["budget"] is None:
            return None, "{desc}: {n:.0f} s{postfix}", "; replaying the recorded partition (no time limit)"
        left = max(0.0, float(row["budget"]) - float(row["elapsed"]))
        # (a run's last moments can pass its budget by a little; tqdm drops a total the count exceeds,
        # which its bar format cannot print)
        return round(max(float(row["budget"]), float(row["elapsed"]), 1e-9), 1), BAR_FORMAT, f"; {left:.0f} s left"
    seconds, left = float(row.get("seconds", 0.0)), float(row.get("seconds_left", 0.0))
    if left > REPLAY_SECONDS / 2:
        return None, "{desc}: {n:.0f} s{postfix}", "; replaying the recorded partition (no time limit)"
    return round(max(seconds + left, 1e-9), 1), BAR_FORMAT, f"; {left:.0f} s left"


def bar_position(row: dict) -> float:
    """Where a progress bar over :func:`bar_budget` stands for ``row``: the seconds since the run
    began (:func:`_clocked`), else since the search began."""
    return round(float(row.get("elapsed", row.get("seconds", 0.0))), 1)


def bar_text(row: dict, quantities=None) -> tuple[str, str]:
    """(description, postfix) of a progress ``row``: the cells and [lower, upper] of ``quantities``
    (default: every pair in the row) after a round; the stage and its count while the kernel's models
    for the first grid are built."""
    if "stage" in row:
        return f"certify: {row['stage']} {row['done']}/{row['total']}", ""
    quantities = [q for q, v in row.items() if isinstance(v, list) and len(v) == 2] if quantities is None else quantities
    return (f"certify {row.get('cells', '?')} cells",
            "; ".join(f"{q} [{row[q][0]:.4g}, {row[q][1]:.4g}]" for q in quantities))


def _clocked(progress, start: float, seconds: float | None):
    """``progress`` fed each row with ``elapsed`` (seconds since ``start``, the run's beginning) and
    ``budget`` (the run's seconds; None for a replay): a bar's total is the budget from the start."""
    if progress is None:
        return None

    def fed(row: dict) -> None:
        progress(dict(row, elapsed=time.perf_counter() - start, budget=seconds))
    return fed


def _stderr_is_a_terminal() -> bool:
    import sys

    try:
        return sys.stderr is not None and sys.stderr.isatty()
    except (AttributeError, ValueError):  # a replaced or closed stream
        return False


class _TerminalBar:
    """The default ``progress`` of :func:`certify` on a terminal: a tqdm bar on stderr over the
    time budget, with [lower, upper] per approach, the cell count and the seconds left."""

    def __init__(self, stream):
        self._stream, self._bar = stream, None

    @classmethod
    def when_a_terminal(cls):
        import sys

        return cls(sys.stderr) if _stderr_is_a_terminal() else None

    def __call__(self, row: dict) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=1.0, unit="s", file=self._stream, leave=False, dynamic_ncols=True,
                             bar_format=BAR_FORMAT)
        desc, parts = bar_text(row)
        total, fmt, tail = bar_budget(row)
        self._bar.bar_format, self._bar.total = fmt, total
        self._bar.set_description_str(desc)
        self._bar.set_postfix_str((parts + tail) if parts else tail.lstrip("; "))
        self._bar.update(bar_position(row) - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _progress_callback(progress):
    """``progress`` of :func:`certify` as a callable or None (``"auto"``: a bar on a terminal)."""
    if isinstance(progress, str) and progress != "auto":
        raise InputError(f"progress must be 'auto', None, False or a callable, got {progress!r}")
    if isinstance(progress, str):
        return _TerminalBar.when_a_terminal()
    if progress is not None and progress is not False and not callable(progress):
        raise InputError(f"progress must be 'auto', None, False or a callable, got {progress!r}")
    return progress or None


@dataclass(frozen=True)
class Settings:
    """Step 1 of :func:`certify`: every input, checked, and what follows from it.

    ``box`` is resolved (its route fixed for the network, :meth:`.recipe.PlantBox.resolve`); ``W``
    the enclosures' ν half-range (B_ν, or B_ν + h for the shift route); ``approaches`` those
    certified, ``refused`` {approach: reason} those that cannot be (a ReLU network's full-kernel
    sum); ``cs_by`` the c values of each approach (gain-only: c ≥ 1)."""

    model: object
    model_path: str | None
    identity: str
    sha: str | None
    plant: Plant
    box: PlantBox
    B_nu: float
    W: float
    approaches: tuple
    refused: dict
    cs: tuple
    cs_by: dict
    variant: str
    recipe: Recipe
    budget: Budget
    seed: int | None
    notes: tuple
    arithmetic: str = EXACT  # the arithmetic the network's evaluation is certified in (:mod:`.float_error`)

    @property
    def activation(self) -> str:
        return self.model.config.activation

    @property
    def terms(self) -> tuple:
        return ("k", "k_nu", "k_x", "k_xnu") if "full-kernel" in self.approaches else ("k", "k_nu")

    def provider_specs(self) -> dict:
        """The Dask workers' :class:`.search.runners.ProviderSpec` of the kernel's own sups
        ("zero") and of the network: the providers :func:`enclosures` builds here."""
        plant = to_spec(self.plant)
        box = self.box.intervals if self.box.route == "enclosed" else ()
        return {"zero": ProviderSpec.for_recipe(None, None, plant, self.W, self.recipe, box),
                "network": ProviderSpec.for_recipe(self.model_path, self.identity, plant, self.W, self.recipe, box)}


def _load_model(model, scheduler):
    """(the model, its resolved path or None, its identity, its weights' sha256 or None)."""
    from ..operator.io import load_model, network_identity, weights_sha256

    if scheduler is not None and hasattr(model, "config"):
        raise InputError("scheduler: the model must be given as a checkpoint path (the Dask workers load it "
                         "from there), not as an in-memory model")
    if hasattr(model, "config"):
        return model, None, network_identity(model), None
    path = pathlib.Path(model)
    return load_model(path), str(path.resolve()), network_identity(path), weights_sha256(path)


def _check_inputs(approaches, variant, B_nu, cs) -> tuple[tuple, float, dict]:
    """(approaches, B_ν, c values per approach), checked."""
    approaches = tuple(approaches)
    if not approaches or any(a not in APPROACHES for a in approaches):
        raise InputError(f"approaches must be a non-empty subset of {', '.join(APPROACHES)}, got {approaches!r}")
    if variant not in CERTIFY_VARIANTS:
        raise InputError(f"variant must be one of {', '.join(CERTIFY_VARIANTS)}, got {variant!r}")
    try:
        B_nu = float(B_nu)
    except (TypeError, ValueError):
        raise InputError(f"B_nu must be a positive number, got {B_nu!r}") from None
    if not (math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be positive and finite, got {B_nu!r}")
    # Lemma S has no c ≥ 1 condition: under sharp, gain-only keeps every c
    cs_by = {a: _check_cs(a, cs if a == "full-kernel" or variant == SHARP else [c for c in cs if float(c) >= 1.0] or cs,
                          variant)
             for a in approaches}
    return approaches, B_nu, cs_by


def _resolve_box(box, plant: Plant, model) -> PlantBox:
    if box is None:
        return PlantBox(plant)
    if not isinstance(box, PlantBox):
        raise InputError(f"box must be a PlantBox (workbench.certify.recipe.PlantBox.of(plant, {{name: (lo, hi)}})), "
                         f"got {type(box).__name__}")
    if box.centre != plant:
        raise InputError(f"box: its centre plant {to_spec(box.centre)} is not the plant certified, {to_spec(plant)}")
    return box.resolve(model)


def _relu_refusals(activation: str, approaches: tuple) -> tuple[tuple, dict, list]:
    """(approaches certified, {approach: reason} refused, notes) for a network of ``activation``:
    a ReLU network's ∂_x∂_ν k̂ is zero a.e. plus jumps, so its full-kernel sum has no bound."""
    if activation != "relu":
        return approaches, {}, []
    refused = {}
    if "full-kernel" in approaches:
        if approaches == ("full-kernel",):
            raise InputError("a ReLU network cannot be certified for the full-kernel approach: its ∂_x∂_ν k̂ is "
                             "zero almost everywhere plus jumps, so the C¹ accuracy of eq. `khat_property` "
                             "does not exist; use --approach gain-only or a tanh/SiLU network")
        refused["full-kernel"] = ("ReLU network: ∂_x∂_ν k̂ is zero a.e. plus jumps, the full-kernel condition "
                                  "(eq. `khat_property`) does not apply")
        approaches = tuple(a for a in approaches if a != "full-kernel")
    notes = ["ReLU network: k̂ is only Lipschitz; the gain-only bounds use Clarke-Jacobian enclosures, "
             "and Theorem 5 assumes a C¹ gain, so a PASS is flagged as outside the theorem's hypotheses"]
    return approaches, refused, notes


def settings(model, plant: Plant, B_nu, approaches, cs, variant, *, budget=None, recipe=None, box=None,
             scheduler=None, seed=None, arithmetic: str = EXACT) -> Settings:
    """Step 1: the inputs of :func:`certify`, checked; the default recipe
    (:meth:`.recipe.Recipe.default`) and budget (600 s) where none is given."""
    if arithmetic not in ARITHMETICS:
        raise InputError(f"arithmetic must be one of {', '.join(ARITHMETICS)}, got {arithmetic!r}")
    if budget is None:
        budget = Budget()
    if not isinstance(budget, Budget):
        raise InputError(f"budget must be a Budget (workbench.certify.recipe.Budget), got {type(budget).__name__}")
    if recipe is not None and not isinstance(recipe, Recipe):
        raise InputError(f"recipe must be a Recipe (workbench.certify.recipe.Recipe), got {type(recipe).__name__}")
    model, model_path, identity, sha = _load_model(model, scheduler)
    approaches, B_nu, cs_by = _check_inputs(approaches, variant, B_nu, cs)
    box = _resolve_box(box, plant, model)
    if variant == SHARP and not box.single:
        raise InputError("variant sharp certifies one plant: Lemma S's kernel scalars are enclosed for a single "
                         "plant, not over a parameter box (use --variant printed, corrected or tightened for a "
                         "family range)")
    trained = training_nu_range(model)
    if trained is not None and not (trained[0] <= -B_nu and B_nu <= trained[1]):
        raise InputError(f"B_nu = {B_nu:g}: [-B_nu, B_nu] leaves the model's training range ν ∈ "
                         f"[{trained[0]:g}, {trained[1]:g}]; certify inside it")
    activation = model.config.activation
    if recipe is None:
        recipe = Recipe.default(activation, plant, box=not box.single)
    else:
        recipe.check_applies(activation, plant)
    approaches, refused, notes = _relu_refusals(activation, approaches)
    if arithmetic != EXACT and activation not in ("tanh", "relu"):
        raise InputError(f"arithmetic {arithmetic}: the rounding analysis (workbench.certify.float_error) covers "
                         f"tanh and ReLU networks, not {activation!r}; use arithmetic exact")
    return Settings(model, model_path, identity, sha, plant, box, B_nu, box.enclosure_half_range(B_nu), approaches,
                    refused, tuple(cs), cs_by, variant, recipe, budget, seed, tuple(notes), arithmetic)


@dataclass(frozen=True)
class Enclosures:
    """Step 2 of :func:`certify`: B̆ (``beta``, :class:`.search.beta_sups.RigorousBounds`), the true
    kernel's and the network's providers, and under ``tightened`` the chain's sups of the true
    kernel (``sups``); ``notes`` to add."""

    beta: object
    kernel: object
    network: object
    sups: dict | None
    recipe: Recipe  # as applied: the kernel anchors recorded only where the kernel took them
    notes: tuple
    sharp_cells: object = None  # variant sharp: Lemma S's kernel cells (:func:`.sharp.kernel_cells`)
    rounding: object = None  # arithmetic float32/float64: the :class:`.float_error.RoundingAllowance`
    point_lowers: dict | None = None  # lower bounds at real plants and points (:func:`point_lowers`)

    @property
    def beta_json(self) -> dict:
        rb = self.beta
        return {b: {"lower": rb.sups[n].lower, "upper": rb.sups[n].upper, "upper_decimal": rb.sups[n].upper_decimal}
                for n, b in zip(FUNCTIONS, FUNCTION_BOUNDS)}


def beta_bounds(s: Settings):
    """Rigorous B̆ on [0, 1] × [-W, W], over the box's enclosed parameters
    (:func:`.range_bounds.box_beta_bounds`, the one enclosure ``workbench bounds`` reports over a range)."""
    from .range_bounds import box_beta_bounds

    return box_beta_bounds(s.box, s.B_nu, s.recipe.beta_tol)


def tightened_sups(s: Settings, kern, rb, runner) -> dict:
    """Under ``tightened``: the chain's sup|k|, |k_ν|, |k_x|, |k_xν| as rigorous upper bounds of the
    true kernel (branch and bound with the network set to 0), sup|l| = B_β and sup|l_ν| = B_βν
    (l = -β for the exact kernel, Lemma 7 `lemma_l_bound`)."""
    ks = sup_bounds(kern, ZeroProvider(), (-s.W, s.W), taylor_order=2, terms=tuple(TERMS), sums={},
                    start=s.recipe.start, ratio=1.01, local_search=False, max_seconds=s.budget.kernel_sup_seconds(),
                    runner=runner)
    sups = {t: ks.terms[t].upper for t in TERMS}
    sups["l"] = rb.sups["beta"].upper  # l = -β for the exact kernel (Lemma 7 `lemma_l_bound`)
    sups["l_nu"] = rb.sups["beta_nu"].upper
    return sups


SHARP_NOTE = ("sharp: ε*(c) is Lemma S's threshold (docs/sharp_roa.md) at the b best for the exact kernel at "
              "this c, bracketed in Arb [ε_lo, ε_hi]; a PASS row's Omega0 is Lemma S's certified region at ε = "
              "the sum's certified upper bound (this network's region), other rows have none")
TIGHTENED_NOTE = ("tightened: sup|k|, |k_ν|, |k_x|, |k_xν| are rigorous upper bounds of the true kernel "
                  "(branch and bound with the network set to 0); sup|l| = B_β, sup|l_ν| = B_βν (l = -β)")


def rounding(s: Settings, net):
    """Under a float arithmetic: the network's rounding allowance E_q over the enclosure's range
    (:func:`.float_error.allowance`); None for exact arithmetic."""
    if s.arithmetic == EXACT:
        return None
    from .float_error import allowance

    return allowance(s.model, net.family, net.params, s.W, s.arithmetic, quantities=s.terms)


def point_lowers(s: Settings, kern) -> dict | None:
    """Lower bounds from real plants and points, {quantity: (value, (x, ν), parameters)}: on an
    enclosed parameter box, at the box's probe plants (:func:`.box_lower.box_lowers`: the box's own
    enclosures give 0 there); under a float arithmetic, the network's real evaluations in the format
    (:func:`.float_error.deployed_lower`, the centre plant); None otherwise (the search's lowers)."""
    sums = {a: SUMS[a] for a in s.approaches}
    if not s.box.single and s.box.route == "enclosed":
        from .box_lower import box_lowers

        return box_lowers(s.model, s.box, s.B_nu, s.recipe, s.terms, sums, s.arithmetic)
    if s.arithmetic == EXACT:
        return None
    from .float_error import deployed_lower

    return {q: (v, at, {}) for q, (v, at) in
            deployed_lower(s.model, s.plant, kern, s.B_nu, s.arithmetic, terms=s.terms, sums=sums).items()}


def lowers_note(s: Settings, lowers: dict | None) -> tuple:
    if not lowers or s.box.single or s.box.route != "enclosed":
        return ()
    parts = []
    for q in list(s.approaches) + list(s.terms):
        if q in lowers:
            v, (x, nu), params = lowers[q]
            where = ", ".join(f"{k} = {val:.12g}" for k, val in params.items()) or "the box's centre"
            parts.append(f"{q} ≥ {v:.4g} at {where}, (x, ν) = ({x:.4g}, {nu:.4g})")
    return ("lower bounds on the box from real plants inside it (its centre and each parameter's ends, "
            "workbench.certify.box_lower): " + "; ".join(parts),)


def arithmetic_note(s: Settings, allow) -> tuple:
    if allow is None:
        return ()
    from .float_error import EVALUATION

    each = ", ".join(f"{q} {v:.3g}" for q, v in allow.allowance.items())
    return (f"arithmetic {s.arithmetic}: every bound is of the network as run in {s.arithmetic} ({EVALUATION}); "
            f"each term's upper adds the rigorous rounding allowance ({each}; worst-case forward error "
            "analysis, workbench.certify.float_error) and its lower is from real evaluations in "
            f"{s.arithmetic} or the exact network's lower minus the allowance",)


def enclosures(s: Settings, runners: dict) -> Enclosures:
    """Step 2: B̆, the true kernel and the network, each built from the recipe and the box by its
    own enclosure module (:func:`.enclose.kernel_provider.kernel_provider_for`,
    :meth:`.enclose.network.provider.NetworkProvider.for_recipe`), the tightened chain's
    kernel sups, and under a float arithmetic the network's rounding allowance (:func:`rounding`)."""
    rb = beta_bounds(s)
    kern = kernel_provider_for(s.box, s.W, s.recipe)
    net = NetworkProvider.for_recipe(s.model, s.box, s.recipe)
    allow = rounding(s, net)
    lowers = point_lowers(s, kern)
    fl = {"rounding": allow, "point_lowers": lowers}
    notes = arithmetic_note(s, allow) + lowers_note(s, lowers)
    # the anchors are ignored where β's enclosure covers too few ν-orders (the general path): the
    # certificate records the recipe as applied, which replays the same
    applied = s.recipe.replace(kernel_anchor_spacing=kern.anchor_spacing)
    if s.variant == SHARP:
        from .sharp import kernel_cells

        return Enclosures(rb, kern, net, None, applied, (SHARP_NOTE, *notes), kernel_cells(s.plant, s.B_nu), **fl)
    if s.variant != "tightened":
        return Enclosures(rb, kern, net, None, applied, notes, **fl)
    return Enclosures(rb, kern, net, tightened_sups(s, kern, rb, runners.get("zero")), applied,
                      (TIGHTENED_NOTE, *notes), **fl)


def allowance_by_quantity(enc: Enclosures) -> dict:
    """{term or approach: its rounding allowance} (a sum's: Σ of its terms'), {} for exact arithmetic."""
    if enc.rounding is None:
        return {}
    E = dict(enc.rounding.allowance)
    return E | {a: sum(E[t] for t in ts) for a, ts in SUMS.items() if all(t in E for t in ts)}


def deployed_summary(enc: Enclosures, summary: dict) -> dict:
    """The search's {quantity: (lower, upper)} as bounds of the deployed network under a float
    arithmetic (upper + allowance, lower ≥ the real-float lower; :func:`.float_error.deployed_bounds`'s
    rule), unchanged for exact arithmetic: what the verdict search steers by."""
    if enc.rounding is None and not enc.point_lowers:
        return summary
    E = allowance_by_quantity(enc)
    out = {}
    for q, (lo, up) in summary.items():
        e = E.get(q, 0.0)
        real = (enc.point_lowers or {}).get(q, (0.0, None))[0]
        out[q] = (max(real, lo - e, 0.0), up + e)
    return out


def chain_constants(s: Settings, enc: Enclosures) -> dict:
    """Step 3: ε*(c) and Ω₀(c) of each (approach, c) from the constants engine at B̆'s upper
    decimals (Arb balls): {(approach, c): (result, ε* ball or None where the chain fails)}; a
    refused approach's rows too (its FAIL can still be decided from the gain-only lower bound)."""
    if s.variant == SHARP:
        return _sharp_chain(s, enc)
    bounds = enc.beta.upper_strings
    out = {}
    for a in s.approaches:
        for c in s.cs_by[a]:
            r = constants(a, c, bounds, repr(s.B_nu), s.variant, enc.sups)
            out[(a, c)] = (r, None if r.failure is not None else r.ball("eps_star"))
    for a in s.refused:
        for c in _check_cs(a, s.cs):
            out[(a, c)] = (constants(a, c, bounds, repr(s.B_nu), s.variant, enc.sups), None)
    return out


def _sharp_chain(s: Settings, enc: Enclosures) -> dict:
    """Step 3 under ``sharp``: {(approach, c): (Lemma S's threshold, its ε ball or None)}
    (:func:`.sharp.chain.threshold`); a refused approach's rows too."""
    from .sharp.chain import threshold

    out = {}
    keys = [(a, c) for a in s.approaches for c in s.cs_by[a]] + [(a, c) for a in s.refused
                                                                   for c in _check_cs(a, s.cs, SHARP)]
    for a, c in _sharp_bar(keys):
        th = threshold(enc.sharp_cells, a, c, SHARP_ETA, SHARP_T_CELLS)
        out[(a, c)] = (th, None if th.failure is not None or a in s.refused else th.ball())
    return out


def _sharp_bar(keys: list):
    """``keys`` through a tqdm bar on stderr when it is a terminal (about 0.7 s per (approach, c))."""
    import sys

    from tqdm import tqdm

    return tqdm(keys, desc="sharp: Lemma S's ε* per (approach, c)", file=sys.stderr, leave=False,
                disable=not _stderr_is_a_terminal())


def _sharp_row(cells, approach: str, c: float, th, lower: float, upper: float, undecided_reason: str = "") -> PerC:
    """The row of one (approach, c) under ``sharp`` (:mod:`.sharp.chain`): the verdict against
    the bracket [ε_lo, ε_hi]; a PASS row's region is Lemma S at ε = ``upper`` in Arb (if that is
    not certified after all, the row is UNDECIDED: never seen, since the level is non-increasing
    in ε)."""
    from .sharp.chain import region_at

    info = {"b": th.b, "eta": th.eta, "t_cells": th.t_cells,
            "eps_bracket": [th.eps_lo, th.eps_hi] if math.isfinite(th.eps_hi) else [th.eps_lo, None],
            "Omega0_exact_kernel": th.Omega0_exact_kernel.to_json(), "eps": None, "level": None, "kappa": None,
            "binding": None}
    none = Quantity.none()
    if th.failure is not None:  # a FAIL unless the sum could lie below the tiny ε_hi of an exact-kernel-only c
        v = Verdict.UNDECIDED if lower < th.eps_hi else Verdict.FAIL
        return PerC(approach, c, none, None, none, none, v, None, f"no ε* at this c: {th.failure}", info)
    eps = th.ball()
    v, _ = _verdict(upper, lower, eps)
    # the margin from the bracket's certified end (ε_lo; a FAIL's from ε_hi), not the ball's midpoint
    if v is Verdict.FAIL:
        margin = math.log10(th.eps_hi) - math.log10(max(lower, 1e-300))
    else:
        margin = math.log10(max(th.eps_lo, 1e-300)) - math.log10(max(upper, 1e-300))
    margin, reason = _without_upper(v, upper, margin, undecided_reason)
    Om = none
    if v is Verdict.PASS:
        region = region_at(cells, th, upper)
        if region.certified:
            Om = region.Omega0
            info |= {"eps": upper, "level": region.level.to_json(), "kappa": region.kappa, "binding": region.binding}
        else:
            v, reason = Verdict.UNDECIDED, f"Lemma S certifies no region at ε = {upper!r} (the sum's upper bound)"
    return PerC(approach, c, Quantity.of_decimal(_decimal_down(th.eps_lo)), enclosure_strings(eps), Om, Om, v,
                margin, reason, info)


def _decimal_down(v: float) -> str:
    from .arith.arb_float import decimal_down

    return decimal_down(v, 17)


def all_decided(chain: dict, approaches, summary: dict) -> bool:
    """The verdict search's stop: some c passes for every approach, or no verdict is undecided."""
    passing = {a: False for a in approaches}
    undecided = False
    for (a, c), (_, eps) in chain.items():
        if eps is None or a not in passing:
            continue
        lo, up = summary[a]
        v, _ = _verdict(up, lo, eps)
        passing[a] |= v is Verdict.PASS
        undecided |= v is Verdict.UNDECIDED
    return all(passing.values()) or not undecided


def verdict_targets(chain: dict, approaches, summary: dict) -> dict:
    """The verdict search's steer: per approach not yet passing, the largest ε* lower end among its
    undecided c — what the sum's upper bound must get below (a steer, not a verdict)."""
    out = {}
    for a in approaches:
        lo, up = summary[a]
        rows = [(eps, _verdict(up, lo, eps)[0]) for (b, c), (_, eps) in chain.items() if b == a and eps is not None]
        if any(v is Verdict.PASS for _, v in rows):
            continue
        open_los = [float(eps.lower()) for eps, v in rows if v is Verdict.UNDECIDED]
        if open_los:
            out[a] = max(open_los)
    return out


def search_sups(s: Settings, enc: Enclosures, chain: dict, runner, bar, deadline: float | None = None,
                start: float | None = None) -> SupBounds:
    """Step 4: the sups of the error terms and sums by branch and bound (:mod:`.search`), refined
    until every verdict is decided (``stop_when_decided``), or to ``ratio``, or to the budget:
    ``deadline`` the run's (:meth:`.recipe.Budget.deadline`), ``bar`` fed the run's clock from
    ``start`` (:func:`_clocked`)."""
    r = s.recipe
    live = {key: v for key, v in chain.items() if key[0] in s.approaches}
    E = allowance_by_quantity(enc)

    def targets(m):  # the sum's upper must get below ε* less the rounding allowance (none left: no steer)
        out = {a: t - E.get(a, 0.0) for a, t in verdict_targets(live, s.approaches, deployed_summary(enc, m)).items()}
        return {a: t for a, t in out.items() if t > 0}

    def decided(m):  # every verdict decided, or (float arithmetic) no c can pass: the allowance alone is ≥ ε*
        if all_decided(live, s.approaches, deployed_summary(enc, m)):
            return True
        return bool(E) and all(all(eps is None or float(eps.upper()) <= E[a] for (b, _), (_, eps) in live.items()
                                   if b == a) for a in s.approaches)

    try:
        sb = sup_bounds(enc.kernel, enc.network, (-s.W, s.W), taylor_order=r.cell_orders(s.activation),
                          terms=s.terms, sums={a: SUMS[a] for a in s.approaches}, start=r.start, ratio=r.ratio,
                          stop_when=decided if r.stop_when_decided else None,
                          progress=_clocked(bar, time.perf_counter() if start is None else start,
                                            None if s.budget.partition is not None else s.budget.seconds),
                          targets=targets if r.search == "verdict" else None,
                          batch_leaves=r.batch_leaves, adaptive_uniform=r.batch_leaves, precise_leaves=r.precise_centres,
                          runner=runner, **s.budget.search_limits(deadline))
    finally:
        if isinstance(bar, _TerminalBar):
            bar.close()
    if enc.rounding is None and not enc.point_lowers:
        return sb
    from .float_error import deployed_bounds

    return deployed_bounds(sb, enc.rounding, enc.point_lowers or {}, {a: SUMS[a] for a in sb.sums})


def verdicts(s: Settings, chain: dict, sb: SupBounds, enc: Enclosures | None = None) -> tuple[list, dict, Verdict]:
    """Step 5: the rows per (approach, c), the row that decides each approach, and the overall verdict."""
    sums = {a: (b.lower, b.upper) for a, b in sb.sums.items()}
    if s.variant == SHARP:
        per_c = [_sharp_row(enc.sharp_cells, a, c, th, sums["gain-only"][0], math.inf, s.refused[a])
                 if a in s.refused else _sharp_row(enc.sharp_cells, a, c, th, *sums[a])
                 for (a, c), (th, _) in chain.items()]
    else:
        per_c = verdict_rows({key: r for key, (r, _) in chain.items()}, sums, s.refused)
    overall = best([p.verdict for p in per_c]) if per_c else Verdict.UNDECIDED
    return per_c, best_rows(per_c, s.approaches, s.refused, by_region=s.variant == SHARP), overall


def _box_note(s: Settings) -> tuple:
    if s.box.route != "shift":
        return ()
    (name, _, _), = s.box.intervals
    g0, h = dict(s.plant.params)[name], s.box.half_width
    return (f"family box: every plant with {name} in [{g0 - h:.17g}, {g0 + h:.17g}]; β, k and k̂ depend on it through "
            f"(parameter + ν) only, so B̆, the kernel and the network are enclosed on |ν'| ≤ B_ν + h = {s.W:.17g} "
            f"(exactly the box) and the constants use B_ν = {s.B_nu:g}",)


def provenance(s: Settings, enc: Enclosures) -> dict:
    """What the certificate records of its inputs: the network's identity, the plant, the
    versions, and ``command_inputs`` (B_ν, approaches, c, variant, the budget, the recipe as
    applied and the box) — everything ``--check`` replays from."""
    box = s.box.to_json()
    return {
        "kind": "single",
        "format_version": FORMAT_VERSION,
        "model_identity": s.identity,
        "model_sha256": s.sha or _sha(s.model),
        "model_activation": s.activation,
        "plant": s.plant.describe() | {"spec": to_spec(s.plant)},
        "versions": _versions(),
        "seed": s.seed,
        "command_inputs": {"B_nu": s.B_nu, "approaches": list(s.approaches) + list(s.refused),
                           "cs": [float(c) for c in s.cs], "variant": s.variant, "budget": s.budget.to_json(),
                           "recipe": enc.recipe.to_json()} | ({"box": box} if box is not None else {})
                          | ({"arithmetic": s.arithmetic} if s.arithmetic != EXACT else {})
                          | ({"sharp": {"eta": SHARP_ETA, "t_cells": SHARP_T_CELLS}} if s.variant == SHARP else {}),
    }


def certify(model, plant: Plant, B_nu: float, approaches=("full-kernel", "gain-only"), cs=(1.0,),
            variant: str = "printed", *, budget: Budget | None = None, recipe: Recipe | None = None,
            box: PlantBox | None = None, scheduler=None, progress="auto", seed: int | None = None,
            arithmetic: str = EXACT) -> Certificate:
    """Certify ``model`` (a checkpoint path, or an ``OperatorModel``) for ``plant`` on ν ∈ [-B_ν, B_ν].

    Sound: rigorous enclosures (branch and bound over (x, ν) cells) of the network's error
    sup-norms against ε*(c) of Theorems 3 and 5, each verdict PASS, FAIL or UNDECIDED.  The
    steps are the proof's: :func:`settings`, :func:`enclosures` (B̆, the true kernel, the
    network), :func:`chain_constants` (ε*(c)), :func:`search_sups` (the sups), :func:`verdicts`, and
    the certificate with its :func:`provenance`; ``--check`` (:mod:`.check`) runs the same steps
    with the recorded recipe, budget and box.

    Parameters
    ----------
    model : str, path or OperatorModel
        A checkpoint directory (safetensors + model.json) or a loaded model.
    plant : Plant
        The plant (with ``box``: the box's centre plant).
    B_nu : float
        Half-width of the scheduling range (inside the model's training range).
    approaches : sequence of {"full-kernel", "gain-only"}, optional
    cs : sequence of float, optional
        The decay rates to test (gain-only needs c ≥ 1).
    variant : {"printed", "corrected", "tightened", "sharp"}, optional
        The formulas of ε*; ``tightened`` also encloses the true kernel's sups; ``sharp`` is
        Lemma S (docs/sharp_roa.md: ε* its threshold at each c, Ω₀ the region at the network's
        certified error; one plant only, any c > 0 for both approaches).
    budget : Budget, optional
        Seconds and/or cells (:class:`.recipe.Budget`; default 600 s); a replay's budget reaches
        the recorded partition exactly (:meth:`.recipe.Budget.replaying`).
    recipe : Recipe, optional
        Every choice that changes the bounds (:class:`.recipe.Recipe`; default
        :meth:`.recipe.Recipe.default` for the network and plant).  A setting that cannot apply
        to the network is refused.
    box : PlantBox, optional
        Certify every plant of a box (:class:`.recipe.PlantBox`; its centre must be ``plant``):
        the exact shift reduction where the family and the network allow it, else the
        parameters as intervals through every enclosure.  Default: ``plant`` alone.
    scheduler : str or distributed.Client, optional
        A Dask scheduler on which the cell blocks run (``model`` must then be a path).
    progress : "auto", None, False or callable, optional
        ``"auto"`` (default): a tqdm bar on stderr when stderr is a terminal, silent
        otherwise; ``None``/``False``: silent; a callable gets each refinement round's dict.
    seed : int, optional
        Recorded in the certificate.
    arithmetic : {"exact", "float32", "float64"}, optional
        The arithmetic the network is certified in: ``exact`` (default) bounds the real-arithmetic
        network; ``float32`` / ``float64`` the network as run in that format
        (:mod:`.float_error`: each term's upper adds a rigorous rounding allowance, each lower comes
        from real evaluations in the format).

    Returns
    -------
    Certificate
        ``verdict``, the bounds of every term, a row per (approach, c) and the provenance;
        ``to_json()`` is the certificate file (format_version 6, kind single).

    Raises
    ------
    InputError
        On a bad setting, a ``B_nu`` outside the training range, a ReLU network asked for
        the full-kernel approach alone, a recipe that cannot apply, or a β the enclosures cannot handle.
    """
    t0 = time.perf_counter()
    bar = _progress_callback(progress)
    s = settings(model, plant, B_nu, approaches, cs, variant, budget=budget, recipe=recipe, box=box,
                 scheduler=scheduler, seed=seed, arithmetic=arithmetic)
    deadline = s.budget.deadline(t0)  # the whole run's, not only the search's (issue 42)
    # the cluster first: an unreachable scheduler is reported before any work
    with dask_runners(scheduler, s.provider_specs() if scheduler is not None else {}) as runners:
        enc = enclosures(s, runners)
        chain = chain_constants(s, enc)
        sb = search_sups(s, enc, chain, runners.get("network"), bar, deadline, t0)
    per_c, best_by, overall = verdicts(s, chain, sb, enc)
    notes = s.notes + enc.notes + _box_note(s)
    return Certificate(overall, sb, tuple(per_c), best_by, s.approaches, s.variant, s.B_nu, enc.beta_json, enc.sups,
                       provenance(s, enc), notes, time.perf_counter() - t0, s.refused,
                       None if enc.rounding is None else enc.rounding.to_json())


def _sha(model) -> str | None:
    w = (model.metadata or {}).get("weights")
    if isinstance(w, dict):
        return w.get("sha256")
    return (model.metadata or {}).get("weights_sha256")


def _versions() -> dict:
    import numpy
    import sympy
    import torch

    return {"python": platform.python_version(), "numpy": numpy.__version__, "torch": torch.__version__,
            "python-flint": flint.__version__, "sympy": sympy.__version__}


def model_path_of(cert: dict, cert_path=None) -> pathlib.Path:
    """The checkpoint a certificate names: ``model`` as recorded when absolute, else relative to
    the certificate file's folder (formats 2 and 3; the working directory when no file is given)."""
    model = pathlib.Path(cert["model"])
    if model.is_absolute() or cert_path is None:
        return model
    return pathlib.Path(cert_path).resolve().parent / model


def recertify(cert: dict, *, quick: bool = False, cert_path=None, progress=None, scheduler=None,
              replay: dict | None = None, quick_seconds: float | None = None) -> Certificate:
    """Re-run a certificate (format 6: read older files with :func:`.check.read_certificate`, which
    migrates them) from what it records: the model, the plant, B_ν, the approaches, c, the
    variant, its recipe, budget and box, after validating the whole file against the published
    schema (``workbench/schemas/certificate.schema.json``).  ``cert_path``: the file it was read
    from (a relative model path is taken from its folder).  ``replay`` ({"uniform_cells",
    "cells"}, :func:`.check.replay_of`): the recorded budget, replaying that partition.
    ``quick``: a first look at the recorded recipe — start (16, 4), ratio 1.5, stop when decided,
    60 s (``quick_seconds``: less, for a smoke run such as ``report certify --quick``)."""
    from ..plants import from_spec
    from ..schemas import validate

    if quick_seconds is not None and not (quick and 0 < quick_seconds <= QUICK_SECONDS):
        raise InputError(f"quick_seconds must be in (0, {QUICK_SECONDS:g}] and needs quick=True, "
                         f"got {quick_seconds!r}")
    validate(cert, "certificate", "certificate" if cert_path is None else f"certificate {cert_path}")
    plant = from_spec(cert["plant"]["spec"])
    inp = cert["command_inputs"]
    recipe = Recipe.from_json(inp["recipe"], "command_inputs.recipe")
    budget = Budget.from_json(inp["budget"], "command_inputs.budget")
    if quick:
        recipe = recipe.replace(ratio=QUICK_RATIO, start=QUICK_START, stop_when_decided=True)
        budget = Budget(QUICK_SECONDS if quick_seconds is None else float(quick_seconds))
    elif replay is not None:
        budget = budget.replaying(replay["uniform_cells"], replay["cells"])
    return certify(str(model_path_of(cert, cert_path)), plant, inp["B_nu"], tuple(inp["approaches"]), inp["cs"],
                   inp["variant"], budget=budget, recipe=recipe, box=PlantBox.from_json(plant, inp.get("box")),
                   scheduler=scheduler, progress=progress, seed=cert.get("seed"),
                   arithmetic=inp.get("arithmetic", EXACT))
