"""Empirical regions of attraction: the largest stable amplitude per plant and controller,
by bisection, against the theorems' Ω₀.

Each point is a plant spec × initial-condition shape × controller; ``roa_sweep`` bisects the
amplitude A of u₀ = A · shape until the closed loop stops converging, and appends each
finished point to a JSONL file (a rerun reads it back instead of recomputing).
``--quick``: a coarse grid, a short horizon and a loose tolerance.

    python examples/roa_sweep.py [--quick] [--results roa.jsonl]
"""

import argparse
import tempfile

from workbench.roa import Criterion, RoaPoint, SimSettings, roa_sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse grid, short horizon, loose tolerance")
    ap.add_argument("--results", metavar="FILE.jsonl", help="results file (default: a temporary one)")
    args = ap.parse_args()

    settings = SimSettings(scheme="accurate", n=32 if args.quick else 100)
    criterion = Criterion(horizon=2.0 if args.quick else 10.0)
    gammas = (3.0,) if args.quick else (3.0, 5.0)
    points = [RoaPoint(plant=f"chebyshev:{g:g}", shape="const", controller=c,
                       settings=settings, criterion=criterion, rtol=0.1 if args.quick else 1e-2)
              for g in gammas for c in ("open", "gs-exact")]
    results = args.results or tempfile.mkstemp(suffix=".jsonl")[1]
    out = roa_sweep(points, results_path=results, workers=1, progress=False)
    print(out)
    for r in out.results:
        p = r.point
        where = "—" if r.boundary is None else f"A* = {r.boundary:.4g}, Ω(u₀) = {r.Omega0_boundary:.3g}"
        print(f"  {p.plant:<32} {p.controller:<9} {r.status:<6} {r.bracket or '':<16} {where}")
    print(f"results in {results}")


if __name__ == "__main__":
    main()
