import numpy as np

from proofs_numeric import __main__ as runner
from proofs_numeric import inequality_status, lemma1_kernel_bounds


def test_inequality_status_three_valued():
    b = np.array([1.0, 2.0])
    assert inequality_status(np.array([0.5, 1.0]), 0.1, b) == "holds"
    assert inequality_status(np.array([0.95, 1.0]), 0.1, b) == "attained"
    assert inequality_status(np.array([1.2, 1.0]), 0.1, b) == "violated"


def test_lemma1_claims_on_paper_plant():
    claims = lemma1_kernel_bounds.check(quick=True)
    assert all(c.holds for c in claims)
    # k_ν(0, ν) = -β_ν(0, ν) and |β_ν(0, 0)| = 5π/2 = B_βν at γ = 3: the bound is met with equality
    knu = [c for c in claims if c.label == "eq:knu_bound_1"]
    assert knu and all(c.status == "attained" for c in knu)


def test_runner_exit_code(capsys):
    assert runner.main(["--quick"]) == 0
    assert "eq:K_Lipschitz" in capsys.readouterr().out
