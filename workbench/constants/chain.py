"""The shape shared by both constant chains: input symbols, ``Step`` and ``Chain``.

A chain is an ordered list of steps.  Each step defines one constant of the paper as a
sympy expression in the inputs (c, B̆, B_ν and, for the ``tightened`` variant with a
plant, the measured kernel sup-norms) and in the constants defined by earlier steps,
tagged with the equation label of the paper it transcribes.  Evaluation (Arb, mpmath,
CasADi) walks the steps in order; nothing here evaluates anything.

Two kinds of step:

* ``expr``: the constant is the value of a sympy expression;
* ``fixed_point``: the constant y is the unique positive solution of y = F(y), where F
  is a decreasing contraction on (0, ∞) and ``bracket`` = (lo, hi) are expressions with
  lo ≤ y ≤ hi (used for R₁ = β₂⁻¹(1/8) of Lemma 4 `lemma:V_bound`; see ``full_kernel``).

Every step carries ``requires``: sympy expressions that must be > 0 for the step to be
meaningful (e.g. the radicand of a square root).  The evaluators add the radicand of
every fractional power automatically, so a negative radicand is always reported by
step and inequality, never turned into NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

# ----------------------------------------------------------------------------- inputs
c = sp.Symbol("c", positive=True)
B_beta = sp.Symbol(r"B_{\beta}", positive=True)
B_beta_nu = sp.Symbol(r"B_{\beta_{\nu}}", positive=True)
B_beta_x = sp.Symbol(r"B_{\beta_{x}}", positive=True)
B_beta_xnu = sp.Symbol(r"B_{\beta_{x\nu}}", positive=True)
B_nu = sp.Symbol(r"B_{\nu}", positive=True)

BOUND_NAMES = ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu")
BOUND_SYMBOLS = (B_beta, B_beta_nu, B_beta_x, B_beta_xnu)

# measured sup-norms of the exact kernel quantities (tightened variant with a plant)
SUP_NAMES = ("k", "k_nu", "k_x", "k_xnu", "l", "l_nu")
SUP_SYMBOLS = tuple(
    sp.Symbol(s, positive=True)
    for s in (r"S_{k}", r"S_{k_{\nu}}", r"S_{k_{x}}", r"S_{k_{x\nu}}", r"S_{l}", r"S_{l_{\nu}}")
)
SUP = dict(zip(SUP_NAMES, SUP_SYMBOLS))

INPUT_SYMBOLS = {"c": c, "B_nu": B_nu, **dict(zip(BOUND_NAMES, BOUND_SYMBOLS))}

APPROACHES = ("full-kernel", "gain-only")
VARIANTS = ("printed", "corrected", "tightened")


@dataclass(frozen=True)
class Step:
    """One constant: ``name`` (identifier used in JSON), ``symbol`` (LaTeX), the defining
    ``expr`` and the paper's equation label ``eq`` (or lemma label where the formula is
    unnumbered), a one-line ``doc`` and extra positivity ``requires``."""

    name: str
    symbol: sp.Symbol
    expr: sp.Expr
    eq: str
    doc: str
    requires: tuple[tuple[sp.Expr, str], ...] = ()
    kind: str = "expr"  # "expr" or "fixed_point"
    bracket: tuple[sp.Expr, sp.Expr] | None = None
    # the variable of the fixed-point map F (expr is F(var)); only for kind="fixed_point"
    var: sp.Symbol | None = None

    def latex(self) -> str:
        return _latex(self)


@lru_cache(maxsize=None)
def _latex(step: Step) -> str:
    """LaTeX of a step's definition (cached: sympy's printer is slow)."""
    if step.kind == "fixed_point":
        return f"{sp.latex(step.symbol)} = \\text{{fixed point of }} {sp.latex(step.var)} \\mapsto {sp.latex(step.expr)}"
    return f"{sp.latex(step.symbol)} = {sp.latex(step.expr)}"


@dataclass(frozen=True)
class Chain:
    """The ordered steps of one (approach, variant); ``inputs`` are the symbols it reads."""

    approach: str
    variant: str
    with_sups: bool
    steps: tuple[Step, ...]
    notes: tuple[str, ...] = field(default=())

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.steps)

    def step(self, name: str) -> Step:
        for s in self.steps:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def input_symbols(self) -> dict[str, sp.Symbol]:
        out = dict(INPUT_SYMBOLS)
        if self.with_sups:
            out.update({f"sup_{n}": s for n, s in SUP.items()})
        return out

    def latex_table(self) -> list[tuple[str, str, str]]:
        """(name, eq label, LaTeX definition) for every step, to hold against the paper."""
        return [(s.name, s.eq, s.latex()) for s in self.steps]


def sym(latex_name: str) -> sp.Symbol:
    """A positive symbol for an intermediate constant."""
    return sp.Symbol(latex_name, positive=True)
