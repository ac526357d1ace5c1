"""ROA sweeps over many points: local processes, serial, or a Dask cluster; resumable."""

from __future__ import annotations

import concurrent.futures as cf
import os
import pathlib
import sys

from ..errors import InputError
from ..scheduler import connect
from .bisect import _find_boundary_json, find_boundary
from .points import PointResult, RoaPoint, RoaResult
from .storage import _append, load_results, repair_results


# ---------------------------------------------------------------------------
# Sweeps
# ---------------------------------------------------------------------------

def sweep_points(plant_specs, shapes, controllers, **common) -> list[RoaPoint]:
    """The grid of points plant × shape × controller with shared settings; a point whose
    controller uses no network (all but gs-operator) has no model and no strict range in its
    settings (its key and its record do not depend on which ``--model`` was given beside it)."""
    import dataclasses

    settings = common.pop("settings", None)
    no_model = (None if settings is None else
                dataclasses.replace(settings, model=None, model_sha256=None, strict_range=None))

    def own(c):
        if settings is None:
            return {}
        return {"settings": settings if c == "gs-operator" else no_model}

    return [RoaPoint(plant=p, shape=s, controller=c, **own(c), **common)
            for p in plant_specs for s in shapes for c in controllers]


def roa_sweep(points, *, results_path=None, workers: int | None = None, scheduler=None,
              progress: bool = True) -> RoaResult:
    """Find the stability boundary of every point by bisection; reuse finished points from ``results_path``.

    Parameters
    ----------
    points : iterable of RoaPoint
        Plant spec × initial-condition shape × controller, with settings
        (:func:`workbench.roa.sweep_points` builds a grid of them).
    results_path : str or path, optional
        A JSONL file: each finished point is appended as one line, and points already in it
        are read back instead of recomputed.
    workers : int, optional
        Process count for the local pool (default: ``os.cpu_count()``; 1 = serial, in this
        process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or client); when given, the points run on that cluster.
    progress : bool, optional
        A tqdm bar on stderr (default True).

    Returns
    -------
    RoaResult
        The point results in the order of ``points`` (``.failed``: those not ``ok``).

    Raises
    ------
    InputError
        On an empty or ill-typed ``points``, or a results file that does not match them.
    """
    points = list(points)
    if not points:
        raise InputError("points must be a non-empty list of RoaPoint")
    for p in points:
        if not isinstance(p, RoaPoint):
            raise InputError(f"points must be RoaPoint instances, got {type(p).__name__}")
    path = pathlib.Path(results_path) if results_path is not None else None
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        repair_results(path)  # an interrupted append: cut its half line before appending after it
    stored = load_results(path) if path is not None else {}
    done = {k: r for k, r in stored.items() if r.status == "ok"}
    todo = []
    seen = set()
    for p in points:
        if p.key not in done and p.key not in seen:
            todo.append(p)
            seen.add(p.key)
    fresh: dict[str, PointResult] = {}

    def finish(res: PointResult, bar) -> None:
        fresh[res.point.key] = res
        _append(path, res)
        bar.update(1)

    from tqdm import tqdm

    with tqdm(total=len(todo), disable=not progress, file=sys.stderr, desc="roa sweep") as bar:
        if todo and scheduler is not None:
            _run_dask(todo, scheduler, finish, bar)
        elif todo and (workers == 1 or len(todo) == 1):
            for p in todo:
                finish(find_boundary(p), bar)
        elif todo:
            _run_pool(todo, min(workers or os.cpu_count() or 1, len(todo)), finish, bar)
    merged = {**done, **fresh}
    results = tuple(merged[p.key] if p.key in merged else stored[p.key] for p in points)
    return RoaResult(results=results, results_path=str(path) if path else None,
                     reused=len(points) - len(todo), computed=len(todo))


def _failed(point: RoaPoint, exc: BaseException) -> PointResult:
    return PointResult(point=point, status="failed", error=f"{type(exc).__name__}: {exc}")


def _run_pool(todo, workers, finish, bar) -> None:
    with cf.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_find_boundary_json, p): p for p in todo}
        for fut in cf.as_completed(futures):
            p = futures[fut]
            try:
                finish(PointResult.from_json(fut.result()), bar)
            except Exception as exc:  # worker died (BrokenProcessPool), pickling, ...
                finish(_failed(p, exc), bar)


def _run_dask(todo, scheduler, finish, bar) -> None:
    from distributed import as_completed

    client, own = connect(scheduler)
    try:
        futures = client.map(_find_boundary_json, todo, pure=False)
        index = {f.key: p for f, p in zip(futures, todo)}
        for fut in as_completed(futures):
            p = index[fut.key]
            try:
                finish(PointResult.from_json(fut.result()), bar)
            except Exception as exc:  # KilledWorker, lost connection, ...
                finish(_failed(p, exc), bar)
    finally:
        if own:
            client.close()
