"""The static config: whatever changes shapes or program structure (a new value compiles).

:class:`Config` is a frozen, hashable dataclass: ants, iterations, the step budget and the
plug-ins (pheromone layout, heuristic, deadlock policy, dead marks, deposit rule), and the
host-only steps after the colony (:data:`HOST_FIELDS`), which never reach a compiled program.
:func:`config_from_dict` reads a ``[config]`` table of a TOML file or a dict.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from .errors import InputError, InputTypeError, show

__all__ = [
    "Config",
    "config_from_dict",
    "PHEROMONES",
    "HEURISTICS",
    "DEADLOCKS",
    "DEAD_MARKS",
    "DEPOSITS",
    "DEPOSIT_MEASURES",
    "BOUNDS",
    "CHOICE_RULES",
    "LOCAL_UPDATES",
    "EVAPORATIONS",
    "GEO_SCALES",
    "REFINES",
    "HOST_FIELDS",
    "BUILTIN_ALGORITHMS",
]

PHEROMONES = ("node", "edge")
#: The heuristics by name: the built-in ones, and any added with
#: :func:`tgaco_jax.engine.heuristics.register_heuristic` (JAX-free: the CLI's help reads it).
HEURISTICS: list[str] = ["target", "goal", "step"]
DEADLOCKS = ("backtrack", "fail")
DEAD_MARKS = ("walk", "release")
DEPOSITS = ("tgaco", "ant_system", "elitist", "rank", "max_min", "acs")
BOUNDS = ("fixed", "max_min")
CHOICE_RULES = ("proportional", "pseudo_random")
LOCAL_UPDATES = ("none", "acs")
EVAPORATIONS = ("all", "deposited")
DEPOSIT_MEASURES = ("objective", "length")
GEO_SCALES = ("fixed", "detour")
REFINES = ("none", "tube")
#: Config fields that act on the host after the compiled colony: not part of its program.
HOST_FIELDS = (
    "geo_cells",
    "refine",
    "refine_radius",
    "refine_rounds",
    "refine_budget",
    "refine_window",
)


#: The planners that come with the package (``tgaco_jax.api.ALGORITHMS`` is the registry,
#: which starts with these); here so that the command line can list them without JAX.
BUILTIN_ALGORITHMS: tuple[str, ...] = (
    "tgaco",
    "aco",
    "eas",
    "ras",
    "mmas",
    "acs",
    "tgaco-plus",
    "astar",
    "optimal",
)


@dataclasses.dataclass(frozen=True)
class Config:
    """Static configuration: whatever changes shapes or program structure (recompiles).

    Attributes:
      n_ants: ants per iteration (m in Eqs. 7 and 11).
      n_iters: iterations of the colony.
      max_steps: step budget of one walk (a forward move or a backtrack is one step);
        0 = automatic, ``4·(X+Y+Z)`` of the map.
      early_fraction: the share of the iterations in which only the best-so-far path
        deposits (Eq. 11, "the early of iteration").
      pheromone: ``node`` (one τ per cell, Eq. 10) or ``edge`` (one τ per cell × move, Eq. 7).
      heuristic: ``target`` (Eqs. 8–9), ``goal`` (1/d(j, goal)) or ``step`` (1/d_ij, Eq. 5).
      deadlock: ``backtrack`` (anti-deadlock, §3.3) or ``fail`` (a stuck ant fails).
      dead_marks: how long a backtracking ant's dead mark lasts: ``walk`` (the rest of the
        walk: each cell entered at most once, the project's default) or ``release`` (the
        paper's §3.3: the marks of a dead end are released when the ant next moves forward;
        a cell that dies a second time in one walk stays dead, so every walk ends within
        5·N steps whatever the budget — see :mod:`tgaco_jax.engine.walk`).
      deposit: ``tgaco`` (Eq. 11: best-so-far early, every ant later), ``ant_system``
        (Eq. 7: every successful ant, Q/L_k), ``elitist`` (the Ant System and ``elite``
        times the best-so-far path) or ``rank`` (the ``ranks − 1`` best ants by rank and
        ``ranks`` times the best-so-far path) or ``max_min`` (the iteration-best ant alone):
        :mod:`tgaco_jax.engine.deposits`.
      bounds: the pheromone bounds, ``fixed`` (the parameters ``tau_min``, ``tau_max``) or
        ``max_min`` (MMAS's: they follow the best-so-far path, and the trails restart at
        τ_max after the first iteration and after ``restart`` iterations without a better
        path): :mod:`tgaco_jax.engine.bounds`.
      choice_rule: ``proportional`` (Eq. 6's roulette) or ``pseudo_random`` (ACS: the
        arg-max with probability ``q0``): :mod:`tgaco_jax.engine.rules`.
      local_update: ``none`` or ``acs`` (ACS: the walk in lockstep, each step's moves pull
        their τ towards τ0 by ``xi``): :mod:`tgaco_jax.engine.acs`.
      evaporation: ``all`` (every entry evaporates each iteration, lazily) or ``deposited``
        (ACS's global update: only the entries a deposit lands on):
        :mod:`tgaco_jax.engine.acs`.
      deposit_measure: what ranks the ants (the best-so-far path is the least of it) and what
        a deposit divides Q by: ``objective`` (f of Eq. 1, the project's TGACO) or ``length``
        (L, Eqs. 7 and 11 as the paper writes them; classic ACO's preset).
      chunk: steps per inner ``lax.scan``; the walk stops early between chunks once every
        ant has finished.
      postopt: TGACO-plus: shortcut loops and detours of every returned path before it is
        scored and deposits (never makes f worse; see ``engine/postopt.py``).
      geo_field: TGACO-plus: compute the geodesic distance-to-goal field of the map once, so
        that the dynamic weight ``geodesic`` can pull the ants along it. Off, ``geodesic``
        must be 0.
      geo_scale: ``fixed`` (the pull's weight is ``geodesic``) or ``detour`` (it is
        ``geodesic × (D(start)/octile(start, goal) − 1)``: no pull where the obstacles do not
        bend the way, a strong one through a maze).
      geo_cells: the geodesic field's budget of cells (a host step: never recompiles). The
        field covers the cells on the paths from the start at most a radius times the
        shortest (cells outside count as unable to reach the goal: a wall to the ants); the
        radius is 2 where the map has at most ``geo_cells`` cells or the radius-2 region
        fits them, and shrinks (to 1.05 at least) until it does on a bigger one — so a long
        query of a big map costs about ``geo_cells`` cells of search, not the map's. 0: no
        budget. ``extras["geodesic"]`` says what a run's field covered; see
        :func:`tgaco_jax.engine.geodesic.geodesic_field`.
      refine: ``none`` or ``tube``: after the colony, replace its best path by the least-f
        path among the cells within ``refine_radius`` of it (the exact search of
        ``planners/optimal.py`` restricted to that tube; never makes f worse; see
        ``planners/refine.py``). A host step: changing it (or the two below) never
        recompiles the colony.
      refine_radius: the tube's Chebyshev radius in cells.
      refine_rounds: how many tube searches at most, each around the previous one's path,
        stopping once a search changes nothing.
      refine_budget: the most states one tube search may expand (about 15 µs each); a
        search that spends it is tried again at half the radius (a maze's wide tube is
        costly: turning makes nearly all 27 states of each cell worth a look).
      refine_window: a path of more moves is refined stretch by stretch, ``refine_window``
        moves each (every second round shifted by half), so that the work grows with the
        path's length; 0 = the whole path in one search.
    """

    n_ants: int = 50
    n_iters: int = 50
    max_steps: int = 0
    early_fraction: float = 1.0 / 3.0
    pheromone: str = "node"
    heuristic: str = "target"
    deadlock: str = "backtrack"
    dead_marks: str = "walk"
    deposit: str = "tgaco"
    deposit_measure: str = "objective"
    bounds: str = "fixed"
    choice_rule: str = "proportional"
    local_update: str = "none"
    evaporation: str = "all"
    chunk: int = 8
    postopt: bool = False
    geo_field: bool = False
    geo_scale: str = "fixed"
    geo_cells: int = 4194304  # 2**22, engine.geodesic.GEO_CELLS
    refine: str = "none"
    refine_radius: int = 4
    refine_rounds: int = 3
    refine_budget: int = 15000
    refine_window: int = 64

    def __post_init__(self):
        for name in (
            "n_ants",
            "n_iters",
            "chunk",
            "max_steps",
            "geo_cells",
            "refine_radius",
            "refine_rounds",
            "refine_budget",
            "refine_window",
        ):
            # NumPy integers are integers
            v = getattr(self, name)
            if isinstance(v, np.integer):
                object.__setattr__(self, name, int(v))
        for name in ("n_ants", "n_iters", "chunk", "refine_rounds", "refine_budget"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise InputError(f"config.{name} must be a positive integer, got {v!r}")
        if (
            not isinstance(self.max_steps, int)
            or isinstance(self.max_steps, bool)
            or self.max_steps < 0
        ):
            raise InputError(
                f"config.max_steps must be an integer >= 0 (0 = automatic), got {self.max_steps!r}"
            )
        gc = self.geo_cells
        if not isinstance(gc, int) or isinstance(gc, bool) or gc < 0:
            raise InputError(
                f"config.geo_cells must be an integer >= 0 (cells; 0 = no budget), got {gc!r}"
            )
        r = self.refine_radius
        if not isinstance(r, int) or isinstance(r, bool) or r < 0:
            raise InputError(f"config.refine_radius must be an integer >= 0, got {r!r}")
        w = self.refine_window
        if not isinstance(w, int) or isinstance(w, bool) or w < 0 or w in (1, 2):
            raise InputError(
                f"config.refine_window must be 0 (the whole path) or an integer >= 3 (a stretch "
                f"of fewer moves, its two end moves held, cannot change), got {w!r}"
            )
        ef = self.early_fraction
        if isinstance(ef, bool) or not isinstance(ef, int | float | np.integer | np.floating):
            raise InputTypeError(f"config.early_fraction must be a number in [0, 1], got {ef!r}")
        if not (0.0 <= float(ef) <= 1.0):
            raise InputError(f"config.early_fraction must be in [0, 1], got {ef!r}")
        object.__setattr__(self, "early_fraction", float(ef))
        for name, allowed in (
            ("pheromone", PHEROMONES),
            ("heuristic", HEURISTICS),
            ("deadlock", DEADLOCKS),
            ("dead_marks", DEAD_MARKS),
            ("deposit", DEPOSITS),
            ("deposit_measure", DEPOSIT_MEASURES),
            ("bounds", BOUNDS),
            ("choice_rule", CHOICE_RULES),
            ("local_update", LOCAL_UPDATES),
            ("evaporation", EVAPORATIONS),
            ("geo_scale", GEO_SCALES),
            ("refine", REFINES),
        ):
            v = getattr(self, name)
            if v not in allowed:
                raise InputError(
                    f"config.{name} = {v!r} is not allowed; allowed: {', '.join(allowed)}"
                )
        for name in ("postopt", "geo_field"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(
                    f"config.{name} must be true or false, got {getattr(self, name)!r}"
                )

    def replace(self, **changes) -> Config:
        return dataclasses.replace(self, **changes)

    def engine(self) -> Config:
        """This config without its host-only fields (:data:`HOST_FIELDS` at their defaults):
        what the compiled colony depends on, so the key of its program."""
        defaults = _HOST_DEFAULTS
        return (
            self
            if all(getattr(self, k) == v for k, v in defaults.items())
            else self.replace(**defaults)
        )

    def steps_for(self, shape) -> int:
        """The step budget for a map of ``shape``."""
        return int(self.max_steps) if self.max_steps > 0 else 4 * int(sum(shape))


#: The defaults of the host-only fields (what :meth:`Config.engine` resets).
_HOST_DEFAULTS: dict[str, Any] = {
    f.name: f.default for f in dataclasses.fields(Config) if f.name in HOST_FIELDS
}


#: Algorithm presets: the static config and parameter changes that make each colony.
def config_from_dict(
    d: Mapping[str, Any], *, where: str = "config", base: Config | None = None
) -> Config:
    """A :class:`Config` from a ``[config]`` table; unknown keys name the key and ``where``."""
    if not isinstance(d, Mapping):
        raise InputTypeError(f"{where}: the config must be a table of key = value, got {show(d)}")
    fields = {f.name for f in dataclasses.fields(Config)}
    for k in d:
        if k == "rule":
            raise InputError(
                f"{where}: 'rule' is not a config key: the corner rule belongs to the map "
                "(pass rule= to plan, --rule on the command line, or a top-level rule key)"
            )
        if k not in fields:
            raise InputError(
                f"{where}: unknown config key {k!r}; allowed: {', '.join(sorted(fields))}"
            )
    try:
        return (base or Config()).replace(**dict(d))
    except ValueError as e:
        raise InputError(f"{where}: {e}") from None
