"""The compiled state of a drive and of a ``global-local`` plan, slot by slot, named once.

A drive (:mod:`qnav.planners.drive`) keeps its pose, steps and counts in an int64 array and its
length and best distance in a float64 one. A ``global-local`` plan
(:mod:`qnav.planners.global_local.kernel`) drives many legs and keeps the same slots for the
whole run: its pose, ``STEPS`` the steps of the run so far, the :data:`COUNTS` summed over its
drives, and ``LENGTH`` and ``BEST``; its own slots come after a drive's. So ``X`` is slot 0 and
``LENGTH`` float slot 0 in both.
"""

from __future__ import annotations

import numpy as np

# -- both: the integer slots a drive has and a plan sums ------------------------------------------
# The robot's pose; the steps taken; the turns, the fallbacks (the table knew nothing), the
# escapes (``LOOPS``: the loop breaker took another action than the ranking's first), the steps
# each Decider ranked (``BY_TABLE + d``) and the shield's vetoes of a first choice.
X, Y, H, STEPS, TURNS, FALLBACKS, LOOPS, BY_TABLE, BY_NETWORK, BY_RULE, VETOES = range(11)
#: The counts a plan sums over its drives, in slot order.
COUNTS = np.array([TURNS, FALLBACKS, LOOPS, BY_TABLE, BY_NETWORK, BY_RULE, VETOES], dtype=np.int64)

# -- a drive's own --------------------------------------------------------------------------------
# Steps since it last got nearer its goal; the entries of the pose that ended it (a loop);
# whether its start pose is entered (the first call does it, so a drive is one compiled call);
# steps since it last entered a cell it had never been on, and the cells it has been on (both
# kept only with a cell memory or a hopeless-run window: :class:`~qnav.planners.drive.Limits`).
SINCE_BEST, ENTERED, STARTED, SINCE_NEW, N_CELLS = range(11, 16)
N_DRIVE = 16

# -- a global-local plan's own, after a drive's ---------------------------------------------------
# Its place on the route and the current spacing; replans in a row without progress; waypoints
# sent to; replans; A* expansions of its repairs; failure records; turns toward a waypoint first.
AT, SPACING, SINCE, N_WAYPOINTS, REPLANS, EXPANSIONS, N_FAILED, ALIGNED = range(N_DRIVE, N_DRIVE + 8)
# The last leg: its waypoint's route index and stall budget, the pose it began at; then how it
# ended (LEG_STATUS .. LEG_EH, the columns of a failure record after its pose and waypoint).
LEG_I, LEG_BUDGET, LEG_X, LEG_Y, LEG_H, LEG_STATUS = range(N_DRIVE + 8, N_DRIVE + 14)
LEG_STALL, LEG_MAX, LEG_CELLS, LEG_ENTERED, LEG_EX, LEG_EY, LEG_EH = range(LEG_STATUS + 1, LEG_STATUS + 8)
N_PLAN = LEG_EH + 1
#: A failure record: the leg's start pose and waypoint (5 columns), then LEG_STATUS .. LEG_EH.
N_FAILED_COLS = 5 + N_PLAN - LEG_STATUS

# -- float slots: both, then a plan's own ---------------------------------------------------------
# The length driven; the nearest the robot has been to its goal (a drive: Euclidean to its goal;
# a plan: the A* distance left along its route).
LENGTH, BEST = range(2)
N_DRIVE_FLOATS = 2
#: A plan's: the least distance to go of a waypoint it stalled on (inf: none since the last reset).
STALLED_AT = 2
N_PLAN_FLOATS = 3
