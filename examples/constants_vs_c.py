"""ε*(c) and Ω₀(c) of Theorems 3 and 5 for your own plant.

β(x, ν) is a formula in x and nu (parsed node by node, never eval'd); change BETA to yours.
B̆ = (B_β, B_βν, B_βx, B_βxν) is sampled by ``estimate_bounds``, then the constants are exact
(Arb balls) for each c.  ``--quick``: fewer c values and a coarser sampling.
``--plot FILE.png``: the two curves per approach, log₁₀ against c.

    python examples/constants_vs_c.py [--quick] [--plot constants.png]
"""

import argparse

import numpy as np

import workbench

BETA = "(1 + nu) * exp(-x) * cos(2*x)"  # your β(x, ν)
B_NU = 0.1  # ν ∈ [-B_ν, B_ν]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few c values, coarse sampling")
    ap.add_argument("--plot", metavar="FILE.png", help="write the curves to this file")
    args = ap.parse_args()

    plant = workbench.from_spec(f"expr:{BETA}")
    b = workbench.estimate_bounds(plant, B_NU, nx=101 if args.quick else 801, nnu=21 if args.quick else 201)
    print(f"plant {workbench.to_spec(plant)}, B_nu = {B_NU}")
    print("B̆ = (B_β, B_βν, B_βx, B_βxν) =", ", ".join(f"{v:.4g}" for v in b.upper))

    cs = np.linspace(0.5, 5.0, 4 if args.quick else 19)
    curves = {}
    print(f"{'approach':<12} {'c':>5} {'log10 eps*':>11} {'log10 Omega0':>13}")
    for approach in ("full-kernel", "gain-only"):
        rows = []
        for c in cs:
            if approach == "gain-only" and c < 1.0:  # Theorem 5 needs c ≥ 1
                continue
            r = workbench.constants(approach, float(c), b.upper, B_NU)
            if not r.ok:
                print(f"{approach:<12} {c:5.2f}  {r.failure.status}: {r.failure.step}")
                continue
            rows.append((c, r.eps_star.log10, r.Omega0.log10))
            print(f"{approach:<12} {c:5.2f} {r.eps_star.log10:11.2f} {r.Omega0.log10:13.2f}")
        curves[approach] = np.array(rows)

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for (approach, rows), marker in zip(curves.items(), "os"):
            if len(rows):
                ax.plot(rows[:, 0], rows[:, 1], marker=marker, ls="-", label=f"log₁₀ ε*, {approach}")
                ax.plot(rows[:, 0], rows[:, 2], marker=marker, ls="--", label=f"log₁₀ Ω₀, {approach}")
        ax.set_xlabel("c")
        ax.set_ylabel("log₁₀")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
