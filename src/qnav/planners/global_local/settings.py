"""``global-local``'s settings, checked once (:class:`GlobalLocalSettings`): what
``GlobalLocalPlanner(model, **settings)`` takes, ``qnav plan`` / ``qnav evaluate`` set with
``--planner-option NAME=VALUE`` and a suite with its ``[settings.global-local]`` table
(:func:`qnav.planners.registry.planner_settings` reads both)."""

from __future__ import annotations

import operator
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from qnav.errors import ArgumentError

NAME = "global-local"


class WaypointRule(StrEnum):
    """How far on the next waypoint is (:mod:`.waypoints` says how each rule places it)."""

    SIGHT = "sight"
    FIXED = "fixed"
    CLEARANCE = "clearance"


#: Steps in a row toward a waypoint that bring the robot no nearer before the drive counts as
#: stalled (the default): after the turn toward the waypoint, a policy that turns away twice or
#: moves without getting nearer is leaving the line, and a replan costs less length than the
#: detour it starts (docs/measurements.md).
STALL_BUDGET = 2


def _integer(value: object, label: str, least: int = 1) -> int:
    """``value`` as an ``int`` if it is an integer (``int``, a numpy integer: anything
    :func:`operator.index` takes, but not a bool) of at least ``least``."""
    number: int | None = None
    if not isinstance(value, bool | np.bool_):
        try:
            number = operator.index(value)  # type: ignore[arg-type]
        except TypeError:
            number = None
    if number is None or number < least:
        raise ArgumentError(f"{NAME}: {label} must be an integer >= {least}, got {value!r}")
    return int(number)


def _flag(value: object, label: str) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ArgumentError(f"{NAME}: {label} must be true or false, got {value!r}")
    return bool(value)


#: The settings the drive among moving obstacles reads (:mod:`.walking`); the others steer only
#: a plan on a still map (that drive's step budget is the evaluation's, its waypoints always the
#: ``sight`` rule's, its replans and recoveries its own).
MOVING_SETTINGS = ("spacing", "stall_budget", "max_revisits", "align", "shortest")


@dataclass(frozen=True)
class GlobalLocalSettings:
    """The planner's settings (the rules they steer: :mod:`qnav.planners.global_local`).

    Attributes:
        spacing: the most route cells between waypoints (k).
        stall_budget: steps toward a waypoint without getting nearer before a replan;
            ``None`` sets it for every leg to min(current spacing, route cells to the waypoint)
            + 4 (:data:`~.kernel.LEG_STALL_SLACK`).
        max_replans: replans in a row without progress allowed before the run fails (0: never
            replan); progress resets the count.
        steps_per_side: the step budget is this times (width + height), at least
            :data:`~.planner.STEPS_PER_ROUTE_CELL` per cell of the first route.
        max_revisits: the local drive's loop rule (see :mod:`qnav.planners.learned`).
        recover: on a drive that would repeat one that already failed (same pose, same
            waypoint), let the route follower take it to the waypoint (``True``) or end the run
            with reason ``stuck`` (``False``).
        waypoints: how far on the next waypoint is (:class:`WaypointRule`:
            ``"sight"``, ``"fixed"`` or ``"clearance"``).
        align: turn toward each waypoint before the policy drives to it.
        shortest: the policy steps forward only where that is an octile-shortest step toward
            the waypoint while one is open (it chooses the staircase and when to turn; a detour
            only where walls block every shortest step); where the SCP forces a forward that
            is no shortest step, the 45-degree turn onto one instead
            (:class:`~qnav.planners.drive.Limits`).
    """

    spacing: int = 8
    stall_budget: int | None = STALL_BUDGET
    max_replans: int = 50
    steps_per_side: int = 4
    max_revisits: int = 3
    recover: bool = True
    waypoints: WaypointRule = WaypointRule.SIGHT
    align: bool = True
    shortest: bool = True

    def __post_init__(self) -> None:
        put = object.__setattr__  # frozen: the checked values replace the given ones once
        put(self, "spacing", _integer(self.spacing, "spacing"))
        if self.stall_budget is not None:
            put(self, "stall_budget", _integer(self.stall_budget, "stall_budget"))
        put(self, "max_replans", _integer(self.max_replans, "max_replans", least=0))
        put(self, "steps_per_side", _integer(self.steps_per_side, "steps_per_side"))
        put(self, "max_revisits", _integer(self.max_revisits, "max_revisits"))
        put(self, "recover", _flag(self.recover, "recover"))
        put(self, "align", _flag(self.align, "align"))
        put(self, "shortest", _flag(self.shortest, "shortest"))
        try:
            put(self, "waypoints", WaypointRule(self.waypoints))
        except ValueError:
            rules = ", ".join(r.value for r in WaypointRule)
            raise ArgumentError(f"{NAME}: waypoints must be one of {rules}, got {self.waypoints!r}") from None
