"""``workbench bench arithmetic``: the network as it is run (issue 41; docs/float_arithmetic.md).

Per shipped network and format: the rigorous rounding allowance of the four-term sum
(:func:`workbench.certify.float_error.allowance`) against the network's best ε* (its shipped
certificate's largest, over boxes the smallest), their ratio (target ≤ 10 %), the real error of a
float evaluation (the deployed lower bound of the four-term sum,
:func:`workbench.certify.float_error.deployed_lower`, centre plant), and the cost that
``--arithmetic`` adds to a certification (allowance + real evaluations) against the exact
certification's recorded time (target ≤ 1.5× in all).
"""

from __future__ import annotations

import json
import pathlib
import time

NETWORKS = (("chebyshev_g3_fullkernel", "certificate_printed.json"),
            ("chebyshev_family_g3-4", "certificate_printed.json"),
            ("chebyshev_family_g3-8", "certificate_printed_g3-5.5.json"))
TERMS = ("k", "k_nu", "k_x", "k_xnu")


def _cert_facts(path: pathlib.Path) -> dict:
    """(plant spec, ν half-range of the enclosures, best ε*, exact seconds) of a shipped certificate
    (single: its best full-kernel row; family: the first box's)."""
    obj = json.loads(path.read_text())
    cert = obj["boxes"][0]["certificate"] if obj.get("kind") == "family" else obj
    best = cert["best"]["full-kernel"]
    inp = cert["command_inputs"]
    box = inp.get("box") or {}
    W = cert["B_nu"] + (box.get("half_width") or 0.0)
    return {"spec": cert["plant"]["spec"], "W": W, "B_nu": cert["B_nu"],
            "eps_star": float(best["eps_star"]["value"]), "seconds": float(cert["seconds"])}


def rows(quick: bool) -> list[dict]:
    from .. import plants
    from ..certify.enclose.kernel_provider import kernel_provider
    from ..certify.enclose.plant_forms import beta_family
    from ..certify.float_error import allowance, deployed_lower
    from ..operator.io import load_model

    out = []
    for name, cert in NETWORKS[:1] if quick else NETWORKS:
        d = pathlib.Path("models") / name
        f = _cert_facts(d / cert)
        model = load_model(d)
        plant = plants.from_spec(f["spec"])
        fam, params = beta_family(plant)
        kern = kernel_provider(plant, f["B_nu"])
        for fmt in ("float64", "float32"):
            t0 = time.perf_counter()
            a = allowance(model, fam, params, f["W"], fmt)
            low = deployed_lower(model, plant, kern, f["B_nu"], fmt, sums={"full-kernel": TERMS})
            sec = time.perf_counter() - t0
            four = sum(a.allowance.values())
            out.append({"network": name, "arithmetic": fmt, "allowance": four, "eps_star": f["eps_star"],
                        "ratio": four / f["eps_star"], "real_lower": low["full-kernel"][0], "seconds": sec,
                        "exact_seconds": f["seconds"], "cost": (f["seconds"] + sec) / f["seconds"]})
    return out


def run(quick: bool) -> str:
    lines = ["| network | arithmetic | four-term allowance | ε* (best) | allowance / ε* (target ≤ 0.1) | real error "
             "(four-term, ≥) | added s | exact certification s | cost × (target ≤ 1.5) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows(quick):
        lines.append(f"| {r['network']} | {r['arithmetic']} | {r['allowance']:.3g} | {r['eps_star']:.3g} | "
                     f"{r['ratio']:.3g} | {r['real_lower']:.3g} | {r['seconds']:.2f} | {r['exact_seconds']:.0f} | "
                     f"{r['cost']:.3f} |")
    return "\n".join(lines)
