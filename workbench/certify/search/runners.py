"""Evaluating the cell partition of :mod:`.branch_bound` in parallel, on a Dask cluster (``--scheduler``).

The per-cell bounds of :func:`.cells.block_bounds` are independent of each other (the
partition is embarrassingly parallel), so a round of the branch and bound — the uniform
grid's ν-row blocks, or the worst cells' sub-grids — is a list of blocks
``(x_edges, nu_edges)`` that any worker can evaluate.  A *runner* maps that list to the
list of per-block results:

* :class:`LocalRunner` — in this process, one block after the other (the default);
* :class:`DaskRunner` — the blocks in chunks on a ``distributed`` cluster.

What travels to a worker is a :class:`ProviderSpec` (plain strings and numbers: the model's
checkpoint path and weights sha256, the plant spec, B_ν) and the blocks; each worker rebuilds
the two enclosure providers from the spec once (:func:`providers`, cached per process) and
checks that the checkpoint it reads is the one the client certified (same sha256), so a
stale copy on a remote machine is refused instead of certifying another network.  The
numbers a worker returns are computed by the same code on the same inputs as locally; the
merge in :mod:`.branch_bound` is in block order, so a Dask run gives the local run's bounds.
"""

from __future__ import annotations

import math
import functools
import contextlib
import pathlib
from dataclasses import dataclass


from ...errors import InputError
from ...scheduler import connect


@dataclass(frozen=True)
class ProviderSpec:
    """Everything a worker needs to rebuild the providers: the network's checkpoint (None:
    the zero 'network', for the kernel's own sups), its identity
    (:func:`workbench.operator.io.network_identity`: weights and architecture), the plant, B_ν."""

    model_path: str | None
    model_identity: str | None
    plant_spec: str
    B_nu: float
    linear_jet: bool = False  # NetworkProvider(linear_jet=...): the certificate's recorded setting
    anchor_spacing: float | None = None  # kernel_provider(anchor_spacing=...): likewise
    kernel_x_order: int = 3  # kernel_provider(x_order=...): 4 for the third-order Taylor form
    linear_jet_order: int = 3  # NetworkProvider(linear_jet_order=...): likewise 4 with it
    box: tuple = ()  # a parameter box ((name, lo, hi), ...): kernel_provider / NetworkProvider(box=...)
    cross_slopes: bool = False  # NetworkProvider(cross_slopes=...): the recipe's

    @classmethod
    def for_recipe(cls, model_path, model_identity, plant_spec: str, B_nu: float, recipe, box: tuple = ()):
        """The spec of the providers :func:`..certificate.enclosures` builds from ``recipe``
        (:class:`..recipe.Recipe`), so that a worker's bounds are the local run's."""
        return cls(model_path, model_identity, plant_spec, B_nu, recipe.linear_jet, recipe.kernel_anchor_spacing,
                   recipe.kernel_x_order, recipe.linear_jet_order, box, recipe.cross_slopes)


@functools.lru_cache(maxsize=4)
def providers(spec: ProviderSpec):
    """(kernel provider, network provider) for ``spec``, built once per worker process."""
    from ...operator.io import load_model, network_identity
    from ...plants import from_spec
    from ..enclose.kernel_provider import kernel_provider
    from ..enclose.network.provider import NetworkProvider
    from .cells import ZeroProvider

    plant = from_spec(spec.plant_spec)
    box = {n: (lo, hi) for n, lo, hi in spec.box}
    kernel = kernel_provider(plant, spec.B_nu, anchor_spacing=spec.anchor_spacing, x_order=spec.kernel_x_order,
                             box=box)
    if spec.model_path is None:
        return kernel, ZeroProvider()
    path = pathlib.Path(spec.model_path)
    if not path.exists():
        raise InputError(f"worker: model {spec.model_path!r} does not exist on this machine (--scheduler workers "
                         "must see the checkpoint at the same path)")
    ident = network_identity(path)
    if spec.model_identity is not None and ident != spec.model_identity:
        raise InputError(f"worker: model {spec.model_path!r} has identity {ident[:12]}…, the client certifies "
                         f"{spec.model_identity[:12]}…: a different network (weights or architecture)")
    return kernel, NetworkProvider(load_model(path), plant, linear_jet=spec.linear_jet,
                                   linear_jet_order=spec.linear_jet_order, box=box, cross_slopes=spec.cross_slopes)


def evaluate_blocks(spec: ProviderSpec, blocks, terms, taylor_order, batch: bool = False,
                    precise: bool = False) -> list[dict]:
    """The worker task: the blocks of :class:`LocalRunner`, with the spec's providers (the worker's
    profiler and monitors off meanwhile, :func:`workbench.scheduler.quiet_worker`)."""
    from ...scheduler import quiet_worker

    with quiet_worker():
        return LocalRunner(*providers(spec))(blocks, terms, taylor_order, batch=batch, precise=precise)


class LocalRunner:
    """Blocks evaluated here, in order, with the given providers."""

    preferred_blocks = 1

    def __init__(self, kernel, network):
        self.kernel, self.network = kernel, network

    def __call__(self, blocks, terms, taylor_order, batch: bool = False, precise: bool = False) -> list[dict]:
        """Per block, :func:`.cells.block_bounds`; ``batch``: equal-shape blocks together
        (:func:`.cells.blocks_bounds`, the worst-leaf phase's small sub-grids); ``precise``:
        the network's centre values in Arb."""
        from .cells import block_bounds, blocks_bounds

        if batch:
            return blocks_bounds(self.kernel, self.network, blocks, terms, taylor_order, precise)
        return [block_bounds(self.kernel, self.network, xe, ne, terms, taylor_order, precise) for xe, ne in blocks]


class DaskRunner:
    """Blocks evaluated on a Dask cluster, in about ``chunks_per_worker`` tasks per worker
    per round; results come back in block order.  A failed task (a worker lost, a worker
    that cannot read the checkpoint) raises, naming the scheduler."""

    def __init__(self, client, spec: ProviderSpec, chunks_per_worker: int = 2):
        self.client, self.spec = client, spec
        self.chunks_per_worker = int(chunks_per_worker)
        self.workers = max(1, len(client.scheduler_info().get("workers", {})))

    @property
    def preferred_blocks(self) -> int:
        return self.workers * self.chunks_per_worker

    def __call__(self, blocks, terms, taylor_order, batch: bool = False, precise: bool = False) -> list[dict]:
        blocks = list(blocks)
        if not blocks:
            return []
        size = max(1, math.ceil(len(blocks) / self.preferred_blocks))
        chunks = [blocks[i:i + size] for i in range(0, len(blocks), size)]
        futures = [self.client.submit(evaluate_blocks, self.spec, ch, tuple(terms), taylor_order, batch, precise,
                                     pure=False)
                   for ch in chunks]
        try:
            parts = self.client.gather(futures)
        except InputError:
            raise
        except Exception as exc:  # KilledWorker, CommClosedError, ...
            raise RuntimeError(f"a certify task failed on the Dask cluster: {type(exc).__name__}: {exc}") from exc
        return [r for part in parts for r in part]


@contextlib.contextmanager
def dask_runners(scheduler, specs: dict):
    """``{name: DaskRunner}`` for each :class:`ProviderSpec` on one client of ``scheduler``
    (an address, closed on exit, or a ``distributed.Client``, left open); ``{}`` when
    ``scheduler`` is None (the blocks then run here)."""
    if scheduler is None:
        yield {}
        return
    client, owned = connect(scheduler)
    try:
        yield {name: DaskRunner(client, spec) for name, spec in specs.items()}
    finally:
        if owned:
            client.close()
