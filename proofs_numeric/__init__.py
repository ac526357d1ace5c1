"""Numerical checks of the paper's claims on real objects: one module per lemma/theorem.

Each module exposes ``check(quick: bool) -> list[Claim]``; ``python -m proofs_numeric``
runs them all and prints a table (exit code 1 if any claim is violated).
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    """One inequality or identity of the paper, checked on one object.

    ``status`` is three-valued, because the measured side carries a numerical error e:
    "holds" (measured + e ≤ bound everywhere), "attained" (the bound is met with equality
    within e somewhere: not a violation, the bound is tight there) or "violated"
    (measured - e > bound somewhere).  ``margin`` is the worst (bound - measured)/bound.
    """

    label: str
    statement: str
    status: str
    margin: float
    detail: str

    @property
    def holds(self) -> bool:
        return self.status != "violated"


def inequality_status(measured, error, bound) -> str:
    """Three-valued verdict of measured ≤ bound with measured known to ± error."""
    import numpy as np

    if np.all(measured + error <= bound):
        return "holds"
    if np.any(measured - error > bound):
        return "violated"
    return "attained"


MODULES = ["proofs_numeric.lemma1_kernel_bounds", "proofs_numeric.lemma2_lipschitz"]
