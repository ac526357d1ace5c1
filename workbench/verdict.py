"""Three-valued verdicts, one type for the whole workbench, and their exit codes.

A verdict answers "does the inequality hold?" when the numbers carry error bars (Arb balls,
solver error estimates): ``PASS`` (holds with every error added), ``FAIL`` (fails with every
error added) or ``UNDECIDED`` (the error bars straddle the threshold).  The constants
engine's precondition failures, the proofs_numeric claims and network certificates all use
it; the CLI maps it to the exit codes of the contract (README, "Contracts") here and only
here: 0 PASS, 1 FAIL, 2 UNDECIDED; 3 a bad argument, 4 an internal error, 130 interrupted.
"""

from __future__ import annotations

import enum

EXIT_PASS = 0
EXIT_FAIL = 1
EXIT_UNDECIDED = 2
EXIT_USAGE = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130


class Verdict(str, enum.Enum):
    PASS = "PASS"
    FAIL = "FAIL"
    UNDECIDED = "UNDECIDED"

    @classmethod
    def from_decision(cls, decision: bool | None) -> "Verdict":
        """True → PASS, False → FAIL, None (undecided ball comparison) → UNDECIDED."""
        if decision is None:
            return cls.UNDECIDED
        return cls.PASS if decision else cls.FAIL

    @property
    def exit_code(self) -> int:
        return {Verdict.PASS: EXIT_PASS, Verdict.FAIL: EXIT_FAIL, Verdict.UNDECIDED: EXIT_UNDECIDED}[self]

    @property
    def claim_word(self) -> str:
        """How a paper claim with this verdict is named in reports: holds / violated / undecided."""
        return {Verdict.PASS: "holds", Verdict.FAIL: "violated", Verdict.UNDECIDED: "undecided"}[self]

    def __str__(self) -> str:  # JSON and tables print the bare word
        return self.value


def combine(verdicts) -> Verdict:
    """All must pass: FAIL if any fails, else UNDECIDED if any is undecided, else PASS."""
    vs = list(verdicts)
    if any(v is Verdict.FAIL for v in vs):
        return Verdict.FAIL
    if any(v is Verdict.UNDECIDED for v in vs):
        return Verdict.UNDECIDED
    return Verdict.PASS


def best(verdicts) -> Verdict:
    """Some must pass: PASS if any passes, else UNDECIDED if any is undecided, else FAIL."""
    vs = list(verdicts)
    if any(v is Verdict.PASS for v in vs):
        return Verdict.PASS
    if any(v is Verdict.UNDECIDED for v in vs):
        return Verdict.UNDECIDED
    return Verdict.FAIL
