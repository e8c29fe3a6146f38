"""Agreement of a fitted network with its Q-table, as the paper measured it and beside it.

- :func:`fitted_agreement`: the share of the states the network was fitted on where its action
  equals the table's a*(s) (the paper's 786 of 1021).
- :func:`held_out_agreement`: the same on table states kept out of fitting, which is what the
  hybrid planner lives on when it meets a state the table does not know.
- :func:`majority_agreement`: the baseline that always answers the commonest action of the
  fitted states, on the same states; a net that does not learn sits at it.

Label quality (how many of the table's actions are exactly optimal) is
:func:`qnav.learn.optimal.label_optimality`.
"""

from __future__ import annotations

import numpy as np

from qnav.learn.network import Network
from qnav.robot.actions import N_ACTIONS


def _share(hit: np.ndarray) -> float | None:
    return float(hit.mean()) if len(hit) else None


def fitted_agreement(net: Network, x: np.ndarray, y: np.ndarray, fitted_idx: np.ndarray) -> float:
    """Share of the fitted states ``fitted_idx`` (rows of ``x`` ``(n, 28)``, labels ``y``) where
    the network picks the table's action."""
    share = _share(net.act(x[fitted_idx]) == y[fitted_idx])
    return float("nan") if share is None else share


def held_out_agreement(net: Network, x: np.ndarray, y: np.ndarray, held_idx: np.ndarray) -> float | None:
    """The same share on held-out states; ``None`` when none were held out."""
    return _share(net.act(x[held_idx]) == y[held_idx])


def majority_action(y: np.ndarray, fitted_idx: np.ndarray) -> int:
    """The commonest table action among the fitted states (ties: the lower action)."""
    return int(np.bincount(y[fitted_idx], minlength=N_ACTIONS).argmax())


def majority_agreement(y: np.ndarray, fitted_idx: np.ndarray, idx: np.ndarray | None = None) -> float:
    """Share of the states ``idx`` (default: the fitted ones) whose table action is the fitted
    states' commonest action."""
    idx = fitted_idx if idx is None else idx
    return float(np.mean(y[idx] == majority_action(y, fitted_idx))) if len(idx) else float("nan")


def agreement_report(
    net: Network, x: np.ndarray, y: np.ndarray, fitted_idx: np.ndarray, held_idx: np.ndarray
) -> dict[str, float | None]:
    """``agreement``, ``agreement_held_out``, ``agreement_majority`` (on the fitted states) and
    ``agreement_majority_held_out``, the figures ``qnav train --json`` prints."""
    return {
        "agreement": fitted_agreement(net, x, y, fitted_idx),
        "agreement_held_out": held_out_agreement(net, x, y, held_idx),
        "agreement_majority": majority_agreement(y, fitted_idx),
        "agreement_majority_held_out": majority_agreement(y, fitted_idx, held_idx) if len(held_idx) else None,
    }
