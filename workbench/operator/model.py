"""The DeepONet that approximates the gain-scheduled kernel operator β ↦ k (Section V, Theorem 2).

Architecture (the paper's network, DeepXDE's ``DeepONetCartesianProd``)
-----------------------------------------------------------------------
Branch input: the vector u ∈ ℝ^{G+1} of β(·, ν) sampled on the sensor grid s_1 … s_G with
ν inserted at position ``nu_index`` (the paper notebook: s = linspace(0.01, 1, 100) and ν
*before the last entry*, u = [β(s_1) … β(s_99), ν, β(s_100)], ``nu_index = 99``).
Trunk input: a point t ∈ ℝ.  With MLPs g (branch) and f (trunk),

    k̂(t) = Σ_{q=1}^{p} g_q(u) σ(f_q(t)) + b,                         (Theorem `DeepOnet`)

where each MLP applies the activation σ after every layer but its last, and σ is applied
once more to the trunk's output (exactly DeepXDE's forward pass).  The paper's sizes
(branch [101, 512, 256, 256], trunk [1, 128, 256], ReLU) give 282,625 parameters.

Output order.  Our own models output k̂(x) at trunk point t = x.  The paper notebook's
targets are ``np.flip(kappa)``: its network at t = s_j returns k(s_{G+1-j}), so a model
imported from it has ``output_reversed=True``, meaning k̂(x) = N(s_1 + s_G - x);
:meth:`OperatorModel.predict` and :func:`derivatives` undo that, so callers always get
k̂ in natural order on ``model.grid``.

Derivatives (what certification needs, Lemma `M_Lipschitzness`, Theorems 2 and 4)
----------------------------------------------------------------------------------
Because the network is separable, k̂(x, ν) = g(u(ν))·σ(f(t(x))) + b, and

    ∂_ν k̂  = (J_g(u) u_ν)·σ(f(t)),        u_ν = [β_ν(s_1, ν) …, 1 (at nu_index), … β_ν(s_G, ν)],
    ∂_x k̂  = g(u)·(σ∘f)'(t) t_x,
    ∂_xν k̂ = (J_g(u) u_ν)·(σ∘f)'(t) t_x,

so ∂_ν acts through both the β samples (chain rule with β_ν) and ν itself.  The two
Jacobian–vector products are forward-mode tangents propagated layer by layer
(:meth:`MLP.forward_tangent`), written out explicitly so they are differentiable with
respect to the weights (the Sobolev training loss uses them) and exact in float64.
With ReLU the x-derivatives are piecewise constant and ∂_x of σ∘f is a step function:
the smoothness the derivative conditions of Theorems 2 and 4 ask for needs tanh or SiLU.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn
from ..errors import InputError

ACTIVATIONS = ("relu", "tanh", "silu")
PAPER_BRANCH = (101, 512, 256, 256)
PAPER_TRUNK = (1, 128, 256)


def paper_grid() -> np.ndarray:
    """The paper notebook's sensor and trunk grid, x = linspace(0.01, 1, 100)."""
    return np.linspace(0.01, 1.0, 100)


@dataclass(frozen=True)
class ModelConfig:
    """Architecture and input layout of a DeepONet.

    ``grid``: the G sensor points of β, which are also the points the model outputs on.
    ``nu_index``: where ν is inserted into the branch input (length G + 1); the paper
    notebook uses G - 1 (before the last entry).
    ``output_reversed``: the network at trunk point s_j returns k at s_{G+1-j} (the paper
    notebook's flipped targets); ``predict`` flips back.
    """

    branch: tuple[int, ...] = PAPER_BRANCH
    trunk: tuple[int, ...] = PAPER_TRUNK
    activation: str = "relu"
    grid: tuple[float, ...] = field(default_factory=lambda: tuple(paper_grid().tolist()))
    nu_index: int = 99
    output_reversed: bool = False

    def __post_init__(self):
        branch = tuple(int(v) for v in self.branch)
        trunk = tuple(int(v) for v in self.trunk)
        object.__setattr__(self, "branch", branch)
        object.__setattr__(self, "trunk", trunk)
        object.__setattr__(self, "grid", tuple(float(v) for v in self.grid))
        if len(branch) < 2 or any(v < 1 for v in branch):
            raise InputError(f"branch sizes must be >= 2 positive integers, got {branch}")
        if len(trunk) < 2 or any(v < 1 for v in trunk):
            raise InputError(f"trunk sizes must be >= 2 positive integers, got {trunk}")
        if trunk[0] != 1:
            raise InputError(f"trunk input size must be 1 (the point x), got {trunk[0]}")
        if branch[-1] != trunk[-1]:
            raise InputError(f"branch and trunk output sizes must agree, got {branch[-1]} and {trunk[-1]}")
        if self.activation not in ACTIVATIONS:
            raise InputError(f"activation must be one of {ACTIVATIONS}, got {self.activation!r}")
        g = np.asarray(self.grid)
        if g.size < 2 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0) or g[0] < 0 or g[-1] > 1:
            raise InputError("grid must be >= 2 strictly increasing points in [0, 1]")
        if branch[0] != g.size + 1:
            raise InputError(
                f"branch input size must be len(grid) + 1 = {g.size + 1} (β samples plus ν), got {branch[0]}"
            )
        if not (isinstance(self.nu_index, (int, np.integer)) and 0 <= self.nu_index <= g.size):
            raise InputError(f"nu_index must be an integer in [0, {g.size}], got {self.nu_index!r}")
        object.__setattr__(self, "nu_index", int(self.nu_index))
        object.__setattr__(self, "output_reversed", bool(self.output_reversed))

    @property
    def grid_array(self) -> np.ndarray:
        return np.asarray(self.grid, dtype=float)

    def to_json(self) -> dict:
        return {
            "branch": list(self.branch),
            "trunk": list(self.trunk),
            "activation": self.activation,
            "grid": list(self.grid),
            "nu_index": self.nu_index,
            "output_reversed": self.output_reversed,
        }

    @classmethod
    def from_json(cls, d: dict) -> "ModelConfig":
        if not isinstance(d, dict):
            raise InputError("architecture must be a JSON object")
        known = {"branch", "trunk", "activation", "grid", "nu_index", "output_reversed"}
        missing = known - set(d)
        if missing:
            raise InputError(f"architecture is missing {sorted(missing)}")
        return cls(**{k: d[k] for k in known})


def paper_config(activation: str = "relu", grid=None, nu_index: int | None = None) -> ModelConfig:
    """The paper's sizes; ``grid`` (default the notebook grid) fixes the branch input size."""
    g = paper_grid() if grid is None else np.asarray(grid, dtype=float)
    idx = g.size - 1 if nu_index is None else nu_index
    return ModelConfig(
        branch=(g.size + 1, 512, 256, 256),
        trunk=(1, 128, 256),
        activation=activation,
        grid=tuple(g.tolist()),
        nu_index=idx,
    )


# ---------------------------------------------------------------------------
# Activations and their derivatives (for the explicit forward-mode tangents)
# ---------------------------------------------------------------------------


def _act(name: str, z: torch.Tensor) -> torch.Tensor:
    if name == "relu":
        return torch.relu(z)
    if name == "tanh":
        return torch.tanh(z)
    return nn.functional.silu(z)


def _act_and_slope(name: str, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """σ(z) and σ'(z): relu' = 1[z > 0], tanh' = 1 - tanh², silu' = s(1 + z(1 - s)), s = sigmoid(z)."""
    if name == "relu":
        return torch.relu(z), (z > 0).to(z.dtype)
    if name == "tanh":
        a = torch.tanh(z)
        return a, 1.0 - a * a
    s = torch.sigmoid(z)
    return z * s, s * (1.0 + z * (1.0 - s))


class MLP(nn.Module):
    """DeepXDE's FNN: Linear layers, the activation after every layer but the last.

    The layers live in ``self.linears`` so the state_dict keys (``linears.{i}.weight``)
    match DeepXDE's.  Weights are Glorot-normal and biases zero, as in the paper.
    """

    def __init__(self, sizes: tuple[int, ...], activation: str):
        super().__init__()
        self.activation = activation
        self.linears = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        for lin in self.linears:
            nn.init.xavier_normal_(lin.weight)
            nn.init.zeros_(lin.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for lin in self.linears[:-1]:
            x = _act(self.activation, lin(x))
        return self.linears[-1](x)

    def forward_tangent(self, x: torch.Tensor, dx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(y, J_y(x) dx): the output and its directional derivative along ``dx``."""
        for lin in self.linears[:-1]:
            z = lin(x)
            dz = dx @ lin.weight.T
            x, slope = _act_and_slope(self.activation, z)
            dx = slope * dz
        last = self.linears[-1]
        return last(x), dx @ last.weight.T


class DeepONet(nn.Module):
    """k̂ = einsum("bi,ni->bn", branch(u), σ(trunk(t))) + b (DeepXDE ``DeepONetCartesianProd``)."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        self.branch = MLP(config.branch, config.activation)
        self.trunk = MLP(config.trunk, config.activation)
        self.b = nn.Parameter(torch.tensor(0.0))

    def trunk_features(self, t: torch.Tensor) -> torch.Tensor:
        """σ(f(t)) for trunk points t of shape (N, 1)."""
        return _act(self.config.activation, self.trunk(t))

    def trunk_features_tangent(self, t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """σ(f(t)) and its derivative with respect to the scalar t, each (N, p)."""
        y, dy = self.trunk.forward_tangent(t, torch.ones_like(t))
        a, slope = _act_and_slope(self.config.activation, y)
        return a, slope * dy

    def forward(self, u: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """u: (B, G+1) branch inputs; t: (N, 1) trunk points → (B, N)."""
        return torch.einsum("bi,ni->bn", self.branch(u), self.trunk_features(t)) + self.b


DTYPES = ("float64", "float32")


def _torch_dtype(dtype: str) -> torch.dtype:
    """The torch dtype of an evaluation arithmetic name ("float64" or "float32")."""
    if dtype == "float64":
        return torch.float64
    if dtype == "float32":
        return torch.float32
    raise InputError(f"dtype must be one of {', '.join(DTYPES)}, got {dtype!r}")


def count_parameters(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())


def branch_input(beta: np.ndarray | torch.Tensor, nu, nu_index: int):
    """Insert ν into the β samples at ``nu_index`` (works for numpy arrays and tensors)."""
    if isinstance(beta, torch.Tensor):
        nu_t = torch.as_tensor(nu, dtype=beta.dtype).reshape(-1, 1)
        return torch.cat([beta[:, :nu_index], nu_t, beta[:, nu_index:]], dim=1)
    nu = np.asarray(nu, dtype=float).reshape(-1, 1)
    return np.concatenate([beta[:, :nu_index], nu, beta[:, nu_index:]], axis=1)


def _check_batch(beta, nu, G: int, name: str = "beta") -> tuple[np.ndarray, np.ndarray]:
    try:
        beta = np.asarray(beta, dtype=np.float64)
        nu = np.asarray(nu, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} and nu must be numeric arrays") from None
    if beta.ndim != 2 or beta.shape[1] != G:
        raise InputError(f"{name} must have shape (m, {G}) (samples on the model grid), got {beta.shape}")
    if nu.ndim != 1 or nu.shape[0] != beta.shape[0]:
        raise InputError(f"nu must have shape ({beta.shape[0]},) to match {name}, got {nu.shape}")
    if not np.all(np.isfinite(beta)):
        raise InputError(f"{name} contains NaN or inf")
    if not np.all(np.isfinite(nu)):
        raise InputError("nu contains NaN or inf")
    return beta, nu


def _check_points(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or x.size == 0:
        raise InputError(f"x must be a non-empty 1-D array of points, got shape {x.shape}")
    if not np.all(np.isfinite(x)) or np.any(x < 0) or np.any(x > 1):
        raise InputError("x must be finite points in [0, 1]")
    return x


class OperatorModel:
    """A trained DeepONet with its layout and provenance; evaluation in float64.

    ``net`` is the float32 training network; ``metadata`` the JSON sidecar's provenance
    (training ranges, plant family, seed, data hash, versions).  The float64 copy used by
    :meth:`predict` and :func:`derivatives` is made on first use (call :meth:`refresh`
    after changing ``net``'s weights).
    """

    def __init__(self, config: ModelConfig, net: DeepONet | None = None, metadata: dict | None = None):
        self.config = config
        self.net = net if net is not None else DeepONet(config)
        self.metadata = dict(metadata or {})
        self._nets: dict = {}  # dtype name → an evaluation copy (float64 is ``net64()``)
        self._grid_features: dict = {}
        self.source = None  # the checkpoint folder it was loaded from (workbench.operator.io.load_model)
        self._warned: set = set()

    @property
    def grid(self) -> np.ndarray:
        """The x points the model reads β on and outputs k̂ on."""
        return self.config.grid_array

    def refresh(self) -> None:
        """Rebuild the evaluation copies (float64 and any other dtype) from ``net``."""
        self._nets = {}
        self._grid_features = {}

    def net64(self) -> DeepONet:
        return self.net_in("float64")

    def net_in(self, dtype: str = "float64") -> DeepONet:
        """An evaluation copy of ``net`` in ``dtype`` ("float64", the default and what a certificate
        of arithmetic "exact" bounds, or "float32", torch's default: see
        :mod:`workbench.certify.float_error` for what a certificate covers in each)."""
        torch_dtype = _torch_dtype(dtype)
        if dtype not in self._warned:
            self._warned.add(dtype)
            from .coverage import uncovered_warning

            text = uncovered_warning(self.source, dtype)
            if text is not None:
                import warnings

                warnings.warn(text, stacklevel=3)
        if dtype not in self._nets:
            net = copy.deepcopy(self.net).to(torch_dtype)
            net.eval()
            for p in net.parameters():
                p.requires_grad_(False)
            self._nets[dtype] = net
        return self._nets[dtype]

    def trunk_points(self, x: np.ndarray) -> np.ndarray:
        """Trunk coordinate t(x): x itself, or s_1 + s_G - x for a reversed-output model."""
        if self.config.output_reversed:
            g = self.config.grid
            return (g[0] + g[-1]) - x
        return x

    def _features_on_grid(self, dtype: str = "float64") -> torch.Tensor:
        if dtype not in self._grid_features:
            grid = torch.as_tensor(self.grid, dtype=torch.float64).reshape(-1, 1).to(_torch_dtype(dtype))
            with torch.no_grad():
                self._grid_features[dtype] = self.net_in(dtype).trunk_features(grid)
        return self._grid_features[dtype]

    def __call__(self, beta, nu, x=None, dtype: str = "float64") -> np.ndarray:
        """k̂ for each row of β samples: on ``model.grid`` (:meth:`predict`), or at points ``x``
        (:meth:`predict_at`), evaluated in ``dtype`` ("float64" or "float32")."""
        return self.predict(beta, nu, dtype=dtype) if x is None else self.predict_at(beta, nu, x, dtype=dtype)

    def predict(self, beta, nu, dtype: str = "float64") -> np.ndarray:
        """k̂ on ``model.grid`` for each row: one batched float64 forward call.

        ``beta``: (m, len(grid)) β(grid_j, ν_i) samples; ``nu``: (m,).  ν is inserted into the
        branch input at ``nu_index`` here (the paper notebook: before the last entry).
        Returns (m, len(grid)) float64, k̂[i, j] ≈ k(grid_j, ν_i) in natural order.
        The trunk features on the grid are computed once and cached, so a call costs one
        branch pass and one (m, p)×(p, G) product (≈0.2 ms for m = 1 on one CPU thread).
        For one call per time step on a shared CPU use ``torch.set_num_threads(1)``: a
        2-thread pool stalls on such small products when the other core is busy.
        ``dtype``: "float64" (default) or "float32" (the inputs are rounded to it; the result is
        returned as float64 numbers).
        """
        G = len(self.config.grid)
        beta, nu = _check_batch(beta, nu, G)
        net = self.net_in(dtype)
        u = torch.from_numpy(branch_input(beta, nu, self.config.nu_index)).to(_torch_dtype(dtype))
        with torch.no_grad():
            out = net.branch(u) @ self._features_on_grid(dtype).T + net.b
        k = out.double().numpy()
        return np.ascontiguousarray(k[:, ::-1]) if self.config.output_reversed else k

    def predict_at(self, beta, nu, x, dtype: str = "float64") -> np.ndarray:
        """k̂(x_j, ν_i) at arbitrary points x ∈ [0, 1] (the trunk is evaluated at t(x)), in ``dtype``."""
        beta, nu = _check_batch(beta, nu, len(self.config.grid))
        x = _check_points(x)
        td = _torch_dtype(dtype)
        net = self.net_in(dtype)
        u = torch.from_numpy(branch_input(beta, nu, self.config.nu_index)).to(td)
        t = torch.from_numpy(self.trunk_points(x)).reshape(-1, 1).to(td)
        with torch.no_grad():
            return net(u, t).double().numpy()

    def predict_plant(self, plant, nus, dtype: str = "float64") -> np.ndarray:
        """k̂ on ``model.grid`` for β = plant.beta(grid, ν) at each ν in ``nus``, in ``dtype``."""
        nus = np.atleast_1d(np.asarray(nus, dtype=float))
        beta = plant.samples(self.grid, nus)["beta"]
        return self.predict(beta, nus, dtype=dtype)

    def describe(self) -> dict:
        return {
            "architecture": self.config.to_json() | {"parameters": count_parameters(self.net)},
            **self.metadata,
        }


def derivatives(model: OperatorModel, plant, nus, x=None) -> dict[str, np.ndarray]:
    """k̂, ∂_ν k̂, ∂_x k̂, ∂_xν k̂ of the network for β = plant's β(·, ν), in float64.

    ∂_ν acts through the β samples (chain rule with β_ν(s_j, ν)) and through ν itself;
    see the module docstring.  ``x`` defaults to ``model.grid``; any points in [0, 1]
    are allowed (the trunk is a function of x).  Each array has shape (len(nus), len(x)).
    """
    nus = np.atleast_1d(np.asarray(nus, dtype=float))
    if nus.ndim != 1 or not np.all(np.isfinite(nus)):
        raise InputError("nus must be a finite 1-D array")
    s = plant.samples(model.grid, nus)
    return derivatives_from_samples(model, s["beta"], s["beta_nu"], nus, x)


def derivatives_from_samples(model: OperatorModel, beta, beta_nu, nu, x=None, dtype: str = "float64") -> dict[str, np.ndarray]:
    """As :func:`derivatives`, from β and β_ν samples on ``model.grid`` (arrays (m, G)) and ν (m,).

    ``dtype`` "float32": the network and its inputs (β, β_ν, ν, the trunk points) rounded to
    float32 and every operation done in it — the evaluation whose rounding error
    :func:`workbench.certify.float_error.allowance` bounds; the results are returned as float64."""
    G = len(model.config.grid)
    beta, nu = _check_batch(beta, nu, G)
    beta_nu, _ = _check_batch(beta_nu, nu, G, "beta_nu")
    x = model.grid if x is None else _check_points(x)
    idx = model.config.nu_index
    u = branch_input(beta, nu, idx)
    du = branch_input(beta_nu, np.ones_like(nu), idx)
    td = _torch_dtype(dtype)
    net = model.net_in(dtype)
    t = torch.from_numpy(model.trunk_points(x)).reshape(-1, 1).to(td)
    sign = -1.0 if model.config.output_reversed else 1.0
    with torch.no_grad():
        g, g_nu = net.branch.forward_tangent(torch.from_numpy(u).to(td), torch.from_numpy(du).to(td))
        f, f_t = net.trunk_features_tangent(t)
        k = g @ f.T + net.b
        k_nu = g_nu @ f.T
        k_x = sign * (g @ f_t.T)
        k_xnu = sign * (g_nu @ f_t.T)
    return {"k": k.double().numpy(), "k_nu": k_nu.double().numpy(), "k_x": k_x.double().numpy(),
            "k_xnu": k_xnu.double().numpy()}


def sobolev_outputs(
    net: DeepONet, u: torch.Tensor, du: torch.Tensor, t: torch.Tensor, want_x: bool
) -> dict[str, torch.Tensor]:
    """Differentiable (k̂, ∂_ν k̂[, ∂_x k̂, ∂_xν k̂]) on trunk points t, for training.

    ``u``: branch inputs (B, G+1); ``du``: their ν-tangent (β_ν samples with 1 at ν's slot).
    Natural output order (t = x) is assumed, as for every model trained here.
    """
    g, g_nu = net.branch.forward_tangent(u, du)
    if want_x:
        f, f_t = net.trunk_features_tangent(t)
    else:
        f = net.trunk_features(t)
    out = {"k": g @ f.T + net.b, "k_nu": g_nu @ f.T}
    if want_x:
        out["k_x"] = g @ f_t.T
        out["k_xnu"] = g_nu @ f_t.T
    return out
