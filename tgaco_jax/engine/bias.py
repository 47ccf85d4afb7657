"""Bias plug-ins: the terms a colony adds to Eq. (6)'s log-weights beyond ``α·log τ + β·log η``.

A :class:`Bias` is ``apply(logits, ant, tab, ch, tgt, prev) -> logits`` (each step) and
``prepare(choice, world) -> choice`` (once a run), chosen from the static config:

* :data:`TURN`: TGACO-plus's straightness bonus and turn penalty, ``Choice.turn_logits[prev]``
  (zero for the faithful colonies, so it changes nothing there);
* :data:`GEODESIC`: that plus the pull along the geodesic field, ``−w·(D_j − D_i)`` with ``D``
  the obstacle-aware distance to the goal (``Config.geo_field``);
* :data:`DETOUR`: the same pull, its weight scaled by how much the obstacles bend the way,
  ``D(start)/octile(start, goal) − 1`` (``Config.geo_scale = "detour"``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from .geodesic import detour_excess

__all__ = ["Bias", "TURN", "GEODESIC", "DETOUR", "bias_for"]


class Bias(NamedTuple):
    """A bias plug-in: extra log-weight terms of Eq. (6)."""

    name: str
    #: ``apply(logits, ant, tab, ch, tgt, prev) -> logits``: the terms added to a step's logits
    apply: Callable
    #: ``prepare(choice, world) -> choice``: the run's constants (a :class:`~.choice.Choice`)
    prepare: Callable
    #: whether the walk reads the geodesic field (``WalkTables.geo``)
    geodesic: bool = False


def _turn(logits, ant, tab, ch, tgt, prev):
    return logits + ch.turn_logits[prev]


def _pull(logits, ant, tab, ch, tgt, prev):
    logits = _turn(logits, ant, tab, ch, tgt, prev)
    return logits - ch.geodesic * (tab.geo[tgt] - tab.geo[ant.pos])


def _keep(choice, world):
    return choice


def _needs_field(choice, world):
    if world.geo is None:
        raise ValueError("config.geo_field is true but the world has no geodesic field")
    return choice


def _detour(choice, world):
    _needs_field(choice, world)
    excess = detour_excess(world.geo, world.start, world.goal, world.dims)
    return choice._replace(geodesic=choice.geodesic * excess)


#: Straightness and turn penalty only (every colony without the geodesic field).
TURN = Bias("turn", _turn, _keep)
#: Plus the geodesic pull at the weight ``geodesic``.
GEODESIC = Bias("geodesic", _pull, _needs_field, geodesic=True)
#: Plus the geodesic pull, its weight scaled by the detour the obstacles force.
DETOUR = Bias("detour", _pull, _detour, geodesic=True)


def bias_for(geo_field: bool, geo_scale: str = "fixed") -> Bias:
    """The plug-in of ``Config.geo_field`` and ``Config.geo_scale``."""
    if not geo_field:
        return TURN
    return DETOUR if geo_scale == "detour" else GEODESIC
