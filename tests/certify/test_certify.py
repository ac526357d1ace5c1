"""certify(): verdicts, soundness against dense sampling, and clear refusals.

The exponential plant has a closed-form kernel (k = -a e^{(λ+a)x}), so the true error
of any network can be sampled densely without the rigorous machinery: the certified upper
bound must never fall below it (property test over random small networks of each
activation), and the lower bound never above it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from workbench import plants
from workbench.certify import Budget, Recipe, certify
from workbench.certify.enclose.kernel_provider import kernel_provider
from workbench.certify.enclose.network.provider import NetworkProvider
from workbench.certify.search.branch_bound import grid_bounds
from workbench.certify.search.cells import TERMS
from workbench.cli import main
from workbench.errors import InputError
from workbench.operator.io import save_model
from workbench.operator.model import DeepONet, ModelConfig, OperatorModel, derivatives
from workbench.verdict import Verdict

PLANT = plants.exponential()
B_NU = 0.1


def _net(activation: str, seed: int, width: int = 4, depth: int = 2, scale: float = 1.0, metadata=None):
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    cfg = ModelConfig(branch=(101,) + (width,) * depth, trunk=(1,) + (width,) * depth, activation=activation)
    net = DeepONet(cfg)
    with torch.no_grad():
        for p in net.parameters():
            fan = p.shape[-1] if p.ndim else 1
            p.copy_(torch.as_tensor(rng.normal(0.0, scale / fan**0.5, size=tuple(p.shape))))
    return OperatorModel(cfg, net, metadata or {})


def _dense_errors(model, n_x=129, n_nu=9):
    xs = np.linspace(0.0, 1.0, n_x)
    nus = np.linspace(-B_NU, B_NU, n_nu)
    d = derivatives(model, PLANT, nus, x=xs)
    k = PLANT.closed_form_kernel(xs[None, :], nus[:, None])
    names = {"k": 0, "k_nu": 1, "k_x": 2, "k_xnu": 3}
    return {t: np.max(np.abs(k[i] - d[t])) for t, i in names.items()}


@pytest.fixture(scope="module")
def kern():
    return kernel_provider(PLANT, B_NU)


def _property(kern, activation, n):
    terms = ("k", "k_nu", "k_x", "k_xnu") if activation != "relu" else ("k", "k_nu")
    order = 2 if activation != "relu" else {"k": 1, "k_nu": 0}
    xe, ne = np.linspace(0, 1, 9), np.linspace(-B_NU, B_NU, 3)
    for seed in range(n):
        m = _net(activation, 1000 + seed, scale=2.0)
        gb = grid_bounds(kern, NetworkProvider(m, PLANT), xe, ne, terms, order)
        dense = _dense_errors(m)
        for t in terms:
            up, lo = float(np.max(gb.upper[t])), float(np.max(gb.lower[t]))
            assert dense[t] <= up * (1 + 1e-9) + 1e-12, (activation, seed, t, dense[t], up)
            assert lo <= dense[t] * (1 + 1e-9) + 1e-12, (activation, seed, t, lo, dense[t])


@pytest.mark.parametrize("activation", ["tanh", "silu", "relu"])
def test_upper_bound_never_below_dense_samples_30_networks(kern, activation):
    _property(kern, activation, 30)


@pytest.mark.slow
@pytest.mark.parametrize("activation", ["tanh", "silu", "relu"])
def test_upper_bound_never_below_dense_samples_100_networks(kern, activation):
    _property(kern, activation, 100)


def test_a_spoiled_network_fails_with_exit_1(tmp_path):
    m = _net("tanh", 3, width=8, scale=3.0)
    cert = certify(m, PLANT, B_NU, cs=[1.0, 2.0], recipe=Recipe.for_model(m, PLANT, start=(8, 2), ratio=1.5),
                   budget=Budget(30))
    assert cert.verdict is Verdict.FAIL and cert.exit_code == 1
    assert all(p.verdict is Verdict.FAIL for p in cert.per_c)
    js = cert.to_json()
    json.dumps(js, allow_nan=False)
    assert set(js["terms"]) == set(TERMS) and set(js["sums"]) == {"full-kernel", "gain-only"}
    for p in js["per_c"]:
        assert isinstance(p["eps_star"]["value"], str) and p["margin_decades"] < 0


def test_tight_refines_past_the_decided_verdicts_to_the_ratio(tmp_path):
    m = _net("tanh", 3, width=8, scale=3.0)
    early = certify(m, PLANT, B_NU, approaches=("gain-only",), cs=[1.0], budget=Budget(60),
                    recipe=Recipe.for_model(m, PLANT, start=(8, 2)))
    tight = certify(m, PLANT, B_NU, approaches=("gain-only",), cs=[1.0], budget=Budget(60),
                    recipe=Recipe.for_model(m, PLANT, tight=True, start=(8, 2)))
    assert early.bounds.stopped == "every verdict decided" and early.bounds.terms["k_nu"].ratio > 1.05
    assert tight.bounds.stopped == "ratio reached" and tight.bounds.cells > early.bounds.cells
    assert all(b.ratio <= 1.05 for b in list(tight.bounds.terms.values()) + list(tight.bounds.sums.values()))
    assert [p.verdict for p in tight.per_c] == [p.verdict for p in early.per_c]
    assert tight.to_json()["command_inputs"]["recipe"]["stop_when_decided"] is False
    # the search each ran with is recorded (--check replays it): the verdict steered the first
    assert early.to_json()["command_inputs"]["recipe"]["search"] == "verdict"
    assert tight.to_json()["command_inputs"]["recipe"]["search"] == "ratio"
    with pytest.raises(InputError, match="recipe.search must be one of"):
        Recipe.for_model(m, PLANT, search="best")


def test_relu_network_is_refused_for_full_kernel_and_flagged_for_gain_only():
    m = _net("relu", 4)
    with pytest.raises(InputError, match="ReLU"):
        certify(m, PLANT, B_NU, approaches=("full-kernel",), cs=[1.0])
    cert = certify(m, PLANT, B_NU, cs=[1.0], recipe=Recipe.for_model(m, PLANT, start=(8, 2), ratio=2.0),
                   budget=Budget(20))
    assert "full-kernel" in cert.refused and cert.approaches == ("gain-only",)
    assert any("Clarke" in n for n in cert.notes)


def test_bad_inputs_are_refused_with_the_argument_named():
    m = _net("tanh", 5, metadata={"data": {"config": {"nu_range": [-0.05, 0.05]}}})
    with pytest.raises(InputError, match="training range"):
        certify(m, PLANT, 0.1, cs=[1.0])
    m = _net("tanh", 5)
    with pytest.raises(InputError, match="c = 0.5 is outside the gain-only"):
        certify(m, PLANT, B_NU, approaches=("gain-only",), cs=[0.5])
    with pytest.raises(InputError, match="B_nu"):
        certify(m, PLANT, -1.0, cs=[1.0])
    with pytest.raises(InputError, match="not C²"):  # a smooth expression plant is certifiable (issue 20)
        certify(m, plants.expression("1/(x - 1/3) + nu"), B_NU, cs=[1.0])
    with pytest.raises(InputError, match="taylor_order must be 2 or 3"):
        Recipe.for_model(m, PLANT, taylor_order=4)
    with pytest.raises(InputError, match="taylor_order 3 needs a tanh network"):
        Recipe.for_model(_net("silu", 5), PLANT, taylor_order=3)
    # a recipe made for another network is refused when it is used, with the reason
    with pytest.raises(InputError, match="recipe.linear_jet: the linear jet bounds are proved for tanh"):
        certify(_net("silu", 5), PLANT, B_NU, cs=[1.0], recipe=Recipe.for_model(m, PLANT))
    with pytest.raises(InputError, match="taylor_order 3 needs a tanh network"):
        certify(_net("silu", 5), PLANT, B_NU, cs=[1.0], recipe=Recipe.for_model(m, PLANT, linear_jet=False))
    with pytest.raises(InputError, match="recipe must be a Recipe"):
        certify(m, PLANT, B_NU, cs=[1.0], recipe={"ratio": 1.5})
    with pytest.raises(InputError, match="budget must be a Budget"):
        certify(m, PLANT, B_NU, cs=[1.0], budget=60)


def test_cli_certify_quick_end_to_end_and_check(tmp_path, capsys):
    path = tmp_path / "net"
    save_model(_net("tanh", 6, width=6, scale=2.0), path)
    out = tmp_path / "cert"
    rc = main(["certify", str(path), "--plant", "exponential", "--B-nu", "0.1", "--c", "1,2", "--quick",
               "--out", str(out), "--json"])
    js = json.loads(capsys.readouterr().out)
    assert rc == 1 and js["verdict"] == "FAIL"
    assert (tmp_path / "cert.json").exists() and "| c | ε*" in (tmp_path / "cert.md").read_text()
    assert main(["certify", "--check", str(tmp_path / "cert.json")]) == 0
    # anchored kernel models and (a tanh network) the third-order Taylor form by default, recorded;
    # --no-kernel-anchors records none and --taylor-order 2 records 2 (one run with both, to spare
    # a certification), and the file replays so
    assert js["command_inputs"]["recipe"]["kernel_anchor_spacing"] == 2.0**-8
    assert js["command_inputs"]["recipe"]["taylor_order"] == 3
    rc = main(["certify", str(path), "--plant", "exponential", "--B-nu", "0.1", "--c", "1,2", "--quick",
               "--out", str(tmp_path / "second"), "--json", "--no-kernel-anchors", "--taylor-order", "2"])
    second = json.loads(capsys.readouterr().out)
    assert second["command_inputs"]["recipe"]["kernel_anchor_spacing"] is None
    assert second["command_inputs"]["recipe"]["taylor_order"] == 2 and second["branch_and_bound"]["taylor_order"] == 2
    assert main(["certify", "--check", str(tmp_path / "second.json")]) == 0
    # the order is part of what --check re-derives: the order-3 file relabelled as order 2 is refused
    relabelled = json.loads((tmp_path / "cert.json").read_text())
    relabelled["command_inputs"]["recipe"]["taylor_order"] = 2
    (tmp_path / "relabelled.json").write_text(json.dumps(relabelled))
    assert main(["certify", "--check", str(tmp_path / "relabelled.json")]) == 1
    # a changed model does not reproduce
    save_model(_net("tanh", 7, width=6, scale=2.0), path)
    assert main(["certify", "--check", str(tmp_path / "cert.json")]) == 1


@pytest.mark.parametrize("argv", [
    ["certify"],
    ["certify", "/nonexistent/model"],
    ["certify", "MODEL", "--c", "0"],
    ["certify", "MODEL", "--c", "1:0:3"],
    ["certify", "MODEL", "--c", "abc"],
    ["certify", "MODEL", "--ratio", "0.5"],
    ["certify", "MODEL", "--B-nu", "-1"],
    ["certify", "MODEL", "--start", "0:1"],
    ["certify", "MODEL", "--variant", "bogus"],
    ["certify", "--check", "/nonexistent.json"],
])
def test_cli_bad_arguments_exit_3(tmp_path, argv, capsys):
    path = tmp_path / "net"
    save_model(_net("tanh", 8), path)
    argv = [str(path) if a == "MODEL" else a for a in argv]
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("activation", ["tanh", "silu", "relu"])
def test_arb_network_points_are_thin_and_inside_the_float_enclosures(activation):
    from workbench.certify.enclose.network.exact import ArbNetwork

    m = _net(activation, 21, width=6, scale=2.0)
    prov = NetworkProvider(m, PLANT)
    xs, nus = np.array([0.0, 0.3, 0.77, 1.0]), np.array([-0.1, 0.02])
    orders = [(0, 0), (0, 1), (1, 0), (1, 1)]
    arb = ArbNetwork(m, "exponential", {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}).points(xs, nus, orders)
    flt = prov.points(xs, nus, orders)
    d = derivatives(m, PLANT, nus, x=xs)
    for o, name in zip(orders, ("k", "k_nu", "k_x", "k_xnu")):
        lo, hi = arb[o]
        assert np.all(lo >= flt[o][0]) and np.all(hi <= flt[o][1])  # both enclose the exact value
        assert np.all(lo <= d[name] + 1e-12 * (1 + np.abs(d[name]))) and np.all(d[name] - 1e-12 * (1 + np.abs(d[name])) <= hi)
        if activation != "relu":
            assert np.max(hi - lo) < 1e-13


def test_arb_network_kept_passes_give_what_fresh_passes_give(monkeypatch):
    """The Arb passes kept per input (exact.PASS_CACHE_SIZE) change no result: points asked again,
    in another order and mixed with new inputs, equal a fresh network's bit for bit, also when the
    cache is full and drops its oldest passes; a pass is kept per input value, not per call."""
    from workbench.certify.enclose.network import exact

    monkeypatch.setattr(exact, "PASS_CACHE_SIZE", 5)
    m = _net("tanh", 22, width=6, scale=2.0)
    params = {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}
    orders = [(0, 0), (0, 1), (1, 0), (1, 1)]
    kept = exact.ArbNetwork(m, "exponential", params)
    asks = [(np.array([0.0, 0.3]), np.array([-0.1, 0.02])), (np.array([0.3, 0.9]), np.array([0.02, 0.05])),
            (np.array([0.9, 0.3, 0.0]), np.array([0.05, -0.1, 0.07])), (np.array([0.0, 0.3]), np.array([-0.1, 0.02]))]
    for xs, nus in asks:
        got = kept.points(xs, nus, orders)
        want = exact.ArbNetwork(m, "exponential", params).points(xs, nus, orders)
        for o in orders:
            assert np.array_equal(got[o][0], want[o][0]) and np.array_equal(got[o][1], want[o][1]), o
        assert len(kept._passes) <= 5
    # the same ν again is a kept pass, not a new one
    kept._passes.clear()
    kept.points(np.array([0.3]), np.array([0.02, 0.02, 0.02]), orders)
    assert len(kept._passes) == 2  # one trunk pass (x = 0.3), one branch pass (ν = 0.02)


SHIPPED = [("models/chebyshev_g3_fullkernel/certificate_printed.json", plants.chebyshev(3.0)),
           ("models/exponential_fullkernel/certificate_printed.json", plants.exponential())]


@pytest.mark.parametrize("path,plant", SHIPPED)
def test_shipped_certificates_are_consistent_with_dense_sampling(path, plant):
    """The shipped PASS certificates: their upper bounds lie above the sampled error, their lower
    bounds below it, and every PASS has upper < the lower end of ε*'s enclosure."""
    import pathlib

    from workbench.certify.certificate import model_path_of
    from workbench.kernels import solve_kernel
    from workbench.operator.io import load_model

    root = pathlib.Path(__file__).resolve().parents[2]
    cert = json.loads((root / path).read_text())
    model = load_model(model_path_of(cert, root / path))
    nus = np.linspace(-cert["B_nu"], cert["B_nu"], 9)
    sol = solve_kernel(plant, nus, n=64, method="reference", tol=1e-11)
    d = derivatives(model, plant, nus, x=sol.x)
    for t, b in cert["terms"].items():
        sampled = float(np.max(np.abs(getattr(sol, t) - d[t])))
        assert sampled <= b["upper"], (t, b, sampled)
        if plant.closed_form_kernel is not None:  # the lower bound is attained at its argmax
            x, nu = b["argmax"]
            exact = plant.closed_form_kernel(np.array([[x]]), np.array([[nu]]))[list(TERMS).index(t)]
            here = derivatives(model, plant, np.array([nu]), x=np.array([x]))[t]
            assert b["lower"] <= float(np.abs(exact - here)[0, 0]) * (1 + 1e-6) + 1e-13, (t, b)
    assert cert["verdict"] == "PASS"
    for p in cert["per_c"]:
        if p["verdict"] == "PASS":
            assert cert["sums"][p["approach"]]["upper"] < float(p["eps_star_enclosure"][0])


def test_recertify_quick_seconds_is_checked_by_name():
    import pathlib

    from workbench.certify.certificate import recertify
    from workbench.certify.check import read_certificate

    path = pathlib.Path(__file__).resolve().parents[2] / SHIPPED[1][0]
    cert = read_certificate(path)
    for kw in ({"quick_seconds": 5.0}, {"quick": True, "quick_seconds": 0.0}, {"quick": True, "quick_seconds": 61.0}):
        with pytest.raises(InputError, match="quick_seconds"):
            recertify(cert, cert_path=path, **kw)


@pytest.mark.slow
def test_shipped_pass_certificate_reproduces_from_scratch():
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[2]
    assert main(["certify", "--check", str(root / SHIPPED[0][0])]) == 0


def _relu_switch_cells(seed):
    """A random ReLU network, a cell grid, and its cell enclosures with and without the
    activation-pattern hull."""
    m = _net("relu", 2000 + seed, width=16, depth=2, scale=3.0)
    xe, ne = np.linspace(0, 1, 5), np.linspace(-B_NU, B_NU, 9)
    hull = NetworkProvider(m, PLANT).cells(xe, ne, [(0, 1)])[(0, 1)]
    box = NetworkProvider(m, PLANT, pattern_hull=False).cells(xe, ne, [(0, 1)])[(0, 1)]
    return m, xe, ne, hull, box


def test_relu_pattern_hull_contains_every_sampled_derivative_and_is_tighter():
    """On cells where branch neurons switch, ∂_ν k̂ jumps: the hull over activation
    patterns must still contain ∂_ν k̂ at every sampled point (point enclosures, 65 ν per
    cell so that both sides of each switch are seen), and be tighter than the box."""
    tighter = 0
    for seed in range(12):
        m, xe, ne, (lo, hi), (blo, bhi) = _relu_switch_cells(seed)
        assert np.all(lo >= blo) and np.all(hi <= bhi)
        tighter += int(np.sum((hi - lo) < 0.9 * (bhi - blo)))
        prov = NetworkProvider(m, PLANT)
        for j in range(len(ne) - 1):
            nus = np.linspace(ne[j], ne[j + 1], 65)
            for i in range(len(xe) - 1):
                xs = np.linspace(xe[i], xe[i + 1], 5)
                plo, phi = prov.points(xs, nus, [(0, 1)])[(0, 1)]
                tol = 1e-9 * (1.0 + np.abs(phi))
                assert np.all(plo >= lo[j, i] - tol) and np.all(phi <= hi[j, i] + tol), (seed, j, i)
    assert tighter >= 10  # the hull is really exercised, not only the pattern-free cells


def test_the_user_api_certify_is_the_function_and_importing_it_needs_no_torch():
    """``from workbench import certify`` gives the function (the package docstring's promise),
    and neither ``import workbench`` nor the certify package imports torch."""
    import subprocess
    import sys

    code = ("import sys, workbench\n"
            "from workbench import certify, Certificate\n"
            "import workbench.certify.search.runners\n"
            "from workbench.certify.certificate import certify as f\n"
            "assert certify is f and workbench.certify is f, certify\n"
            "assert Certificate.__module__ == 'workbench.certify.certificate'\n"
            "assert 'torch' not in sys.modules\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
