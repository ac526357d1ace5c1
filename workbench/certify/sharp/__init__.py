"""The sharp region of attraction (Lemma S, docs/sharp_roa.md): :mod:`.scalars` encloses the
weighted integrals of the true kernels, :mod:`.region` certifies the level and Ω₀."""

from .region import APPROACHES, SharpRegion, certify_region, optimise, sharp_region
from .scalars import KernelCells, SharpScalars, kernel_cells, scalars

__all__ = ["APPROACHES", "SharpRegion", "certify_region", "optimise", "sharp_region", "KernelCells",
           "SharpScalars", "kernel_cells", "scalars"]
