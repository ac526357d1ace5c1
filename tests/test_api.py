"""The Python API as a user meets it (issue 23): numpydoc sections on the public functions,
short reprs of the results, plot helpers that return Axes, and certify's progress bar on by
default on a terminal (off elsewhere)."""

from __future__ import annotations

import inspect
import io

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import workbench  # noqa: E402
from workbench import plants  # noqa: E402

FUNCTIONS = [n for n in workbench.__all__ if inspect.isfunction(getattr(workbench, n))]


def test_the_api_has_its_functions():
    assert {"from_spec", "to_spec", "estimate_bounds", "solve_kernel", "constants", "simulate", "roa_sweep",
            "certify", "fit_single_plant", "plot_trajectory", "plot_omega"} <= set(FUNCTIONS)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_public_function_has_numpydoc_sections(name):
    doc = inspect.getdoc(getattr(workbench, name))
    assert doc, name
    for section in ("Parameters", "Returns"):
        assert f"\n{section}\n{'-' * len(section)}\n" in doc, (name, section)
    documented = {ln.split(" :")[0].strip() for ln in doc.split("Parameters\n----------\n")[1].split("\n\n")[0]
                  .splitlines() if ln and not ln.startswith(" ")}
    names = set()
    for part in documented:  # "nx, nnu" documents two
        names |= {p.strip().lstrip("*") for p in part.split(",")}
    params = {p for p in inspect.signature(getattr(workbench, name)).parameters}
    assert params <= names | {"kw"}, (name, params - names)


def _short(text: str) -> None:
    assert len(text) < 400 and "array(" not in text and "\n" not in text, text


def test_short_reprs_of_the_results():
    plant = plants.exponential()
    sol = workbench.solve_kernel(plant, np.linspace(-0.1, 0.1, 5), n=64)
    _short(repr(sol))
    assert repr(sol).startswith("KernelSolution(n=64, nus=5 in [-0.1, 0.1]")
    c = workbench.constants("full-kernel", 1.0, (1.0, 0.5, 1.0, 0.5), 0.1)
    _short(repr(c))
    assert "eps_star=10^" in repr(c) and "Omega0=10^" in repr(c)
    from workbench.simulate.schemes import grid

    x = grid("accurate", 32)
    res = workbench.simulate(plant, "gs-exact", np.vstack([0.1 * np.cos(np.pi * x)] * 3), scheme="accurate",
                             n=32, dt=1 / 32, T=0.5, record_state=True)
    _short(repr(res))
    assert repr(res).startswith("SimResult(batch=3, scheme='accurate'")
    from workbench.roa import RoaResult

    _short(repr(RoaResult((), "r.jsonl", 0, 0)))


def test_plot_helpers_return_axes_and_write_no_file(tmp_path, monkeypatch):
    from matplotlib.axes import Axes

    from workbench.simulate.plot import save
    from workbench.simulate.schemes import grid

    monkeypatch.chdir(tmp_path)
    plant = plants.exponential()
    x = grid("accurate", 32)
    res = workbench.simulate(plant, "open", (0.1 * np.cos(np.pi * x))[None], scheme="accurate", n=32, dt=1 / 32,
                             T=0.5, record_state=True)
    axes = workbench.plot_trajectory(res)
    assert len(axes) == 2 and all(isinstance(a, Axes) for a in axes)
    ax = workbench.plot_omega([("run", res.t, res.omega[0])])
    assert isinstance(ax, Axes) and ax.get_lines()
    assert list(tmp_path.iterdir()) == []
    save(ax, tmp_path / "omega.png")
    save(axes, tmp_path / "u.png")
    assert (tmp_path / "omega.png").stat().st_size > 0 and (tmp_path / "u.png").stat().st_size > 0


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _tiny_model():
    import torch

    from workbench.operator.model import DeepONet, ModelConfig, OperatorModel

    torch.manual_seed(0)
    cfg = ModelConfig(branch=(101, 4, 4), trunk=(1, 4, 4), activation="tanh")
    net = DeepONet(cfg)
    with torch.no_grad():
        for p in net.parameters():
            p.mul_(0.01)
    return OperatorModel(cfg, net, {})


def test_certify_shows_progress_by_default_on_a_terminal_only(monkeypatch):
    from workbench.certify.certificate import _TerminalBar

    model = _tiny_model()
    kw = dict(approaches=("gain-only",), cs=[1.0], budget=workbench.Budget(20),
              recipe=workbench.Recipe.for_model(model, plants.exponential(), start=(8, 2), ratio=1.5))
    tty = _Tty()
    monkeypatch.setattr("sys.stderr", tty)
    cert = workbench.certify(model, plants.exponential(), 0.1, **kw)
    assert "certify" in tty.getvalue() and "cells" in tty.getvalue(), tty.getvalue()
    _short(repr(cert))
    assert repr(cert).startswith(f"Certificate({cert.verdict}, approaches=('gain-only',)")
    quiet = _Tty()
    monkeypatch.setattr("sys.stderr", quiet)
    workbench.certify(model, plants.exponential(), 0.1, progress=None, **kw)
    assert quiet.getvalue() == ""
    monkeypatch.setattr("sys.stderr", io.StringIO())  # not a terminal: no bar
    assert _TerminalBar.when_a_terminal() is None
    with pytest.raises(workbench.InputError, match="progress"):
        workbench.certify(model, plants.exponential(), 0.1, progress="yes", **kw)
