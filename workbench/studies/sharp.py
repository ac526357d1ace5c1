"""The sharp region against everything else: Lemma S's certified Ω₀ per plant and approach
(exact kernel, and the shipped γ = 3 network's certified ε), the printed and tightened Ω₀ and
the simulated boundary of the roa report, and runs started on the certified boundary.

:func:`compute` is what ``workbench bench sharp`` and ``workbench report sharp`` tabulate.
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import asdict, dataclass

from ..constants.result import Quantity

NETWORK_CERT = pathlib.Path("models/chebyshev_g3_fullkernel/certificate_printed.json")
B_NU = 0.1


@dataclass(frozen=True)
class SharpRow:
    """One (plant, approach, ε): the certified sharp Ω₀ (a ``Quantity``; none: not certified), the
    roa report's printed / tightened Ω₀ (best c, B_ν; None: not in the report) and simulated
    boundary Ω(u₀)*, the break-it runs (max V(t)/r and max V(t)e^{ηct}/V(0) for t ≥ 0.1; None:
    not run), seconds."""

    plant: str
    gamma: float
    approach: str
    eps: float
    eps_source: str
    Omega0: Quantity
    b: float
    c: float
    binding: str
    printed: Quantity | None
    tightened: Quantity | None
    simulated: float | None
    break_V_over_r: float | None
    break_decay: float | None
    seconds: float

    @property
    def gap(self) -> float | None:
        """Decades from the certified Ω₀ up to the simulated boundary (negative: a bug)."""
        if self.simulated is None or not math.isfinite(self.Omega0.log10):
            return None
        return math.log10(self.simulated) - self.Omega0.log10

    def to_json(self) -> dict:
        """The vocabulary's form: each Ω₀ ``{value, log10}`` (null: none / not in the report)."""
        d = asdict(self)
        d.update({k: None if getattr(self, k) is None else getattr(self, k).to_json()
                  for k in ("Omega0", "printed", "tightened")}, gap=self.gap)
        return d


def roa_columns(roa_data: pathlib.Path) -> dict:
    """{plant spec: (printed Ω₀ {approach}, tightened {approach}, Ω(u₀)*)} of the gs-exact,
    constant-u₀, accurate-scheme rows of ``roa_data.json`` ({} when it is absent; a file that is
    there but not strict JSON is refused, naming it: :func:`workbench.strict_json.loads`)."""
    from .. import strict_json

    path = pathlib.Path(roa_data)
    if not path.is_file():
        return {}
    d = strict_json.loads(path.read_text(), str(path))

    def lg(th, spec, ap):
        q = ((th.get(spec) or {}).get(ap) or {}).get("Omega0")
        return None if q is None else Quantity(str(q["value"]), float(q["log10"]))

    out = {}
    for r in d.get("rows", []):
        if r.get("controller") == "gs-exact" and r.get("shape") == "const" and r.get("scheme") == "accurate" \
                and r.get("Omega0_boundary"):
            sp = r["plant"]
            out[sp] = ({ap: lg(d.get("theory", {}), sp, ap) for ap in ("full-kernel", "gain-only")},
                       {ap: lg(d.get("theory_tightened", {}), sp, ap) for ap in ("full-kernel", "gain-only")},
                       float(r["Omega0_boundary"]))
    return out


def _cases(quick: bool) -> list:
    gammas = (3.0,) if quick else (3.0, 5.0, 8.0)
    out = [(g, ap, 0.0, "exact kernel") for g in gammas for ap in ("full-kernel", "gain-only")]
    if NETWORK_CERT.exists():
        from ..certify.check import read_certificate

        sums = read_certificate(str(NETWORK_CERT))["sums"]
        out += [(3.0, a, float(sums[a]["upper"]), f"{NETWORK_CERT.parent.name} certified sum")
                for a in ("full-kernel", "gain-only") if a in sums]
    return out


def compute(quick: bool, roa_data: pathlib.Path = pathlib.Path("reports/roa_data.json"),
            break_runs: int | None = None) -> list[SharpRow]:
    """The rows of the module docstring (γ = 3 only with ``quick``)."""
    from .. import plants
    from ..certify.sharp import kernel_cells, sharp_region
    from .sharp_checks import boundary_runs

    cols = roa_columns(roa_data)
    cells: dict = {}
    runs = break_runs if break_runs is not None else (2 if quick else 3)
    out = []
    for gamma, approach, eps, source in _cases(quick):
        t0 = time.perf_counter()
        plant = plants.chebyshev(gamma)
        if gamma not in cells:
            cells[gamma] = kernel_cells(plant, B_NU)
        region = sharp_region(plant, B_NU, approach, eps, cells=cells[gamma])
        seconds = time.perf_counter() - t0
        brk = boundary_runs(plant, region, count=runs, T=4.0) if region.certified and eps == 0 and runs else None
        spec = plants.to_spec(plant)
        printed, tight, sim = cols.get(spec, ({}, {}, None))
        out.append(SharpRow(plant=spec, gamma=gamma, approach=approach, eps=eps, eps_source=source,
                            Omega0=region.Omega0, b=region.b, c=region.c,
                            binding=region.binding, printed=printed.get(approach),
                            tightened=tight.get(approach), simulated=sim,
                            break_V_over_r=None if brk is None else brk["V_over_r"],
                            break_decay=None if brk is None else brk["decay_ratio_after"], seconds=seconds))
    return out
