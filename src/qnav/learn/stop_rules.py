"""When Q-learning counts as converged: the stopping rules by name (``[learning] stop_rule``,
``qnav train --stop-rule``). Apart from the compiled episodes, which read them as integers, so
the command line offers them without importing numba."""

from __future__ import annotations

from enum import IntEnum


class StopRule(IntEnum):
    """Which test counts an episode as unchanged (``patience`` unchanged episodes in a row: converged)."""

    DQ = 0  #: no Q value moved by more than ``tolerance`` during the episode
    POLICY = 1  #: no state was added and no update changed its state's greedy action
    STATES = 2  #: no state was added (the size of the state table stayed the same)


#: The stopping rules by name.
STOP_RULES: dict[str, StopRule] = {rule.name.lower(): rule for rule in StopRule}
