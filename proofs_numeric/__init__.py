"""Numerical checks of the paper's claims on real objects: one module per lemma/theorem.

Each module exposes ``check(quick: bool) -> list[Claim]``; ``python -m proofs_numeric``
runs them all (``--json``: one object with a ``claims`` list; exit code 0 all hold, 1 any
violated, 2 any undecided, 3 bad arguments).

Numbering.  The LaTeX numbers lemmas and theorems with separate counters; every claim
cites its lemma by number *and* label (:func:`cite`), from :data:`LEMMAS` / :data:`THEOREMS`.

Verdicts (``workbench.verdict.Verdict``), and the word a claim is reported with
(:attr:`Claim.word`), which also depends on *what* was evaluated and *where*:

* ``holds`` (PASS): with every numerical error added the inequality is strict at every
  sample;
* ``undecided`` (UNDECIDED): the error bars straddle the bound somewhere;
* FAIL (some sample fails with the error subtracted; the point and its error are in
  ``worst_at``) is reported as

  - ``violated`` only when a *conclusion* (``role="conclusion"``) fails at a point that
    satisfies the lemma's or theorem's hypotheses (``inside_hypotheses=True``): a
    counterexample to what was evaluated (printed, corrected or re-derived, ``evaluated``);
  - ``step fails`` when a *step of the proof* (``role="proof step"``: a bracket, an
    intermediate bound) fails under the hypotheses: the proof does not establish the
    conclusion there, which is not a counterexample to the conclusion;
  - ``fails outside hypotheses`` when the point does not satisfy the hypotheses: no
    statement of the paper is contradicted.  Such claims are findings (``finding``) and do
    not enter the overall verdict.

  :class:`Claim` refuses to be built without ``evaluated``, ``role``, ``inside_hypotheses``
  and ``hypotheses``, so no claim reaches a report as "violated" without saying so.

"Attained" is only a tightness remark on a ``holds``: tightness = max measured/bound
(1 = the bound is met).

So PASS / FAIL / UNDECIDED (certify, the constants engine) read holds / violated or step
fails or fails outside hypotheses / undecided here; the mapping's one table is
docs/vocabulary.md ("Verdicts").
"""

from __future__ import annotations

import os

# The checks do many small dense solves; threaded BLAS only adds contention on shared cores.
# (Takes effect when proofs_numeric is imported before numpy, as with `python -m proofs_numeric`.)
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import math
from dataclasses import dataclass, field

import numpy as np

from workbench.verdict import Verdict

LEMMAS = {
    "lemma_k_knu": 1,
    "lemma:M_Lipschitzness": 2,
    "lemma:inverse_kernel_bound": 3,
    "lemma:V_bound": 4,
    "lemma:local_stability_target": 5,
    "lemma:equiv_norm_target_base": 6,
    "lemma_l_bound": 7,
    "lemma:lyap_loc_estimate_pbc": 8,
    "lemma:loc_exp_stability_target_pbc": 9,
    "lemma:equiv_norm_target_base_pbc": 10,
}
THEOREMS = {
    "theorem:DeepOnet": 1,
    "theorem:NO_k": 2,
    "theorem:loc_stability_base": 3,
    "theorem:NO_k_weak": 4,
    "theorem:loc_stability_base_exact_k": 5,
}


def cite(label: str) -> str:
    """'Lemma 4 (`lemma:V_bound`)' — the number the LaTeX gives, and the label."""
    if label in LEMMAS:
        return f"Lemma {LEMMAS[label]} ({label})"
    if label in THEOREMS:
        return f"Theorem {THEOREMS[label]} ({label})"
    raise KeyError(label)


EVALUATED = ("printed", "corrected", "re-derived", "new lemma")
"""What a claim evaluates: the paper's expression at its printed constants (``printed``), the
project's corrected constants (``corrected``: the errata of ``workbench.constants``, with the
re-derived brackets), an expression the project re-derived from the paper's own
intermediate bounds, at the printed constants (``re-derived``), or a step or conclusion of
one of the project's own lemmas, written down in docs/ (``new lemma``: Lemma S,
docs/sharp_roa.md)."""
ROLES = ("conclusion", "proof step")
"""A stated conclusion of a lemma or theorem, or a step of its proof."""

WORDS = ("holds", "undecided", "violated", "step fails", "fails outside hypotheses")


@dataclass(frozen=True)
class Claim:
    """One inequality or identity of the paper, checked on sampled objects.

    ``label``: the equation label; ``lemma``: :func:`cite` of the lemma/theorem;
    ``tightness``: max measured/bound over the samples (≤ 1 on a ``holds``; 1 = attained);
    ``worst_at``: where that maximum sits (and, for a failure, the point with its error);
    ``samples``: how many (object, point) pairs were checked; ``cases``: how many objects
    (plants, bound vectors, initial states) they come from.

    Required (checked on construction): ``evaluated`` (one of :data:`EVALUATED`), ``role``
    (one of :data:`ROLES`), ``inside_hypotheses`` (a bool: do *all* its cases satisfy the
    hypotheses of the lemma or theorem?) and ``hypotheses`` (which ones, in words, and why
    the cases do or do not satisfy them).  :attr:`word` derives the reported word from them.
    """

    label: str
    lemma: str
    statement: str
    verdict: Verdict
    tightness: float
    worst_at: dict
    samples: int
    detail: str = ""
    plants: str = ""      # which objects: "paper plant" or the seeded families
    id: str = ""          # unique name of the check (label + variant + plant group)
    evaluated: str = ""   # required: printed / corrected / re-derived
    role: str = ""        # required: conclusion / proof step
    inside_hypotheses: bool | None = None  # required: every case satisfies the hypotheses
    hypotheses: str = ""  # required: the hypotheses and whether the cases satisfy them
    cases: int = 1
    data: dict = field(default_factory=dict, repr=False, compare=False)  # arrays for figures

    def __post_init__(self):
        name = self.id or self.label
        if not isinstance(self.verdict, Verdict):
            raise TypeError(f"claim {name}: verdict must be a Verdict, got {self.verdict!r}")
        if self.evaluated not in EVALUATED:
            raise ValueError(f"claim {name}: evaluated must be one of {EVALUATED}, got {self.evaluated!r}")
        if self.role not in ROLES:
            raise ValueError(f"claim {name}: role must be one of {ROLES}, got {self.role!r}")
        if not isinstance(self.inside_hypotheses, (bool, np.bool_)):
            raise TypeError(f"claim {name}: inside_hypotheses must be True or False, got {self.inside_hypotheses!r}")
        object.__setattr__(self, "inside_hypotheses", bool(self.inside_hypotheses))
        if not self.hypotheses.strip():
            raise ValueError(f"claim {name}: say which hypotheses the cases satisfy (hypotheses='...')")
        if int(self.cases) < 1:
            raise ValueError(f"claim {name}: cases must be ≥ 1, got {self.cases!r}")

    @property
    def finding(self) -> bool:
        """Outside the hypotheses: reported, not part of the overall verdict."""
        return not self.inside_hypotheses

    @property
    def word(self) -> str:
        """holds / undecided / violated / step fails / fails outside hypotheses (module docstring)."""
        if self.verdict is not Verdict.FAIL:
            return self.verdict.claim_word
        if not self.inside_hypotheses:
            return "fails outside hypotheses"
        if self.role != "conclusion":
            return "step fails"
        return "violated"

    @property
    def attained(self) -> bool:
        return self.verdict is Verdict.PASS and self.tightness >= 1.0 - 1e-12

    def to_json(self) -> dict:
        t = float(self.tightness)
        return _jsonable({
            "id": self.id or self.label, "label": self.label, "lemma": self.lemma, "statement": self.statement,
            "verdict": self.word, "tightness": t if math.isfinite(t) else str(t),
            "attained": self.attained, "worst_at": _jsonable(self.worst_at), "samples": int(self.samples),
            "cases": int(self.cases), "evaluated": self.evaluated, "role": self.role,
            "inside_hypotheses": self.inside_hypotheses, "hypotheses": self.hypotheses,
            "plants": self.plants, "detail": self.detail, "finding": self.finding,
        })


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else str(f)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    return v


@dataclass(frozen=True)
class Decision:
    verdict: Verdict
    tightness: float
    index: tuple          # the worst sample (violation if any, else max measured/bound)
    measured: float
    error: float
    bound: float
    log10_tightness: float | None = None  # when tightness underflows (bounds like 10^651)


def decide_le(measured, error, bound) -> Decision:
    """Three-valued verdict of ``measured ≤ bound`` at every sample, ``measured`` known to ± ``error``.

    PASS: measured + error < bound at every sample (strict).  FAIL: measured - error > bound
    somewhere.  UNDECIDED otherwise (an equality, e.g. a bound attained, is undecided unless
    the error is 0 *and* the inequality is strict).  Arrays broadcast.
    """
    m, e, b = np.broadcast_arrays(np.asarray(measured, float), np.asarray(error, float), np.asarray(bound, float))
    if m.size == 0:
        raise ValueError("no samples")
    if np.any(~np.isfinite(m)) or np.any(~np.isfinite(e)) or np.any(e < 0):
        # a non-finite measurement cannot be decided
        bad = np.unravel_index(int(np.argmax(~np.isfinite(m) | ~np.isfinite(e))), m.shape)
        return Decision(Verdict.UNDECIDED, math.inf, bad, float(m[bad]), float(e[bad]), float(b[bad]))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = np.where(b > 0, m / b, np.where(m > 0, np.inf, 0.0))
        excess = np.where(b > 0, (m - e - b) / b, np.where(m - e > 0, np.inf, -np.inf))
    fail = (m - e) > b
    ok = (m + e) < b
    if np.any(fail):
        idx = np.unravel_index(int(np.argmax(np.where(fail, excess, -np.inf))), m.shape)
        verdict = Verdict.FAIL
    else:
        idx = np.unravel_index(int(np.argmax(ratio)), m.shape)
        if not np.all(ok):
            idx = np.unravel_index(int(np.argmax(np.where(ok, -np.inf, ratio))), m.shape)
        verdict = Verdict.PASS if np.all(ok) else Verdict.UNDECIDED
    return Decision(verdict, float(np.max(ratio)), tuple(int(i) for i in idx), float(m[idx]), float(e[idx]), float(b[idx]))


def decide_ball(measured: float, error: float, bound) -> Decision:
    """``measured ± error ≤ bound`` against an Arb ball ``bound`` (any magnitude, e.g. ρ ≈ 10^651).

    PASS when measured + error < every point of the ball, FAIL when measured - error > every
    point, UNDECIDED otherwise.  ``tightness`` = measured / mid(bound), through log10 so it
    never overflows; ``Decision.bound`` is the ball's midpoint as a float (inf if too large).
    """
    import flint

    from workbench.balls import log10_of

    hi, lo = flint.arb(measured) + flint.arb(error), flint.arb(measured) - flint.arb(error)
    if hi < bound:
        v = Verdict.PASS
    elif lo > bound:
        v = Verdict.FAIL
    else:
        v = Verdict.UNDECIDED
    if measured > 0 and bound > 0:
        lt = math.log10(measured) - log10_of(bound)
        tight = 10.0 ** lt if lt > -300 else 0.0
    else:
        tight = 0.0 if measured <= 0 else math.inf
    try:
        b = float(bound.mid())
    except (OverflowError, ValueError):
        b = math.inf
    lt = math.log10(measured) - log10_of(bound) if measured > 0 and bound > 0 else None
    return Decision(v, tight, (), float(measured), float(error), b, lt)


def merge(decisions: list[tuple[Decision, dict]]) -> tuple[Verdict, float, dict]:
    """Combine per-object decisions: FAIL wins, then UNDECIDED; tightness is the max; worst_at
    is the failing / undecided / tightest object's location dict."""
    from workbench.verdict import combine

    verdict = combine(d.verdict for d, _ in decisions)
    tight = max(d.tightness for d, _ in decisions)
    pick = [x for x in decisions if x[0].verdict is verdict] if verdict is not Verdict.PASS else decisions
    def key(x):
        d = x[0]
        if verdict is Verdict.PASS:  # the tightest, in log10 (tightness may underflow, e.g. 10^-650)
            if d.log10_tightness is not None:
                return d.log10_tightness
            return math.log10(d.tightness) if d.tightness > 0 else -math.inf
        return (d.measured - d.bound) / max(abs(d.bound), 1e-300)

    d, where = max(pick, key=key)
    worst = dict(where)
    worst.update(measured=d.measured, error=d.error, bound=d.bound)
    if d.log10_tightness is not None:
        worst["log10_tightness"] = d.log10_tightness
    return verdict, tight, worst


PAPER_PLANT = "chebyshev γ=3"   # the paper's plant (β = 5 cos((3+ν) arccos x), B_ν = 0.1)


def grouped(label: str, lemma: str, statement: str, decs, detail: str = "", data=None, id: str = "", *,
            evaluated: str, role: str, hypotheses: str) -> list[Claim]:
    """Claims from per-object decisions ``(Decision, where, n_samples)``: one on the paper's
    plant (``where["plant"] == PAPER_PLANT``), one on every other seeded plant.

    ``evaluated``, ``role``: as :class:`Claim`; ``hypotheses``: the hypotheses the cases
    satisfy, in words.  A case whose ``where`` has ``"outside_because"`` (a reason) does not
    satisfy them: such cases go into their own claim (id suffix ``:outside``), flagged
    ``inside_hypotheses=False``, so a failure there is never reported as "violated"."""
    out = []
    for inside in (True, False):
        part = [d for d in decs if ("outside_because" in d[1]) != inside]
        paper = [d for d in part if d[1].get("plant") == PAPER_PLANT]
        other = [d for d in part if d[1].get("plant") != PAPER_PLANT]
        for group, name in ((paper, "paper plant"), (other, "other families")):
            if not group:
                continue
            verdict, tight, worst = merge([(d, w) for d, w, _ in group])
            fams = sorted({w.get("plant", "?") for _, w, _ in group})
            hyp = hypotheses
            if not inside:
                why = sorted({w["outside_because"] for _, w, _ in group})
                hyp = f"{hypotheses} — NOT satisfied here: " + "; ".join(why)
            out.append(Claim(label, lemma, statement, verdict, tight, worst, sum(n for *_, n in group), detail,
                             plants=name if name == "paper plant" else f"{len(fams)} plants: " + "; ".join(fams),
                             id=f"{id or label}@{'paper' if name == 'paper plant' else 'others'}"
                             + ("" if inside else ":outside"),
                             evaluated=evaluated, role=role, inside_hypotheses=inside, hypotheses=hyp,
                             cases=len(group), data=(data or {}) if name == "paper plant" and inside else {}))
    return out


MODULES = [
    "proofs_numeric.lemma1_kernel_bounds",
    "proofs_numeric.lemma1_successive",
    "proofs_numeric.lemma2_lipschitz",
    "proofs_numeric.lemma3_7_inverse",
    "proofs_numeric.lemma4_8_brackets",
    "proofs_numeric.agmon",
    "proofs_numeric.lemma6_10_norms",
    "proofs_numeric.lemma_s_sharp",
    "proofs_numeric.lemma5_9_theorems",
]


def run_all(quick: bool = False, modules=None) -> list[Claim]:
    import importlib

    claims: list[Claim] = []
    for name in modules or MODULES:
        claims += importlib.import_module(name).check(quick)
    return claims


def combine_word(words) -> str:
    """The overall word of claim words, worst first: violated, step fails, undecided, holds
    (words of claims outside the hypotheses must be left out by the caller, as :func:`overall`)."""
    ws = list(words)
    for w in ("violated", "step fails", "undecided"):
        if w in ws:
            return w
    return "holds"


def overall(claims) -> Verdict:
    """Combined verdict of the claims inside their hypotheses (exit code: 1 if any fails —
    a violated conclusion or a failing proof step —, 2 if any is undecided)."""
    from workbench.verdict import combine

    return combine(c.verdict for c in claims if not c.finding)


def overall_word(claims) -> str:
    """The reported overall word (:func:`combine_word` of the claims inside their hypotheses)."""
    return combine_word(c.word for c in claims if not c.finding)
