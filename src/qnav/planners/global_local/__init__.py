"""``global-local``: A* on the known map for the route, the learned policy to drive it (the
split of Nav2's planner server and controller server).

A reactive planner that sees a 5x5 window cannot find its way through a maze: it heads for the
goal, meets a wall and circles. Here A* plans the route on the whole map, and the hybrid policy
(Q-table, network where the table knows nothing, SCP shield) only has to drive from one waypoint
to the next, a goal a few cells away, which is what it was trained for. The modules:

- :mod:`.planner`: :class:`GlobalLocalPlanner` and :class:`GlobalLocalResult`;
  :mod:`.settings` its settings, checked once (:class:`GlobalLocalSettings`);
- :mod:`.waypoints`: where the next waypoint is; :mod:`.recovery`: the turn first and the
  route follower;
- :mod:`.kernel`: the whole waypoint loop, one compiled call per plan, handing back to Python
  only for a recovery and at the end; :mod:`.legs`: its Python side.

The rules (docs/method.md, "Global-local", says the same for a reader of the paper):

- **Waypoints**: the next one is the farthest cell of the route at most ``spacing`` (k,
  default 8) route cells on to which the straight segment from the robot's cell crosses free
  cells only (the ``sight`` rule): in open space k cells on, in a corridor the cell before the
  bend. ``waypoints="fixed"`` is every k-th route cell, ``"clearance"`` spaces them by the
  distance to the nearest wall.
- **Turn first** (``align``, as Nav2's rotation shim): before the policy drives a leg, the robot
  turns in place to the heading nearest the waypoint's bearing (at most two turns the shield
  allows; none where it already forces forward). Turns add no length.
- **Shortest steps** (``shortest``, on by default): the policy steps forward only where that is
  an octile-shortest step toward the waypoint, while one is open (:class:`~qnav.planners.drive.Limits`);
  where the shield forces a forward that is not, the 45-degree turn onto one instead.
- **No progress**: a drive toward a waypoint that for its stall budget of steps in a row (moves
  and turns) has not got nearer to it (Euclidean) than it already was, or that loops (a pose
  entered more than ``max_revisits`` times, the hybrid's own rule), has stalled. The budget is
  :data:`STALL_BUDGET` (2) steps; ``stall_budget=None`` sets it per leg to min(current spacing,
  route cells to the waypoint) + 4.
- **Replan**: on a stall the route is repaired locally: A* from where the robot stands back to
  the route k cells past the waypoint it stalled on, then the rest of the route (its tail is
  still A*-shortest to the goal), or no search at all when the robot still stands on the route
  (it only turned). It drives on with waypoints at most half as far apart as the leg it stalled
  on, down to every cell; once it reaches a waypoint nearer the goal (along the route) than
  every waypoint it stalled on, the spacing is k again. A drive that stops short on the goal
  itself ends the run there: the robot has arrived.
- **Recovery from a repeated stall**: the policy is deterministic, so a drive from the same pose
  toward the same waypoint, with no larger stall budget, fails the same way again. Every failed
  drive is remembered by its start pose and waypoint, and the robot never drives one again: the
  route follower takes over. It follows the route cell by cell to that waypoint with the actions
  the SCP shield allows (turn to face the next route cell, then forward; where the shield forces
  ``forward`` it takes that step and turns back), at most :data:`RECOVERY_ACTIONS_PER_CELL` (4)
  actions per route cell. At the waypoint the policy drives again. With ``recover=False`` a
  repeat ends the run instead (reason ``stuck``).
- **Giving up**: after ``max_replans`` (50) replans in a row without progress (reason
  ``replans``; progress is standing nearer the goal, along A*, than ever before in the run, at a
  reached waypoint or after a stall, and resets the count, as Nav2's recovery counter;
  ``replans`` still counts them all), or on the step budget (reason ``step budget``:
  ``steps_per_side`` times (width + height), but never less than :data:`STEPS_PER_ROUTE_CELL`
  steps per cell of the first route).
- **Who drove**: ``decisions`` counts the policy's steps (table, network, escapes) and, as
  ``route``, the recovery's and the turns first; ``policy_share``, ``recovery_share`` and
  ``align_share`` are those as fractions of the steps.

The path is the cells the robot drove (every move behind the shield), so it is a legal
8-neighbour path without corner cutting; A* chooses the goals and, in a recovery, the cells. How
the rules were chosen, with the measurements: docs/measurements.md (global-local).
"""

from qnav._lazy import lazy_exports

# Imported on first use: the command line reads the settings without the compiled planner.
_WHERE = {
    "NAME": "settings",
    "STALL_BUDGET": "settings",
    "GlobalLocalSettings": "settings",
    "WaypointRule": "settings",
    "RECOVERY_ACTIONS_PER_CELL": "recovery",
    "STEPS_PER_ROUTE_CELL": "planner",
    "GlobalLocalPlanner": "planner",
    "GlobalLocalResult": "planner",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
