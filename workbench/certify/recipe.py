"""The values a certification is made of: the :class:`Recipe`, the :class:`Budget`, the :class:`PlantBox`.

:func:`.certificate.certify` takes the network, the plant, B_ν, the approaches, the c values and
the variant, and three values that say *how*:

* :class:`Recipe` — every choice that changes the bounds (the search, the Taylor form, the
  linear jet, batching, the kernel anchors, Arb centres, the start grid, β's tolerance, the
  stopping ratio).  Frozen and versioned (:data:`RECIPE_VERSION`); a certificate records it as
  one object (``command_inputs.recipe``), and ``--check`` replays with exactly that recipe.
  :meth:`Recipe.default` gives today's defaults in one place; a recipe is checked when it is
  made (:meth:`Recipe.__post_init__`: types, ranges, fields that need one another) and against
  the network and plant it is used on (:meth:`Recipe.check_applies`: a setting that cannot
  apply, such as the linear jet on a ReLU network, is refused with its reason, never dropped).
  What each field does to the bounds and the time, with the bench figures that chose each
  default: ``docs/recipe.md``.
* :class:`Budget` — how much work: seconds and/or cells.  A replay is a budget too
  (:meth:`Budget.replaying`): the recorded partition, reached exactly, with no time limit.
* :class:`PlantBox` — the plants a certificate covers: a centre plant and parameter intervals
  (none: the one plant).  Two routes (:meth:`PlantBox.resolve`): ``"shift"``, the exact
  reduction of a shift-invariant family with a ν-blind network to the centre plant on the
  widened range |ν'| ≤ B_ν + h; ``"enclosed"``, the parameters carried as intervals through
  every enclosure (:func:`.enclose.plant_forms.check_box`).

Old certificates (formats 2 and 3 had the recipe as scattered ``command_inputs`` fields, each
with its own "absent means the old way" rule) are mapped to the recipe that made them by
:func:`recipe_of_v3_inputs`, which the format-3 → 4 migration (:func:`.check.migrate_certificate_v3`)
applies; :meth:`Recipe.from_certificate` reads any shipped file through it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from fractions import Fraction

from ..errors import InputError
from ..plants import Plant

RECIPE_VERSION = 1
SEARCHES = ("verdict", "ratio")  # how the refinement picks its cells (Recipe.search)
MAX_START_CELLS = 2**16  # cells of the start grid (evaluated before the first budget check)
ANCHOR_SPACINGS = tuple(2.0**-k for k in range(3, 17))  # the kernel anchor lattices a recipe may name
MAX_BUDGET_SECONDS = 86400.0
MAX_BUDGET_CELLS = 2**26
REPLAY_SECONDS = 7 * 86400.0  # a replay (--check) is bounded by the recorded partition, not by time
# a first look (certify --quick): coarse start, loose ratio, short budget (verdicts stay sound, bounds looser)
QUICK_RATIO, QUICK_SECONDS, QUICK_START = 1.5, 60.0, (16, 4)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True)
class Recipe:
    """Every choice that changes a certificate's bounds (see the module docstring and ``docs/recipe.md``).

    Attributes
    ----------
    search : {"verdict", "ratio"}
        How the refinement picks the cells to split: ``"verdict"``, only the leaves whose sum
        upper bound exceeds the best ε* lower end of an approach still undecided, worst first;
        ``"ratio"``, every term and sum towards upper ≤ ``ratio`` × lower (``--tight``).
    stop_when_decided : bool
        Stop refining once every verdict is decided (or some c passes for every approach);
        False: go on to ``ratio`` (``--tight``).
    ratio : float
        Refine until upper ≤ ratio × lower, in [1, 1e6].
    start : (int, int)
        The starting grid of (x, ν) cells, each in [1, 4096], at most 2^16 cells.
    beta_tol : float
        Relative tolerance of the rigorous B̆ (:func:`.search.beta_sups.rigorous_bounds`), in (0, 0.5].
    taylor_order : {2, 3}
        The cells' Taylor form (:mod:`.search.cells`): 3, the second derivatives of k − k̂ at the
        centre and the third over the cell (a tanh network, a kernel enclosed to x-order 4); 2,
        the first at the centre and the second over the cell.  A ReLU network takes 2, which
        for it means the orders its derivatives allow (1 for k, 0 for k_ν).
    linear_jet : bool
        Bound the network's jet on cells also by rounding-safe linear back-substitution
        (:mod:`.enclose.network.linear_tangent`, ∩ the Taylor form): a tanh network's whole jet;
        a ReLU network's k̂_ν, k̂_x, k̂_xν by two-sided planes (``relax_relu``; False in every
        ReLU certificate made before them, which so replay unchanged).
    linear_jet_order : {3, 4}
        With ``linear_jet``, the orders a, b ≤ this of ∂_x^a ∂_ν^b k̂ get the linear bounds.
    cross_slopes : bool
        With ``linear_jet``, the cross term (P − w)ᵀ(G − v) of its bilinear split also bounded
        through the other network's slope vectors, back-substituted
        (:func:`.enclose.network.linear_tangent._cross_by_slopes`); absent from a recipe made
        before it, which then reads false (the bounds it was made with).
    batch_leaves : bool
        Evaluate each round's split leaves together (one network pass) and end the uniform
        phase once its bad cells are cheaper split as leaves (≤ 1/40 of them).  False only
        replays certificates made before it (the ratio search, one leaf at a time).
    kernel_anchor_spacing : float or None
        The true kernel's models from a ν-lattice of this spacing (a power of two in
        [2^-16, 2^-3]; :func:`.enclose.kernel.use_anchors`); None: a model of its own at every ν.
    precise_centres : bool
        Bound the refinement's leaves with the network's centre values from an Arb forward
        pass (:func:`.search.cells.block_bounds`' ``precise``) instead of its float enclosures.
    version : int
        :data:`RECIPE_VERSION`: what the fields mean.
    """

    search: str = "verdict"
    stop_when_decided: bool = True
    ratio: float = 1.05
    start: tuple = (64, 8)
    beta_tol: float = 1e-4
    taylor_order: int = 2
    linear_jet: bool = False
    linear_jet_order: int = 3
    cross_slopes: bool = False
    batch_leaves: bool = True
    kernel_anchor_spacing: float | None = 2.0**-8
    precise_centres: bool = False
    version: int = RECIPE_VERSION

    def __post_init__(self):
        if isinstance(self.start, list):
            object.__setattr__(self, "start", tuple(self.start))
        for name in ("stop_when_decided", "linear_jet", "cross_slopes", "batch_leaves", "precise_centres"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"recipe.{name} must be true or false, got {getattr(self, name)!r}")
        if not (_is_int(self.version) and self.version == RECIPE_VERSION):
            raise InputError(f"recipe.version {self.version!r} is not {RECIPE_VERSION}: this workbench reads "
                             f"recipe version {RECIPE_VERSION}")
        if self.search not in SEARCHES:
            raise InputError(f"recipe.search must be one of {', '.join(SEARCHES)}, got {self.search!r}")
        if not (_is_number(self.ratio) and math.isfinite(self.ratio) and 1.0 <= self.ratio <= 1e6):
            raise InputError(f"recipe.ratio must be a number in [1, 1e6], got {self.ratio!r}")
        if not (_is_number(self.beta_tol) and 0 < self.beta_tol <= 0.5):
            raise InputError(f"recipe.beta_tol must be a number in (0, 0.5], got {self.beta_tol!r}")
        st = self.start
        if not (isinstance(st, tuple) and len(st) == 2 and all(_is_int(v) for v in st)):
            raise InputError(f"recipe.start must be two integers (NX, NNU), got {st!r}")
        if not (1 <= st[0] <= 4096 and 1 <= st[1] <= 4096 and st[0] * st[1] <= MAX_START_CELLS):
            raise InputError(f"recipe.start must have 1 ≤ NX, NNU ≤ 4096 and NX·NNU ≤ {MAX_START_CELLS}, "
                             f"got {st[0]}:{st[1]}")
        if not (_is_int(self.taylor_order) and self.taylor_order in (2, 3)):
            raise InputError(f"recipe.taylor_order must be 2 or 3, got {self.taylor_order!r}")
        if not (_is_int(self.linear_jet_order) and self.linear_jet_order in (3, 4)):
            raise InputError(f"recipe.linear_jet_order must be 3 or 4, got {self.linear_jet_order!r}")
        if self.linear_jet_order == 4 and not self.linear_jet:
            raise InputError("recipe.linear_jet_order = 4 needs recipe.linear_jet (the order-4 linear bounds are "
                             "the linear jet's)")
        if self.cross_slopes and not self.linear_jet:
            raise InputError("recipe.cross_slopes needs recipe.linear_jet (it bounds the linear jet's cross term)")
        if not self.batch_leaves and self.search != "ratio":
            raise InputError("recipe.batch_leaves = false replays certificates made before the verdict search, "
                             "whose search was 'ratio'")
        a = self.kernel_anchor_spacing
        if a is not None and not (_is_number(a) and float(a) in ANCHOR_SPACINGS):
            raise InputError(f"recipe.kernel_anchor_spacing must be null or a power of two in [2^-16, 2^-3], "
                             f"got {a!r}")
        if a is not None:
            object.__setattr__(self, "kernel_anchor_spacing", float(a))
        object.__setattr__(self, "ratio", float(self.ratio))
        object.__setattr__(self, "beta_tol", float(self.beta_tol))

    # -- the defaults, in one place ------------------------------------------------------------
    @classmethod
    def default(cls, activation: str, plant: Plant, *, tight: bool = False, box: bool = False,
                **overrides) -> "Recipe":
        """Today's defaults for a network of ``activation`` on ``plant`` (``tight``: ``--tight``,
        refine past the verdicts to ``ratio``; ``box``: a plant box), then ``overrides``.

        * search ``"verdict"`` and stop when decided; ``tight``: ``"ratio"``, no stop;
        * taylor_order 3 where the network's jets reach order 4 (tanh) and the kernel is
          enclosed to x-order 4 (the fast kernel paths), else 2;
        * linear_jet on for tanh and ReLU (ReLU: the two-sided planes of k̂_ν, k̂_x, k̂_xν on cells), and
          cross_slopes with it for tanh at linear_jet_order 3 (at order 4 — a box, ``--tight`` — its
          coarse rounds cost a family box 7–9 s, 180 → 207 s on γ ∈ [3, 3.5], and decided nothing
          sooner); its order 4 with the third-order form under ``tight`` or for a
          box (where it decides boxes: γ ∈ [6.75, 7] passes in 94 s against 286 s), else 3;
        * precise_centres under ``tight`` (the ratio search; off for the verdict search, whose
          ~1e-9 rounding allowance is far below any ε*);
        * batch_leaves, kernel anchors on the 2^-8 lattice, start (64, 8), ratio 1.05, beta_tol 1e-4
          (a box too: 2^-7 builds its first grid's models in about half the time, but on γ ∈ [7.5, 8]
          of the shipped γ ∈ [3, 8] network its shifts fail for so many ν that the box took 257 s
          against 233 s; docs/recipe.md).

        An override is applied before the check, so ``Recipe.default("relu", p, taylor_order=3)``
        is refused with the reason."""
        unknown = set(overrides) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise InputError(f"Recipe.default: unknown recipe field(s) {sorted(unknown)}")
        search = overrides.get("search", "ratio" if tight else "verdict")
        linear_jet = overrides.get("linear_jet", activation in ("tanh", "relu"))
        taylor = overrides.get("taylor_order", 3 if _reaches_third_order(activation, plant) else 2)
        batch = overrides.get("batch_leaves", True)
        order = 4 if (linear_jet and taylor == 3 and (search == "ratio" or box)) else 3
        fields = dict(search=search, stop_when_decided=not tight, taylor_order=taylor, linear_jet=linear_jet,
                      linear_jet_order=order, cross_slopes=linear_jet and activation == "tanh" and order == 3,
                      precise_centres=search == "ratio" and batch,
                      batch_leaves=batch)
        recipe = cls(**(fields | overrides))
        recipe.check_applies(activation, plant)
        return recipe

    @classmethod
    def for_model(cls, model, plant: Plant, *, tight: bool = False, box: bool = False, **overrides) -> "Recipe":
        """:meth:`default` for the activation of ``model`` (a checkpoint path or an ``OperatorModel``)."""
        if not hasattr(model, "config"):
            from ..operator.io import load_model

            model = load_model(model)
        return cls.default(model.config.activation, plant, tight=tight, box=box, **overrides)

    def replace(self, **changes) -> "Recipe":
        """A copy with ``changes`` (checked like a new recipe)."""
        return dataclasses.replace(self, **changes)

    def quick(self) -> "Recipe":
        """``--quick``: the start grid (16, 4) and ratio ≥ 1.5 (a first look: sound, looser)."""
        return self.replace(ratio=max(self.ratio, QUICK_RATIO), start=QUICK_START)

    def check_applies(self, activation: str, plant: Plant) -> None:
        """Refuse, with the reason, a setting that cannot apply to a network of ``activation``
        on ``plant``: the linear jet on a network neither tanh nor ReLU (and its order 4 or the cross
        slopes on a ReLU one), the third-order form without order-4
        jets of the network and x-order 4 of the kernel, or a ReLU network with anything but
        taylor_order 2 (its orders are 1 and 0)."""
        if self.linear_jet and activation not in ("tanh", "relu"):
            raise InputError(f"recipe.linear_jet: the linear jet bounds are proved for tanh and ReLU networks, this "
                             f"one is {activation}; use linear_jet = false")
        if self.cross_slopes and activation != "tanh":
            raise InputError(f"recipe.cross_slopes is for tanh networks (a {activation} network's leaves are small "
                             "grids it would slow); use cross_slopes = false")
        if self.linear_jet and activation == "relu" and self.linear_jet_order != 3:
            raise InputError("recipe.linear_jet_order 4 is for tanh networks (a ReLU network's derivatives stop at "
                             "order 1); use linear_jet_order 3")
        if self.taylor_order == 3 and not _reaches_third_order(activation, plant):
            from .enclose.kernel_provider import kernel_max_x_order

            raise InputError(f"recipe.taylor_order 3 needs a tanh network and a plant whose kernel is enclosed to "
                             f"x-order 4 (this one: {activation} network, kernel to x-order "
                             f"{kernel_max_x_order(plant)}); use taylor_order 2")

    # -- derived settings --------------------------------------------------------------------
    def cell_orders(self, activation: str):
        """The Taylor order :func:`.search.branch_bound.sup_bounds` takes: ``taylor_order``, or a
        ReLU network's {"k": 1, "k_nu": 0}."""
        return {"k": 1, "k_nu": 0} if activation == "relu" else self.taylor_order

    @property
    def kernel_x_order(self) -> int:
        """The highest x-order of the kernel cells asked for: 4 with the third-order form, else 3."""
        return 4 if self.taylor_order == 3 else 3

    # -- JSON ----------------------------------------------------------------------------------
    def to_json(self) -> dict:
        """The recipe as a JSON object; ``cross_slopes`` only where true (a field added after
        version 1 was frozen: a recipe without it is the one made before it, and the frozen
        schemas of older formats, which a migration writes through, have no such field)."""
        d = dataclasses.asdict(self)
        d["start"] = list(self.start)
        if not d["cross_slopes"]:
            del d["cross_slopes"]
        return {"version": d.pop("version")} | d

    @classmethod
    def from_json(cls, obj, what: str = "recipe") -> "Recipe":
        """The recipe of a JSON object: exactly the fields of :class:`Recipe`, of their types,
        or :class:`InputError` naming the field."""
        if not isinstance(obj, dict):
            raise InputError(f"{what}: expected a JSON object, got {type(obj).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        # a field added after version 1 was frozen: absent means the bounds before it
        obj = {"cross_slopes": False} | obj
        unknown, missing = set(obj) - names, names - set(obj)
        if unknown:
            raise InputError(f"{what}: unknown field(s) {sorted(unknown)} (a recipe has {sorted(names)})")
        if missing:
            raise InputError(f"{what}: missing field(s) {sorted(missing)}")
        st = obj["start"]
        if not isinstance(st, list):
            raise InputError(f"{what}.start must be a list of two integers, got {st!r}")
        spacing = obj["kernel_anchor_spacing"]
        if spacing is not None and not _is_number(spacing):
            raise InputError(f"{what}.kernel_anchor_spacing must be null or a number, got {spacing!r}")
        if not isinstance(obj["search"], str):
            raise InputError(f"{what}.search must be a string, got {obj['search']!r}")
        try:
            return cls(**(obj | {"start": tuple(st)}))
        except InputError as exc:
            raise InputError(f"{what}: {exc}") from None

    @classmethod
    def from_certificate(cls, cert: dict) -> "Recipe":
        """The recipe that made a certificate: a certificate's JSON object (formats 6, 5 and 4: its
        ``command_inputs.recipe``; formats 3 and 2: their scattered settings mapped by
        :func:`recipe_of_v3_inputs`, as the migration does) or a family certificate's (family
        format 2: its recipe; 1: mapped likewise).  Checked like any recipe; the rest of the
        file is :func:`.check.read_certificate`'s to validate."""
        if not isinstance(cert, dict) or not isinstance(cert.get("command_inputs"), dict):
            raise InputError("Recipe.from_certificate: expected a certificate's JSON object (with command_inputs)")
        version, family = cert.get("format_version"), cert.get("kind") == "family-certificate"
        inp = cert["command_inputs"]
        if version == 6 or (family and version == 2) or (not family and version in (4, 5)):
            return cls.from_json(inp.get("recipe"), "command_inputs.recipe")
        if (family and version == 1) or (not family and version in (2, 3)):
            try:
                return recipe_of_v3_inputs(inp)
            except (KeyError, TypeError) as exc:
                raise InputError(f"Recipe.from_certificate: command_inputs lacks a setting ({exc})") from None
        raise InputError(f"Recipe.from_certificate: format_version {version!r} is not one this workbench reads")


def _reaches_third_order(activation: str, plant: Plant) -> bool:
    from .enclose.network import MAX_ORDER_BY_ACTIVATION
    from .enclose.kernel_provider import kernel_max_x_order

    return MAX_ORDER_BY_ACTIVATION.get(activation, 0) >= 4 and kernel_max_x_order(plant) >= 4


def recipe_of_v3_inputs(inp: dict) -> Recipe:
    """The recipe of a format-3 (or migrated format-2) certificate's ``command_inputs``: each
    field that was added with an improvement means, when absent, the algorithm before it —

    ============================ ====================== ==================================
    field (format 3)             absent                 present
    ============================ ====================== ==================================
    ``search``                   ratio, one leaf at a   that search, batched leaves
                                 time (batch_leaves off)
    ``linear_jet``               off                    on
    ``linear_jet_order``         3                      4
    ``kernel_anchor_spacing``    a model at every ν     that lattice
    ``taylor_order``             2                      3
    ``precise_centres``          float centres          Arb centres
    ============================ ====================== ==================================

    and ``ratio``, ``start``, ``stop_when_decided`` as recorded; β's tolerance was never a
    setting of the CLI or of ``recertify`` (1e-4 throughout)."""
    return Recipe(search=inp.get("search", "ratio"), stop_when_decided=inp["stop_when_decided"],
                  ratio=inp["ratio"], start=tuple(inp["start"]), beta_tol=1e-4,
                  taylor_order=inp.get("taylor_order", 2), linear_jet=inp.get("linear_jet", False),
                  linear_jet_order=inp.get("linear_jet_order", 3), batch_leaves="search" in inp,
                  kernel_anchor_spacing=inp.get("kernel_anchor_spacing"),
                  precise_centres=inp.get("precise_centres", False))


@dataclass(frozen=True)
class Budget:
    """How much work a certification may do: ``seconds`` and/or ``cells`` (leaves of the final
    partition); at least one.  ``partition`` (set by :meth:`replaying`) = (uniform_cells, cells):
    refine to exactly that partition, with no time limit (``--check``); the budget recorded is
    still ``seconds``/``cells``, the one the run was made with."""

    seconds: float | None = 600.0
    cells: int | None = None
    partition: tuple | None = None

    def __post_init__(self):
        s, c = self.seconds, self.cells
        if s is not None and not (_is_number(s) and math.isfinite(s) and 0 < s <= MAX_BUDGET_SECONDS):
            raise InputError(f"budget.seconds must be null or in (0, {MAX_BUDGET_SECONDS:g}], got {s!r}")
        if c is not None and not (_is_int(c) and 1 <= c <= MAX_BUDGET_CELLS):
            raise InputError(f"budget.cells must be null or an integer in [1, 2^26], got {c!r}")
        if s is None and c is None:
            raise InputError("budget: give seconds, cells or both (a budget of neither would not end)")
        p = self.partition
        if p is not None and not (isinstance(p, tuple) and len(p) == 2 and all(_is_int(v) and v >= 1 for v in p)):
            raise InputError(f"budget.partition must be (uniform_cells, cells), got {p!r}")
        if s is not None:
            object.__setattr__(self, "seconds", float(s))

    def replaying(self, uniform_cells: int, cells: int) -> "Budget":
        """This budget, replaying the partition (``uniform_cells``, ``cells``) of a recorded run."""
        return dataclasses.replace(self, partition=(int(uniform_cells), int(cells)))

    def quick(self) -> "Budget":
        """``--quick``: at most 60 s."""
        return dataclasses.replace(self, seconds=min(self.seconds or QUICK_SECONDS, QUICK_SECONDS))

    def deadline(self, start: float) -> float | None:
        """When a run begun at ``start`` (a ``time.perf_counter()`` value) must have ended: start +
        ``seconds`` — the whole certification, not only its search (issue 42) —, or None (a replay,
        or a budget of cells alone)."""
        if self.partition is not None or self.seconds is None:
            return None
        return start + self.seconds

    def search_limits(self, deadline: float | None = None) -> dict:
        """The keywords of :func:`.search.branch_bound.sup_bounds` this budget sets (``deadline``:
        :meth:`deadline` of the run, which the search must end by)."""
        if self.partition is not None:
            return {"max_seconds": REPLAY_SECONDS, "max_uniform_cells": self.partition[0],
                    "max_cells": self.partition[1]}
        out = {"max_seconds": REPLAY_SECONDS if self.seconds is None else self.seconds}
        if deadline is not None:
            out["deadline"] = deadline
        if self.cells is not None:  # the final partition has at most this many leaves: the uniform grids too
            out["max_cells"] = self.cells
            out["max_uniform_cells"] = self.cells
        return out

    def kernel_sup_seconds(self) -> float:
        """The time of the tightened chain's kernel sups: a quarter of ``seconds`` (no limit in a
        replay or without seconds: they stop at their ratio)."""
        return REPLAY_SECONDS if self.partition is not None or self.seconds is None else self.seconds / 4

    def to_json(self) -> dict:
        return {"seconds": self.seconds, "cells": self.cells}

    @classmethod
    def from_json(cls, obj, what: str = "budget") -> "Budget":
        if not isinstance(obj, dict) or set(obj) != {"seconds", "cells"}:
            raise InputError(f"{what}: expected {{seconds, cells}}, got {obj!r}")
        try:
            return cls(obj["seconds"], obj["cells"])
        except InputError as exc:
            raise InputError(f"{what}: {exc}") from None


ROUTES = ("shift", "enclosed")


@dataclass(frozen=True)
class PlantBox:
    """The plants a certificate covers: ``centre`` and the parameter ``intervals``
    ((name, lo, hi), … sorted by name; none: the centre plant alone).

    ``route`` (:meth:`resolve` picks it when None):

    * ``"shift"`` — one interval on the shift parameter of a shift-invariant family (chebyshev
      γ: β, k and a ν-blind k̂ depend on γ + ν only, :mod:`workbench.operator.family`): the box
      is *exactly* the centre plant on |ν'| ≤ B_ν + h, h = ``half_width`` ≥ max(γ₀ − lo, hi − γ₀)
      (exact rational arithmetic, rounded up);
    * ``"enclosed"`` — the parameters as intervals through every enclosure (B̆, the kernel, the
      branch input; :func:`.enclose.plant_forms.check_box`): sound for each plant of the box, as loose as
      interval arithmetic over the parameter.
    """

    centre: Plant
    intervals: tuple = ()
    route: str | None = None
    half_width: float | None = None

    @classmethod
    def of(cls, plant: Plant, parameters: dict | None = None, route: str | None = None) -> "PlantBox":
        """The box {name: (lo, hi)} around ``plant`` (its centre), checked: a parameter the
        family encloses, finite lo ≤ hi, the centre's value inside."""
        from .enclose.plant_forms import check_box

        box = check_box(plant, parameters)
        for name, (lo, hi) in box.items():
            centre = float(dict(plant.params)[name])
            if not lo <= centre <= hi:
                raise InputError(f"box {name} [{lo:g}, {hi:g}]: the plant's {name} = {centre:g} is not in it "
                                 "(give the box's centre plant)")
        return cls(plant, tuple((n, lo, hi) for n, (lo, hi) in sorted(box.items())), route)

    @property
    def parameters(self) -> dict:
        """{name: (lo, hi)}."""
        return {n: (lo, hi) for n, lo, hi in self.intervals}

    @property
    def single(self) -> bool:
        """Whether the box is the centre plant alone."""
        return not self.intervals

    def resolve(self, model) -> "PlantBox":
        """This box with its route fixed for ``model`` (and the shift route's half-width): the
        shift route where the box is one interval on the family's shift parameter and the network
        ignores its ν entry (:func:`workbench.operator.family.nu_blind`), else the enclosed one; a
        route asked for that cannot apply is refused with the reason.  ``model`` None: no network
        (β's bounds alone, :mod:`.range_bounds`), so the shift route needs only the family and
        the interval."""
        if self.single:
            return self
        shift_ok, why = self._shift_applies(model)
        route = self.route or ("shift" if shift_ok else "enclosed")
        if route not in ROUTES:
            raise InputError(f"box route must be one of {', '.join(ROUTES)}, got {route!r}")
        if route == "shift" and not shift_ok:
            raise InputError(f"box route 'shift': {why}")
        if route == "enclosed":
            if self.half_width is not None:
                raise InputError("box half_width belongs to the shift route")
            return dataclasses.replace(self, route=route)
        from ..operator.family import covering_half_width

        (name, lo, hi), = self.intervals
        g0 = float(dict(self.centre.params)[name])
        h = covering_half_width(g0, lo, hi) if self.half_width is None else self.half_width
        # a recorded half-width must cover the box (exact arithmetic): a smaller one would certify
        # fewer plants than the file claims
        if not (_is_number(h) and math.isfinite(h) and h >= 0
                and Fraction(h) >= max(Fraction(g0) - Fraction(lo), Fraction(hi) - Fraction(g0))):
            raise InputError(f"box half_width {h!r} does not cover [{lo!r}, {hi!r}] around {g0!r}")
        return dataclasses.replace(self, route=route, half_width=float(h))

    def _shift_applies(self, model) -> tuple[bool, str]:
        from ..operator.family import SHIFT_FAMILIES, nu_blind

        if self.centre.name not in SHIFT_FAMILIES:
            return False, (f"the exact shift reduction needs a family whose β depends on (parameter + ν) only; "
                           f"{self.centre.name!r} is not one (known: {', '.join(SHIFT_FAMILIES)})")
        shift = SHIFT_FAMILIES[self.centre.name][0]
        if [n for n, _, _ in self.intervals] != [shift]:
            return False, f"the exact shift reduction takes one interval, on {shift!r}"
        if model is not None and not nu_blind(model):
            return False, ("the exact shift reduction needs a network whose branch ignores its ν entry "
                           "(first-layer weights exactly 0 there: `workbench fit --gamma LO:HI` makes one); "
                           "this network reads ν, so k̂ is not a function of γ + ν")
        return True, ""

    def enclosure_half_range(self, B_nu: float) -> float:
        """The ν half-range of the enclosures: B_ν, or for the shift route B_ν + h rounded up."""
        if self.route == "shift":
            return math.nextafter(B_nu + self.half_width, math.inf)
        return B_nu

    def enclosed_parameters(self) -> dict:
        """The parameters the enclosures carry as intervals ({} for one plant and the shift route)."""
        return self.parameters if self.route == "enclosed" else {}

    def to_json(self) -> dict | None:
        """``command_inputs.box`` of a certificate (None for one plant); a resolved box."""
        if self.single:
            return None
        out = {"parameters": {n: [lo, hi] for n, lo, hi in self.intervals}, "route": self.route}
        return out | ({"half_width": self.half_width} if self.route == "shift" else {})

    @classmethod
    def from_json(cls, plant: Plant, obj) -> "PlantBox":
        """The box a certificate records around its ``plant`` (None: the plant alone)."""
        if obj is None:
            return cls(plant)
        box = cls.of(plant, {n: tuple(v) for n, v in obj["parameters"].items()}, obj["route"])
        return dataclasses.replace(box, half_width=obj.get("half_width"))


__all__ = ["Budget", "PlantBox", "Recipe", "RECIPE_VERSION", "recipe_of_v3_inputs"]
