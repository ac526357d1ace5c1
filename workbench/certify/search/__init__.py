"""Search: bounds of a sup over D from enclosures on a partition of D into cells.

* :mod:`.beta_sups`    — sup_D |f| of an Arb function by branch and bound (B̆ and K);
* :mod:`.cells`        — one tensor grid of cells: per-cell upper and centre lower bounds;
* :mod:`.runners`      — evaluating blocks of cells here or on a Dask cluster;
* :mod:`.branch_bound` — refinement of the partition until the bounds decide.
"""
