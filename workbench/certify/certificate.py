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
from .enclose.kernel import DEFAULT_ANCHOR_SPACING
from .providers import NetworkProvider, beta_family, check_box, kernel_max_x_order, kernel_provider
from .search.branch_bound import SupBounds, sup_bounds
from .search.cells import SUMS, TERMS, ZeroProvider
from .search.runners import ProviderSpec, dask_runners


# 2: `model` relative to the certificate's folder; `model_identity` (weights + architecture).
# 3: the one vocabulary (docs/vocabulary.md): rows' eps_star, Omega0, Omega0_certified as {value, log10};
#    beta_bounds keyed B_beta, B_beta_nu, B_beta_x, B_beta_xnu (format 2 is read through
#    check.migrate_certificate_v2)
FORMAT_VERSION = 3
C_MIN = {"full-kernel": 0.0, "gain-only": 1.0}
MAX_CS = 1000  # c values per certificate (each costs one Arb evaluation of the chain per approach)
MAX_START_CELLS = 2**16  # cells of the start grid (evaluated before the first budget check)
REPLAY_SECONDS = 7 * 86400.0  # a replay (--check) is bounded by the recorded partition, not by time
# a first look: coarse start, loose ratio, short budget (verdicts stay sound, bounds are looser)
SEARCHES = ("verdict", "ratio")  # how the refinement picks its cells (certify's ``search``)
QUICK_SETTINGS = {"ratio": 1.5, "max_seconds": 60.0, "start": (16, 4)}  # gain-only needs c ≥ 1 (Lemma 9 `lemma:loc_exp_stability_target_pbc`)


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
                "verdict": str(self.verdict), "margin_decades": self.margin_decades, "reason": self.reason}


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
            **self.provenance,
        }


def _check_cs(approach: str, cs) -> list[float]:
    out = []
    for c in cs:
        try:
            v = float(c)
        except (TypeError, ValueError):
            raise InputError(f"c must be positive numbers, got {c!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise InputError(f"c must be positive and finite, got {c!r}")
        if v < C_MIN[approach]:
            raise InputError(f"c = {v:g} is outside the {approach} approach's domain: it needs c ≥ {C_MIN[approach]:g} "
                             "(Lemma 9 `lemma:loc_exp_stability_target_pbc`)")
        out.append(v)
    if not out:
        raise InputError("cs must list at least one c")
    if len(out) > MAX_CS:
        raise InputError(f"cs: at most {MAX_CS} values of c, got {len(out)}")
    return out


def check_settings(ratio, max_seconds, start) -> tuple[float, float, tuple[int, int]]:
    """The refinement settings, validated: ratio ≥ 1, 0 < max_seconds ≤ 86400, start = (NX, NNU)
    integers in [1, 4096] with NX·NNU ≤ :data:`MAX_START_CELLS`."""
    try:
        ratio, max_seconds = float(ratio), float(max_seconds)
    except (TypeError, ValueError):
        raise InputError(f"ratio and max_seconds must be numbers, got {ratio!r}, {max_seconds!r}") from None
    if not (math.isfinite(ratio) and 1.0 <= ratio <= 1e6):
        raise InputError(f"ratio must be in [1, 1e6], got {ratio!r}")
    if not (math.isfinite(max_seconds) and 0 < max_seconds <= 86400):
        raise InputError(f"max_seconds must be in (0, 86400], got {max_seconds!r}")
    if (not isinstance(start, (tuple, list)) or len(start) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in start)):
        raise InputError(f"start must be two integers (NX, NNU), got {start!r}")
    nx, nn = start
    if not (1 <= nx <= 4096 and 1 <= nn <= 4096 and nx * nn <= MAX_START_CELLS):
        raise InputError(f"start must have 1 ≤ NX, NNU ≤ 4096 and NX·NNU ≤ {MAX_START_CELLS}, got {nx}:{nn}")
    return ratio, max_seconds, (int(nx), int(nn))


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
    reason = ""
    if v is Verdict.UNDECIDED and not math.isfinite(upper):
        margin, reason = None, undecided_reason
    elif v is Verdict.FAIL and not math.isfinite(upper):
        reason = "lower bound only: already |k̃| + |k̃_ν| ≥ ε*"
    return PerC(approach, c, Quantity.of(r.eps_star), enclosure_strings(eps), Quantity.of(r.Omega0),
                Quantity.of_decimal(enclosure_strings(r.ball("Omega0"))[0]), v, margin, reason)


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


def best_rows(per_c, approaches, refused) -> dict:
    """Per approach, the row that decides its verdict: among the rows whose verdict is the
    approach's (:func:`workbench.verdict.best` of its rows: PASS if one passes, else UNDECIDED if
    one is undecided), the one with the largest margin (None for a refused approach or no
    margin).  The verdict comes first because margins are not comparable across verdicts: a
    FAIL row's margin is measured from the lower bound, the others' from the upper, so a FAIL at
    the c of the smallest ε* could out-score every UNDECIDED row and be shown as "best" of an
    UNDECIDED box (it was, on γ ∈ [7.75, 8]: FAIL at c = 8.78 reported beside ε* = 6.0e-4 at
    c = 1.72)."""
    best_by = {}
    for a in approaches:
        mine = [p for p in per_c if p.approach == a]
        want = best([p.verdict for p in mine]) if mine else None
        rows = [p for p in mine if p.verdict is want and p.margin_decades is not None]
        best_by[a] = max(rows, key=lambda p: p.margin_decades) if rows else None
    for a in refused:
        best_by[a] = None
    return best_by


class _TerminalBar:
    """The default ``progress`` of :func:`certify` on a terminal: a tqdm bar on stderr over the
    time budget, with [lower, upper] per approach, the cell count and the seconds left."""

    def __init__(self, stream):
        self._stream, self._bar = stream, None

    @classmethod
    def when_a_terminal(cls):
        import sys

        try:
            return cls(sys.stderr) if sys.stderr is not None and sys.stderr.isatty() else None
        except (AttributeError, ValueError):  # a replaced or closed stream
            return None

    def __call__(self, row: dict) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=1.0, unit="s", file=self._stream, leave=False, dynamic_ncols=True,
                             bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} s{postfix}")
        seconds, left = float(row.get("seconds", 0.0)), float(row.get("seconds_left", 0.0))
        parts = [f"{q} [{v[0]:.4g}, {v[1]:.4g}]" for q, v in row.items() if isinstance(v, list) and len(v) == 2]
        self._bar.total = round(max(seconds + left, 1e-9), 1)
        self._bar.set_description_str(f"certify {row.get('cells', '?')} cells")
        self._bar.set_postfix_str("; ".join(parts) + f"; {left:.0f} s left")
        self._bar.update(round(seconds, 1) - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def certify(model, plant: Plant, B_nu: float, approaches=("full-kernel", "gain-only"), cs=(1.0,),
            variant: str = "printed", *, ratio: float = 1.05, max_seconds: float = 600.0, start=(64, 8),
            beta_tol: float = 1e-4, progress="auto", seed: int | None = None, scheduler=None,
            stop_when_decided: bool = True, replay: dict | None = None,
            family_half_width: float = 0.0, linear_jet: bool | None = None,
            search: str | None = None, batch_leaves: bool = True,
            kernel_anchor_spacing: float | None = DEFAULT_ANCHOR_SPACING,
            taylor_order: int | None = None, precise_centres: bool | None = None,
            linear_jet_order: int | None = None, parameter_box: dict | None = None) -> Certificate:
    """Certify ``model`` (a checkpoint path, or an ``OperatorModel``) for ``plant`` on ν ∈ [-B_ν, B_ν].

    Sound: rigorous enclosures (branch and bound over (x, ν) cells) of the network's error
    sup-norms against ε*(c) of Theorems 3 and 5, each verdict PASS, FAIL or UNDECIDED.

    Parameters
    ----------
    model : str, path or OperatorModel
        A checkpoint directory (safetensors + model.json) or a loaded model.
    plant : Plant
    B_nu : float
        Half-width of the scheduling range (inside the model's training range).
    approaches : sequence of {"full-kernel", "gain-only"}, optional
    cs : sequence of float, optional
        The decay rates to test (gain-only needs c ≥ 1).
    variant : {"printed", "corrected", "tightened"}, optional
        The formulas of ε*; ``tightened`` also encloses the true kernel's sups.
    ratio : float, optional
        Refine until upper ≤ ratio × lower (default 1.05), or the budget runs out.
    max_seconds : float, optional
        The time budget (default 600).
    start : (int, int), optional
        The starting grid of cells in (x, ν) (default (64, 8)).
    beta_tol : float, optional
        Relative tolerance of the rigorous B̆.
    progress : "auto", None, False or callable, optional
        ``"auto"`` (default): a tqdm bar on stderr when stderr is a terminal, silent
        otherwise; ``None``/``False``: silent; a callable gets each refinement round's dict.
    seed : int, optional
        Recorded in the certificate's inputs.
    scheduler : str or distributed.Client, optional
        A Dask scheduler on which the cell blocks run (``model`` must then be a path).
    stop_when_decided : bool, optional
        Stop refining once every verdict is decided (default); False: go on to ``ratio``.
    replay : dict, optional
        {"uniform_cells", "cells"} (from :func:`.check.replay_of`): refine to exactly that
        partition, with no time limit (what ``--check`` does).
    family_half_width : float, optional
        h > 0: certify the family box γ ∈ [γ₀ − h, γ₀ + h] of a shift-invariant family, with
        ``plant`` its centre γ₀ (:mod:`workbench.operator.family`): the network must ignore its
        ν entry, the enclosures (B̆, kernel, network) run on |ν'| ≤ B_ν + h, which is exactly the
        set of (x, γ + ν) of the box, and the constants keep B_ν.  Default 0: one plant.
    linear_jet : bool, optional
        Bound the network's jet on cells also by rounding-safe linear back-substitution
        (:mod:`.enclose.network.linear_tangent`, ∩ the Taylor form).  Default (None): on for a
        tanh network, where it is 10–100× tighter and faster per grid (``bench certify``);
        other activations ignore it.  Recorded in the certificate, so ``--check`` replays with
        the same bounds (a file without the field was made without them).
    search : {"verdict", "ratio"}, optional
        How the refinement picks the cells to split.  ``"verdict"`` (the default when
        ``stop_when_decided``): only the leaves whose sum upper bound exceeds the best ε* lower
        end of an approach still undecided, worst first, so every cell goes to the bound a
        verdict waits on (the 0.9 ε* and 1.1 ε* networks of ``bench certify`` are decided in
        seconds instead of staying UNDECIDED); ``"ratio"`` (the default with
        ``stop_when_decided=False``, i.e. ``--tight``): every term and sum towards upper ≤
        ``ratio`` × lower.  Recorded in the certificate (``command_inputs.search``), so
        ``--check`` replays the same cells.
    batch_leaves : bool, optional
        Evaluate each refinement round's split leaves together (one network pass for all of
        them, ~15–25× faster per leaf; bit-identical bounds on the shipped network), and end
        the uniform phase once at most 1/8 of its cells still need splitting.  Default True;
        False only to replay a certificate made before it (one without
        ``command_inputs.search``: the ratio search, a uniform phase to the cell or time
        limit, one leaf at a time).
    kernel_anchor_spacing : float or None, optional
        The true kernel's models come from a ν-lattice of this spacing (a power of two; default
        2^-8), every other ν by a rigorous Taylor shift of its nearest lattice model
        (:func:`.enclose.kernel.use_anchors`: ~1 ms instead of ~70 ms per new ν, enclosures
        wider by ~1e-12).  None: a model of its own at every ν, as certificates made before it
        (without ``command_inputs.kernel_anchor_spacing``) recorded, so that ``--check`` replays
        them.  Ignored for a β whose enclosure covers too few ν-orders (the general path).
    taylor_order : {2, 3} or None, optional
        The order of the Taylor form bounding each cell (:mod:`.search.cells`).  3: the second
        derivatives of k − k̂ at the cell's centre, the third over the cell (the k and k̂ curvatures
        cancel at the centre instead of adding up over the cell; needs a tanh network and a
        kernel enclosed to x-order 4).  None (default): 3 where both allow it, else 2 (a ReLU
        network: orders 1 and 0).  Recorded as ``command_inputs.taylor_order`` when 3; a file
        without it was made with 2, and ``--check`` replays it so.
    precise_centres : bool or None, optional
        The refinement's leaves are bounded with the network's values and first derivatives at
        their centres from an Arb forward pass instead of its float enclosures
        (:func:`.search.cells.block_bounds`' ``precise``), whose rounding allowance on a very
        accurate network is a sizable part of the error itself (it held ``--tight`` at upper /
        lower ≈ 1.09 on the shipped γ = 3 network).  Default (None): on for the ratio search
        (``--tight``), off for the verdict search, where the allowance (~1e-9) is far below any
        ε*.  Recorded as ``command_inputs.precise_centres``; absent: off.
    linear_jet_order : {3, 4} or None, optional
        With ``linear_jet``, the orders a, b ≤ this of ∂_x^a ∂_ν^b k̂ get the linear bounds.
        Default (None): 4 with the third-order Taylor form for the ratio search (``--tight``)
        and for a family box (``family_half_width`` > 0), else 3.  With 3 the remainders'
        ∂_ν⁴ k̂, ∂_x⁴ k̂, … are interval-bounded: 10³–10⁴× wider on the shipped network's fine
        cells, which held ``--tight`` above 1.05; on the family box γ ∈ [6.75, 7] of
        ``chebyshev_family_g6-7`` the sum's upper on a 256 × 32 grid is 6.4 with 3 and 0.54 with
        4, and the box passes in 94 s (65 k cells) against 286 s (262 k cells).  A cell costs
        ~1.8× more with 4, which the single-plant verdict search rarely repays.  Recorded as
        ``command_inputs.linear_jet_order`` when 4; absent: 3.
    parameter_box : dict, optional
        {name: (lo, hi)}: certify every plant of that box of ``plant``'s parameters (``plant``
        its centre; :data:`.providers.BOX_PARAMETERS` lists what may be boxed), for any network:
        B̆, the true kernel and the branch input β(s_j, ν) are enclosed with the boxed parameters
        as Arb balls / float intervals, so each bound holds for every plant of the box, and the
        cells are (x, ν)-cells × the box.  The search does not split the parameter: a box must
        be narrow enough for the enclosures' widths (≈ width × |∂k/∂parameter|) to fit under
        ε*; :func:`.family.certify_family` cuts a range into such boxes.  Recorded as
        ``command_inputs.parameter_box``.

    Returns
    -------
    Certificate
        ``verdict``, the bounds of every term, a row per (approach, c) and the provenance;
        ``to_json()`` is the certificate file (format_version 3).

    Raises
    ------
    InputError
        On a bad setting, a ``B_nu`` outside the training range, a ReLU network asked for
        the full-kernel approach alone, or a β the enclosures cannot handle.
    """
    t0 = time.perf_counter()
    if isinstance(progress, str) and progress != "auto":
        raise InputError(f"progress must be 'auto', None, False or a callable, got {progress!r}")
    bar = _TerminalBar.when_a_terminal() if isinstance(progress, str) else progress
    ratio, max_seconds, start = check_settings(ratio, max_seconds, tuple(start) if isinstance(start, list) else start)
    search = ("verdict" if stop_when_decided else "ratio") if search is None else search
    if search not in SEARCHES:
        raise InputError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}")
    if not batch_leaves and search != "ratio":
        raise InputError("batch_leaves=False replays a certificate made before command_inputs.search, whose "
                         "search was 'ratio'")
    sha = None
    model_path = None
    if scheduler is not None and hasattr(model, "config"):
        raise InputError("scheduler: the model must be given as a checkpoint path (the Dask workers load it "
                         "from there), not as an in-memory model")
    from ..operator.io import load_model, network_identity, weights_sha256

    if not hasattr(model, "config"):
        path = pathlib.Path(model)
        model_path = str(path.resolve())
        identity = network_identity(path)
        model = load_model(path)
        sha = weights_sha256(path)
    else:
        identity = network_identity(model)
    approaches = tuple(approaches)
    if not approaches or any(a not in APPROACHES for a in approaches):
        raise InputError(f"approaches must be a non-empty subset of {', '.join(APPROACHES)}, got {approaches!r}")
    if variant not in VARIANTS:
        raise InputError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    try:
        B_nu = float(B_nu)
    except (TypeError, ValueError):
        raise InputError(f"B_nu must be a positive number, got {B_nu!r}") from None
    if not (math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be positive and finite, got {B_nu!r}")
    cs_by = {a: _check_cs(a, cs if a == "full-kernel" else [c for c in cs if float(c) >= 1.0] or cs)
             for a in approaches}
    try:
        h = float(family_half_width)
    except (TypeError, ValueError):
        raise InputError(f"family_half_width must be a number >= 0, got {family_half_width!r}") from None
    if not (math.isfinite(h) and h >= 0):
        raise InputError(f"family_half_width must be finite and >= 0, got {family_half_width!r}")
    box = check_box(plant, parameter_box)
    if box and h > 0:
        raise InputError("give a family box either as family_half_width (a shift parameter) or as parameter_box, "
                         "not both")
    if h > 0:
        from ..operator.family import SHIFT_FAMILIES, nu_blind

        if plant.name not in SHIFT_FAMILIES:
            raise InputError(f"a family box needs a family whose β depends on (parameter + ν) only; {plant.name!r} "
                             f"is not one (known: {', '.join(SHIFT_FAMILIES)})")
        shift = SHIFT_FAMILIES[plant.name][0]  # the parameter the box ranges over
        if not nu_blind(model):
            raise InputError("a family box needs a network whose branch ignores its ν entry (first-layer weights "
                             "exactly 0 there: `workbench fit --gamma LO:HI` makes one); this network reads ν, so "
                             "k̂ is not a function of γ + ν and the box does not reduce to one plant")
    for name, (lo, hi) in box.items():
        centre = float(dict(plant.params)[name])
        if not lo <= centre <= hi:
            raise InputError(f"parameter_box {name} [{lo:g}, {hi:g}]: the plant's {name} = {centre:g} is not in it "
                             "(give the box's centre plant)")
    box_spec = tuple((n, lo, hi) for n, (lo, hi) in sorted(box.items()))
    # the enclosures' ν half-range: B_nu for one plant, B_nu + h rounded up for a box
    W = B_nu if h == 0 else math.nextafter(B_nu + h, math.inf)
    trained = training_nu_range(model)
    if trained is not None and not (trained[0] <= -B_nu and B_nu <= trained[1]):
        raise InputError(f"B_nu = {B_nu:g}: [-B_nu, B_nu] leaves the model's training range ν ∈ "
                         f"[{trained[0]:g}, {trained[1]:g}]; certify inside it")
    activation = model.config.activation
    linear_jet = (activation == "tanh") if linear_jet is None else bool(linear_jet) and activation == "tanh"
    notes, refused = [], {}
    if activation == "relu":
        if "full-kernel" in approaches:
            if approaches == ("full-kernel",):
                raise InputError("a ReLU network cannot be certified for the full-kernel approach: its ∂_x∂_ν k̂ is "
                                 "zero almost everywhere plus jumps, so the C¹ accuracy of eq. `khat_property` "
                                 "does not exist; use --approach gain-only or a tanh/SiLU network")
            refused["full-kernel"] = ("ReLU network: ∂_x∂_ν k̂ is zero a.e. plus jumps, the full-kernel condition "
                                      "(eq. `khat_property`) does not apply")
            approaches = tuple(a for a in approaches if a != "full-kernel")
        notes.append("ReLU network: k̂ is only Lipschitz; the gain-only bounds use Clarke-Jacobian enclosures, "
                     "and Theorem 5 assumes a C¹ gain, so a PASS is flagged as outside the theorem's hypotheses")
    terms = ("k", "k_nu", "k_x", "k_xnu") if "full-kernel" in approaches else ("k", "k_nu")
    taylor = _taylor_order(taylor_order, activation, plant)
    kernel_x_order = 4 if taylor == 3 else 3
    if linear_jet_order is None:
        linear_jet_order = 4 if (linear_jet and taylor == 3 and (search == "ratio" or h > 0 or box)) else 3
    if linear_jet_order not in (3, 4):
        raise InputError(f"linear_jet_order must be 3 or 4, got {linear_jet_order!r}")
    if linear_jet_order == 4 and not linear_jet:
        raise InputError("linear_jet_order = 4 needs the linear jet bounds (a tanh network, linear_jet on)")
    precise_centres = (search == "ratio" and batch_leaves) if precise_centres is None else bool(precise_centres)

    # the cluster first: an unreachable scheduler is reported before any work
    # both specs build the kernel as `kern` below (the same canonical anchored lengths): a worker's
    # bounds are the local run's
    specs = {"zero": ProviderSpec(None, None, to_spec(plant), W, anchor_spacing=kernel_anchor_spacing,
                                  kernel_x_order=kernel_x_order, box=box_spec),
             "network": ProviderSpec(model_path, identity, to_spec(plant), W, linear_jet,
                                     anchor_spacing=kernel_anchor_spacing, kernel_x_order=kernel_x_order,
                                     linear_jet_order=linear_jet_order, box=box_spec)
             } if scheduler is not None else {}
    with dask_runners(scheduler, specs) as runners:
        # 1. rigorous B̆
        from .search.beta_sups import rigorous_bounds

        fam, params = beta_family(plant, box)
        if box:
            # over a parameter box the point lower bounds are the box's lowest values, so the gap
            # upper/lower stays ≈ 1 + the box's relative width: search to a few times that, on a
            # fixed budget of boxes (deterministic: --check replays it); the uppers stay valid
            rel = max((hi - lo) / max(abs(lo), abs(hi), 1e-300) for lo, hi in box.values())
            rb = rigorous_bounds(fam, params, W, tol_rel=max(beta_tol, 4.0 * rel), lipschitz=False,
                                 max_boxes=BOX_BETA_MAX_BOXES)
        else:
            rb = rigorous_bounds(fam, params, W, tol_rel=beta_tol, lipschitz=False)

        kern = kernel_provider(plant, W, anchor_spacing=kernel_anchor_spacing, x_order=kernel_x_order, box=box)
        net = NetworkProvider(model, plant, linear_jet=linear_jet, linear_jet_order=linear_jet_order, box=box)
        bound_strings = rb.upper_strings
        beta_json = {b: {"lower": rb.sups[n].lower, "upper": rb.sups[n].upper, "upper_decimal": rb.sups[n].upper_decimal}
                     for n, b in zip(FUNCTIONS, FUNCTION_BOUNDS)}

        # 5 (first, since ε* depends on it). tightened: the chain's sups from enclosures of the true kernel
        sups = None
        if variant == "tightened":
            ks = sup_bounds(kern, ZeroProvider(), (-W, W), taylor_order=2, terms=tuple(TERMS), sums={},
                            start=start, ratio=1.01, local_search=False,
                            max_seconds=max_seconds / 4 if replay is None else REPLAY_SECONDS,
                            runner=runners.get("zero"))
            sups = {t: ks.terms[t].upper for t in TERMS}
            sups["l"] = rb.sups["beta"].upper  # l = -β for the exact kernel (Lemma 7 `lemma_l_bound`)
            sups["l_nu"] = rb.sups["beta_nu"].upper
            notes.append("tightened: sup|k|, |k_ν|, |k_x|, |k_xν| are rigorous upper bounds of the true kernel "
                         "(branch and bound with the network set to 0); sup|l| = B_β, sup|l_ν| = B_βν (l = -β)")

        # ε*(c) enclosures, then refine the sups until every verdict is decided (or some c passes
        # for every approach), or the budget runs out
        eps_balls = {}
        for a in approaches:
            for c in cs_by[a]:
                r = constants(a, c, bound_strings, repr(B_nu), variant, sups)
                eps_balls[(a, c)] = (r, None if r.failure is not None else r.ball("eps_star"))

        def decided(summary: dict) -> bool:
            passing = {a: False for a in approaches}
            undecided = False
            for (a, c), (_, eps) in eps_balls.items():
                if eps is None:
                    continue
                lo, up = summary[a]
                v, _ = _verdict(up, lo, eps)
                passing[a] |= v is Verdict.PASS
                undecided |= v is Verdict.UNDECIDED
            return all(passing.values()) or not undecided

        def thresholds(summary: dict) -> dict:
            """search = "verdict": per approach not yet passing, the largest ε* lower end among its
            undecided c — what the sum's upper bound must get below (a steer, not a verdict)."""
            out = {}
            for a in approaches:
                lo, up = summary[a]
                rows = [(eps, _verdict(up, lo, eps)[0]) for (b, c), (_, eps) in eps_balls.items()
                        if b == a and eps is not None]
                if any(v is Verdict.PASS for _, v in rows):
                    continue
                open_los = [float(eps.lower()) for eps, v in rows if v is Verdict.UNDECIDED]
                if open_los:
                    out[a] = max(open_los)
            return out

        # 2–4. sup bounds of the error terms
        limits = {"max_seconds": max_seconds} if replay is None else {
            "max_seconds": REPLAY_SECONDS, "max_uniform_cells": int(replay["uniform_cells"]),
            "max_cells": int(replay["cells"])}
        try:
            sb = sup_bounds(kern, net, (-W, W), taylor_order=taylor, terms=terms,
                            sums={a: SUMS[a] for a in approaches}, start=start, ratio=ratio,
                            stop_when=decided if stop_when_decided else None, progress=bar or None,
                            targets=thresholds if search == "verdict" else None, batch_leaves=batch_leaves,
                            adaptive_uniform=batch_leaves, precise_leaves=precise_centres,
                            runner=runners.get("network"), **limits)
        finally:
            if isinstance(bar, _TerminalBar):
                bar.close()

        if h > 0:
            g0 = dict(plant.params)[shift]
            notes.append(f"family box: every plant with {shift} in [{g0 - h:.17g}, {g0 + h:.17g}]; β, k and k̂ depend on it through "
                         f"(parameter + ν) only, so B̆, the kernel and the network are enclosed on |ν'| ≤ B_ν + h = {W:.17g} "
                         f"(exactly the box) and the constants use B_ν = {B_nu:g}")
        consts = {key: r for key, (r, _) in eps_balls.items()}
        # ReLU: no sound upper bound of the full-kernel sum exists (k̂_xν is not C¹), but its lower
        # bound is at least the gain-only sum's: FAIL is still decidable
        consts |= {(a, c): constants(a, c, bound_strings, repr(B_nu), variant, sups) for a in refused
                   for c in _check_cs(a, cs)}
        per_c = verdict_rows(consts, {a: (b.lower, b.upper) for a, b in sb.sums.items()}, refused)
        best_by = best_rows(per_c, approaches, refused)
        overall = best([p.verdict for p in per_c]) if per_c else Verdict.UNDECIDED
        prov = {
            "format_version": FORMAT_VERSION,
            "model_identity": identity,
            "model_sha256": sha or _sha(model),
            "model_activation": activation,
            "plant": plant.describe() | {"spec": to_spec(plant)},
            "versions": _versions(),
            "seed": seed,
            "command_inputs": {"B_nu": B_nu, "approaches": list(approaches) + list(refused), "cs": [float(c) for c in cs],
                               "variant": variant, "ratio": ratio, "max_seconds": max_seconds, "start": list(start),
                               "stop_when_decided": bool(stop_when_decided)}
                              | ({"linear_jet": True} if linear_jet else {}) | ({"family_half_width": h} if h > 0 else {})
                              | ({"parameter_box": {n: [lo, hi] for n, (lo, hi) in box.items()}} if box else {})
                              | ({"search": search} if batch_leaves else {})
                              | ({"kernel_anchor_spacing": kern.anchor_spacing} if kern.anchor_spacing is not None else {})
                              | ({"taylor_order": 3} if taylor == 3 else {})
                              | ({"precise_centres": True} if precise_centres else {})
                              | ({"linear_jet_order": 4} if linear_jet_order == 4 else {}),
        }
        return Certificate(overall, sb, tuple(per_c), best_by, approaches, variant, B_nu, beta_json, sups, prov,
                           tuple(notes), time.perf_counter() - t0, refused)


BOX_BETA_MAX_BOXES = 20_000  # B̆'s branch and bound over a parameter box: evaluations per function


def _taylor_order(asked, activation: str, plant: Plant):
    """The cells' Taylor order (see :func:`certify`'s ``taylor_order``): a ReLU network's
    {"k": 1, "k_nu": 0}; otherwise ``asked``, or by default 3 where the network's jets reach
    order 4 and the kernel's enclosure x-order 4, else 2."""
    from .enclose.network import MAX_ORDER_BY_ACTIVATION

    if asked is not None and asked not in (2, 3):
        raise InputError(f"taylor_order must be 2 or 3 (or None: the best available), got {asked!r}")
    if activation == "relu":
        return {"k": 1, "k_nu": 0}
    reach = MAX_ORDER_BY_ACTIVATION.get(activation, 0) >= 4 and kernel_max_x_order(plant) >= 4
    if asked == 3 and not reach:
        raise InputError(f"taylor_order 3 needs a tanh network and a plant whose kernel is enclosed to x-order 4 "
                         f"(this one: {activation} network, kernel to x-order {kernel_max_x_order(plant)})")
    return asked if asked is not None else (3 if reach else 2)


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
    """Re-run a certificate from the inputs its JSON records (model, plant spec, B_ν, approaches,
    c, variant, refinement settings), after validating the whole file against the published
    schema (``workbench/schemas/certificate.schema.json``).  ``cert_path``: the file it was read
    from (a relative model path is taken from its folder).  ``quick`` uses
    :data:`QUICK_SETTINGS` (``quick_seconds``: a smaller time budget than its 60 s, for a smoke run such
    as ``report certify --quick``); ``replay``: see :func:`certify`."""
    from ..plants import from_spec
    from ..schemas import validate

    if quick_seconds is not None and not (quick and 0 < quick_seconds <= QUICK_SETTINGS["max_seconds"]):
        raise InputError(f"quick_seconds must be in (0, {QUICK_SETTINGS['max_seconds']:g}] and needs quick=True, "
                         f"got {quick_seconds!r}")
    validate(cert, "certificate", "certificate" if cert_path is None else f"certificate {cert_path}")
    model = model_path_of(cert, cert_path)
    plant = from_spec(cert["plant"]["spec"])
    inp = cert["command_inputs"]
    quick_kw = dict(QUICK_SETTINGS) | ({"max_seconds": float(quick_seconds)} if quick_seconds is not None else {})
    kw = quick_kw if quick else {"ratio": inp["ratio"], "max_seconds": inp["max_seconds"],
                                              "start": tuple(inp["start"]),
                                              "stop_when_decided": inp["stop_when_decided"]}
    return certify(str(model), plant, inp["B_nu"], tuple(inp["approaches"]), inp["cs"], inp["variant"],
                   progress=progress, scheduler=scheduler, replay=None if quick else replay,
                   family_half_width=inp.get("family_half_width", 0.0), linear_jet=inp.get("linear_jet", False),
                   search=inp.get("search", "ratio"), batch_leaves="search" in inp,
                   kernel_anchor_spacing=inp.get("kernel_anchor_spacing"), taylor_order=inp.get("taylor_order", 2),
                   precise_centres=inp.get("precise_centres", False), linear_jet_order=inp.get("linear_jet_order", 3),
                   parameter_box={n: tuple(v) for n, v in inp.get("parameter_box", {}).items()} or None, **kw)
