"""What the workbench found, in a few plain sentences with the numbers: the opening of
``reports/README.md`` (issue 23).  Every number is read from the reports' summary files
(``*_summary.json``, ``speedup.json``); a sentence whose file is missing or of another format
is left out, never guessed."""

from __future__ import annotations

import pathlib
import re

from .. import strict_json


def _read(out: pathlib.Path, name: str):
    try:
        return strict_json.loads((out / name).read_text(), str(out / name))
    except (OSError, ValueError):
        return None


def _constants(d: dict) -> str:
    from .constants import read_summary

    C = read_summary(d)["constants"]  # by its version field (3; 2 migrated), another refused
    fp, gp, gt = C["full-kernel"]["printed"], C["gain-only"]["printed"], C["gain-only"]["tightened"]

    def L(q):  # a quantity's log10 (a float, or a decimal string beyond double range)
        return float(q["log10"])

    return (f"**The theorems' guarantees are astronomically small.** For the paper's plant ({d.get('plant', 'γ = 3')}), "
            f"the printed constants at c = 1 give a tolerated network error ε* = 10^{L(fp['c1_issue_bounds']['eps_star']):.2f} "
            f"and a region of attraction Ω₀ = 10^{L(fp['c1_issue_bounds']['Omega0']):.1f} (full kernel, Theorem 3), and "
            f"ε* = 10^{L(gp['c1_issue_bounds']['eps_star']):.1f}, Ω₀ = 10^{L(gp['c1_issue_bounds']['Omega0']):.0f} (gain only, "
            f"Theorem 5). With the kernel's measured sups in place of the worst-case ones (\"tightened\"), the gain-only "
            f"ε* rises to 10^{L(gt['c1_issue_bounds']['eps_star']):.2f}, Ω₀ to 10^{L(gt['c1_issue_bounds']['Omega0']):.1f} at c = 1.")


def _roa(d: dict) -> str:
    fk, go, gammas = [], [], []
    for q, _, note in d["headline"]:
        m = re.search(r"([\d.]+) / ([\d.]+) decades above", note)
        g = re.search(r"chebyshev:([\d.]+)", q)
        if m and g:
            fk.append(float(m.group(1)))
            go.append(float(m.group(2)))
            gammas.append(float(g.group(1)))
    if not fk:
        raise ValueError("no ROA rows")
    return (f"**Simulation says the true regions are far larger.** The gain-scheduled loop with the exact kernel stays "
            f"stable up to initial conditions {min(fk):.0f}–{max(fk):.0f} decades above the full-kernel Ω₀ and "
            f"{min(go):.0f}–{max(go):.0f} decades above the gain-only Ω₀ (γ = {min(gammas):g}…{max(gammas):g}, "
            f"[roa](roa.md)).")


def _sharp(d: dict) -> str:
    if d.get("version") != 1:
        raise ValueError("sharp_summary.json of another version")
    rows = [r for r in d["rows"] if r["eps"] == 0 and r["approach"] == "gain-only" and r["Omega0"] is not None]
    if not rows:
        raise ValueError("no sharp rows")
    lo, hi = min(r["Omega0"]["log10"] for r in rows), max(r["Omega0"]["log10"] for r in rows)
    gaps = [r["gap"] for r in rows if r["gap"] is not None]
    net = [r for r in d["rows"] if r["eps"] > 0 and r["Omega0"] is not None]
    gammas = ", ".join(format(r["gamma"], "g") for r in rows)
    text = (f"**A certified region worth having.** Lemma S ([docs/sharp_roa.md](../docs/sharp_roa.md)) certifies "
            f"Ω₀ = 10^{hi:.1f} … 10^{lo:.1f} for the exact-kernel loop (γ = {gammas}, B_ν = 0.1)")
    if gaps:
        text += f", {min(gaps):.1f}–{max(gaps):.1f} decades below the simulated boundary"
    if net:
        text += f"; the shipped γ = 3 network with its certified ε keeps 10^{min(r['Omega0']['log10'] for r in net):.1f}"
    if d.get("bugs"):
        text += f". BUG: certified above the simulated boundary for {', '.join(d['bugs'])}"
    return text + " ([sharp](sharp.md))."


def _certificates(d: dict) -> str:
    from .certificate import read_summary

    d = read_summary(d)  # by its version field (2; 1 migrated), another refused
    by: dict[str, list[dict]] = {}
    for r in d["rows"]:
        by.setdefault(r["network"], []).append(r)
    parts = []
    for n, rows in by.items():
        v = {r["verdict"] for r in rows}
        if len(v) == 1:
            word = {"PASS": "passes", "FAIL": "fails"}.get(next(iter(v)), "is undecided in")
            parts.append(f"`{n}` {word} every check ({', '.join(r['approach'] + ' ' + r['variant'] for r in rows)})")
        else:
            parts.append(f"`{n}`: " + ", ".join(f"{r['approach']} {r['variant']} {r['verdict']}" for r in rows))
    npass = sum(r["verdict"] == "PASS" for r in d["rows"])
    return (f"**Certificates (sound, [certificate](certificate.md)).** {npass} of {len(d['rows'])} (network, approach, "
            f"constants) checks PASS: " + "; ".join(parts) + ".")


def _operator(d: dict) -> str:
    nb = d.get("committed", {}).get("notebook", {})
    return (f"**The paper's network reproduces, its targets do not.** The committed notebook network's test MSE is "
            f"{nb['test_mse_k']:.3g} (paper {d.get('paper_test_mse', 2.04e-3):.3g}), but the notebook's training "
            f"targets are {d['target_gap_mse']:.3g} (MSE) away from the true kernel ([operator](operator.md)).")


def _speedup(d: dict) -> str:
    eq = d["equal_accuracy"]
    rows = d.get("rows") or []
    r = min(rows, key=lambda x: x["dx"]) if rows else None
    tail = (f" The network is {r['speedup_operator_vs_notebook']:.3g}× faster than the notebook's loop at dx = "
            f"{r['dx']:g} (paper: {r['paper_speedup']:g}×), with error {r['operator_err']:.2g}.") if r else ""
    return (f"**Speed.** At equal accuracy (max error 10⁻³) a kernel costs {eq['fft']['s'] * 1e3:.2g} ms by FFT and "
            f"{eq['table']['s'] * 1e3:.2g} ms from a gain table; the network never gets there (error floor "
            f"{eq['operator']['err']:.2g}).{tail} ([speedup](speedup.md))")


def _proofs(d: dict) -> str:
    head = d["headline"]
    return (f"**Lemma checks on real objects ([proofs_numeric](proofs_numeric.md)).** {head[0][1]}."
            + (f" {head[1][0].split(' (')[0][:1].upper()}{head[1][0].split(' (')[0][1:]}." if len(head) > 1 else ""))


SENTENCES = (("constants_summary.json", _constants), ("roa_summary.json", _roa), ("sharp_summary.json", _sharp),
             ("certificate_summary.json", _certificates), ("operator_summary.json", _operator),
             ("speedup.json", _speedup), ("proofs_summary.json", _proofs))


def paragraphs(out: pathlib.Path) -> list[str]:
    """One paragraph per summary file that is present and readable."""
    got = []
    for name, fn in SENTENCES:
        d = _read(out, name)
        if d is None:
            continue
        try:
            got.append(fn(d))
        except (KeyError, TypeError, ValueError, IndexError):
            continue
    return got
