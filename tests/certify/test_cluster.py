"""certify on a Dask cluster (``--scheduler``): the same bounds and verdicts as in-process,
the workers rebuild the providers from the spec, and a stale checkpoint or a dead scheduler
is refused with the argument named."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench import plants
from workbench.certify import certify
from workbench.certify.search import runners as cluster
from workbench.operator.io import network_identity
from workbench.certify.search.runners import LocalRunner, ProviderSpec, evaluate_blocks, providers
from workbench.certify.enclose.kernel_provider import kernel_provider
from workbench.certify.enclose.network.provider import NetworkProvider
from workbench.certify.search.branch_bound import grid_bounds, sup_bounds
from workbench.cli import main
from workbench.certify.recipe import Budget, Recipe
from workbench.errors import InputError
from workbench.operator.io import save_model

from .test_certify import _net

PLANT = plants.exponential()
B_NU = 0.1
RECIPE = Recipe.default("tanh", PLANT, start=(8, 2), ratio=1.2)
SETTINGS = dict(cs=[1.0, 2.0], recipe=RECIPE, budget=Budget(60))


# the cluster is the run's one `dask_cluster` (tests/conftest.py): processes, so the spec and the
# blocks really are pickled and the providers rebuilt; its tests share one xdist worker
DASK = pytest.mark.xdist_group("dask")


@pytest.fixture()
def model_path(tmp_path):
    path = tmp_path / "net"
    save_model(_net("tanh", 11, width=6, scale=2.0), path)
    return path


def test_worker_providers_give_the_local_bounds(model_path):
    from workbench.operator.io import load_model

    sha = network_identity(model_path)
    spec = ProviderSpec(str(model_path), sha, plants.to_spec(PLANT), B_NU)
    xe, ne = np.linspace(0, 1, 9), np.linspace(-B_NU, B_NU, 5)
    remote = evaluate_blocks(spec, [(xe, ne[:3]), (xe, ne[2:])], ("k", "k_nu", "k_x", "k_xnu"), 2)
    local = grid_bounds(kernel_provider(PLANT, B_NU), NetworkProvider(load_model(model_path), PLANT), xe, ne,
                        ("k", "k_nu", "k_x", "k_xnu"), 2)
    for t in local.upper:
        np.testing.assert_allclose(np.concatenate([r["upper"][t] for r in remote]), local.upper[t], rtol=1e-12)
        assert np.all(np.concatenate([r["upper"][t] for r in remote]) > 0)
    # the zero network: the kernel's own bounds
    zspec = ProviderSpec(None, None, plants.to_spec(PLANT), B_NU)
    z = evaluate_blocks(zspec, [(xe, ne)], ("k",), 2)[0]["upper"]["k"]
    k = PLANT.closed_form_kernel(np.linspace(0, 1, 65)[None, :], np.linspace(-B_NU, B_NU, 17)[:, None])[0]
    assert np.max(np.abs(k)) <= np.max(z) <= 1.2 * np.max(np.abs(k))


def test_a_stale_checkpoint_on_a_worker_is_refused(model_path, tmp_path):
    spec = ProviderSpec(str(model_path), "0" * 64, plants.to_spec(PLANT), B_NU)
    providers.cache_clear()
    with pytest.raises(InputError, match="different network"):
        providers(spec)
    with pytest.raises(InputError, match="does not exist"):
        providers(ProviderSpec(str(tmp_path / "gone"), None, plants.to_spec(PLANT), B_NU))


@pytest.mark.slow  # 35 s; the whole certificate on Dask = local: test_dask_certificate_equals_the_local_one
@DASK
def test_dask_branch_and_bound_equals_the_local_one(dask_cluster, model_path):
    from distributed import Client

    from workbench.operator.io import load_model

    sha = network_identity(model_path)
    kern, net = kernel_provider(PLANT, B_NU), NetworkProvider(load_model(model_path), PLANT)
    # a cell budget, not a time budget, so that both runs refine the same cells: the uniform
    # phase (ν-row blocks spread over the workers) and then worst-cell rounds
    kw = dict(start=(8, 2), ratio=1.0001, max_uniform_cells=2**7, max_cells=2**9, max_seconds=1e4)
    local = sup_bounds(kern, net, (-B_NU, B_NU), **kw)
    with Client(dask_cluster.scheduler_address) as client:
        runner = cluster.DaskRunner(client, ProviderSpec(str(model_path), sha, plants.to_spec(PLANT), B_NU))
        assert runner.preferred_blocks == 4
        remote = sup_bounds(kern, net, (-B_NU, B_NU), runner=runner, **kw)
        # a worker that reads another checkpoint at that path refuses it, and the client says so
        stale = cluster.DaskRunner(client, ProviderSpec(str(model_path), "0" * 64, plants.to_spec(PLANT), B_NU))
        with pytest.raises(InputError, match="different network"):
            stale([(np.linspace(0, 1, 3), np.linspace(-B_NU, B_NU, 3))], ("k",), 2)
    assert local.cells == remote.cells > 2**7 and len(local.rounds) == len(remote.rounds) > 3
    for q in list(local.terms):
        a, b = local.terms[q], remote.terms[q]
        assert a.upper == pytest.approx(b.upper, rel=1e-12) and a.lower == pytest.approx(b.lower, rel=1e-12)
    for q in local.sums:
        assert local.sums[q].upper == pytest.approx(remote.sums[q].upper, rel=1e-12)


@pytest.mark.slow  # 34 s; Dask = local also by test_parameter_boxes_on_dask_give_the_local_boxes_and_bounds and test_cli_certify_quick_on_a_scheduler
@DASK
def test_dask_certificate_equals_the_local_one(dask_cluster, model_path):
    local = certify(str(model_path), PLANT, B_NU, **SETTINGS)
    remote = certify(str(model_path), PLANT, B_NU, scheduler=dask_cluster.scheduler_address, **SETTINGS)
    assert [p.verdict for p in local.per_c] == [p.verdict for p in remote.per_c]
    assert local.bounds.cells == remote.bounds.cells
    for q in local.bounds.terms:
        assert local.bounds.terms[q].upper == pytest.approx(remote.bounds.terms[q].upper, rel=1e-12)
    # tightened: the kernel's own sups (the zero network) run on the cluster too, and are
    # upper bounds of the closed-form kernel's sups (their budget is time, so neither compared with
    # the local run nor held to a tightness: how far they refined depends on the machine's load)
    t_remote = certify(str(model_path), PLANT, B_NU, variant="tightened", scheduler=dask_cluster.scheduler_address,
                       **(SETTINGS | {"budget": Budget(60, 300)}))
    xs, nus = np.linspace(0, 1, 257), np.linspace(-B_NU, B_NU, 33)
    k = PLANT.closed_form_kernel(xs[None, :], nus[:, None])
    for i, t in enumerate(("k", "k_nu", "k_x", "k_xnu")):
        assert np.max(np.abs(k[i])) <= t_remote.tightened_sups[t] and np.isfinite(t_remote.tightened_sups[t])


def test_the_runner_splits_a_round_into_blocks_for_the_workers():
    calls = []

    class Counting(LocalRunner):
        preferred_blocks = 4

        def __call__(self, blocks, terms, taylor_order):
            calls.append(len(blocks))
            return super().__call__(blocks, terms, taylor_order)

    kern = kernel_provider(PLANT, B_NU)
    net = NetworkProvider(_net("tanh", 12), PLANT)
    xe, ne = np.linspace(0, 1, 17), np.linspace(-B_NU, B_NU, 9)
    split = grid_bounds(kern, net, xe, ne, ("k", "k_nu"), 2, runner=Counting(kern, net))
    whole = grid_bounds(kern, net, xe, ne, ("k", "k_nu"), 2)
    assert calls == [4]
    for t in ("k", "k_nu"):
        assert split.upper[t].shape == (8, 16)
        np.testing.assert_allclose(split.upper[t], whole.upper[t], rtol=1e-12)


def test_an_in_memory_model_or_a_dead_scheduler_is_refused(model_path):
    with pytest.raises(InputError, match="checkpoint path"):
        certify(_net("tanh", 13), PLANT, B_NU, scheduler="tcp://127.0.0.1:9", **SETTINGS)
    from workbench import scheduler

    scheduler.CONNECT_TIMEOUT_S, old = 1, scheduler.CONNECT_TIMEOUT_S
    try:
        with pytest.raises(InputError, match="--scheduler"):
            certify(str(model_path), PLANT, B_NU, scheduler="tcp://127.0.0.1:9", **SETTINGS)
    finally:
        scheduler.CONNECT_TIMEOUT_S = old


@DASK
def test_cli_certify_quick_on_a_scheduler(dask_cluster, model_path, tmp_path, capsys):
    out = tmp_path / "cert"
    rc = main(["certify", str(model_path), "--plant", "exponential", "--B-nu", "0.1", "--c", "1,2", "--quick",
               "--scheduler", dask_cluster.scheduler_address, "--out", str(out), "--json"])
    js = json.loads(capsys.readouterr().out)
    assert rc == {"PASS": 0, "FAIL": 1, "UNDECIDED": 2}[js["verdict"]]
    assert main(["certify", "--check", str(tmp_path / "cert.json"), "--scheduler",
                 dask_cluster.scheduler_address]) == 0
