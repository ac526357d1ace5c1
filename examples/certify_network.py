"""Certify a shipped network against ε*(c) of Theorems 3 and 5 (sound: PASS / FAIL / UNDECIDED).

The network is ``models/exponential_fullkernel`` (a full-kernel DeepONet trained by
``workbench fit`` for β = (1 + 0.5ν) e^{(−1+ν)x}, ν ∈ [−0.1, 0.1]); its plant is in its sidecar.
``--quick``: a coarse start and a loose ratio (the verdicts stay sound, the bounds looser).
A progress bar shows on a terminal (``progress=None`` silences it).

    python examples/certify_network.py [--quick] [--out certificate.json]
"""

import argparse
import json
import pathlib

import workbench

MODEL = pathlib.Path(__file__).resolve().parents[1] / "models" / "exponential_fullkernel"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse, loose, short budget")
    ap.add_argument("--out", metavar="CERT.json", help="write the certificate here")
    args = ap.parse_args()

    sidecar = json.loads((MODEL / "model.json").read_text())
    plant = workbench.from_spec(sidecar["plant"]["spec"])
    B_nu = sidecar["training_ranges"]["nu"][1]
    # the recipe (every choice that changes the bounds) and the budget are values; --quick loosens both
    recipe = workbench.Recipe.for_model(MODEL, plant)
    budget = workbench.Budget(seconds=600.0)
    if args.quick:
        recipe, budget = recipe.quick(), budget.quick()
    cert = workbench.certify(MODEL, plant, B_nu, approaches=("full-kernel", "gain-only"), cs=[1.0, 2.0],
                             recipe=recipe, budget=budget)
    print(cert)  # a one-line summary
    for row in cert.per_c:
        eps = "—" if row.eps_star.to_json() is None else f"10^{row.eps_star.log10:.2f}"
        print(f"  {row.approach:<12} c = {row.c:g}: {row.verdict}  (ε* = {eps}; {row.reason})")
    for name, b in cert.bounds.sums.items():
        print(f"  sup error sum, {name}: [{b.lower:.3g}, {b.upper:.3g}]")
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(cert.to_json(), indent=1))
        print(f"wrote {args.out}")
    raise SystemExit(cert.exit_code)


if __name__ == "__main__":
    main()
