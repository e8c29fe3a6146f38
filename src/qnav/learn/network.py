"""The paper's network (eq. 8-10): 28 inputs, a sigmoid hidden layer, 7 outputs read
winner-take-all, trained on the state-action pairs of the converged Q-table.

Hidden size: eq. 8, n = sqrt(n_in + n_out) + A = sqrt(35) + 4 ~ 10 with A = 4, the default.

The output layer is the paper's competitive layer: output neuron i holds a prototype W_i of
hidden patterns, its net value is the negative squared distance -||p - W_i||^2 (the net input of
a competitive layer), and the neuron with the highest net value wins.

Two training rules, both trained to convergence by :mod:`qnav.learn.netfit` (full batch, Adam,
early stopping on a validation split with the best weights restored, a cap on epochs):

``paper``
    Eq. 9 as written: steepest descent on the mean square error between the seven sigmoid
    outputs sigmoid(net value) and the one-hot table action, the winner read out. The paper
    names the whole net a back propagation feed-forward network trained by steepest-descent
    back propagation, so the error reaches every weight, the prototypes included. Eq. 10, the
    winner-take-all (Kohonen) rule for the hidden-to-output weights, is not part of it by
    default: as written it moves the neuron with the highest net value, whichever action the
    table holds, so the labels never reach the output layer; even read with labels (the
    neuron that should win is pulled toward the hidden pattern) the prototypes become class
    means of hidden patterns, and the net stayed at or below the share of the commonest action
    on the paper map's tables (32-40% agreement where that share is 35-39%).
    ``NetworkConfig(wta=True)`` keeps that reading (eq. 10 with labels, error into the hidden
    layer only) to compare.

``backprop``
    Every weight by backpropagation of the softmax cross-entropy (the loss a classifier trained
    this way normally uses), scores = W2 p + b2, read by argmax.

Beyond the paper, :data:`WIDE` is a 28-64-7 net under ``backprop`` fitted without a
validation split, as far as it goes: it reproduces the table's action on all the states it was
fitted on (the paper's measure), where the 28-10-7 net cannot. On held-out states it does no
better than the small net: most table states were tried a handful of times and their actions
are not a function a net can generalise (about half are exactly optimal).

Everything is seeded: the same data and seed give the same weights.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass, field

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.learn import netfit
from qnav.learn.encoders import N_FEATURES, write_features
from qnav.learn.netfit import FitLog
from qnav.robot.actions import N_ACTIONS

RULES = ("paper", "backprop")


@dataclass(frozen=True)
class NetworkConfig:
    """Shape and training settings of the network.

    Training runs on mini-batches of ``batch_size`` states (``None``: full batch, one step an
    epoch) with Adam of step ``learning_rate`` (``None``: 0.01, eq. 9's value, for both rules) for
    at most ``epochs`` epochs. A ``validation`` share of the training states is kept out of the
    gradient; training stops when their loss has not improved by more than ``tolerance`` (a
    share of it) for ``patience`` epochs, and the best epoch's weights are kept. With
    ``validation`` 0 the training loss decides instead (the net fits its states as far as it
    can). ``holdout`` is the share of table states kept out of
    training altogether, to measure agreement on states the net never saw. ``wta`` (``paper``
    only) moves the prototypes by eq. 10 at ``kohonen_rate`` instead of by the error.
    ``blas_threads`` holds BLAS to that many threads while fitting (threadpoolctl; ``None``:
    BLAS's own count): the matrices are small (256 x 28 by 28 x 10), so more threads only spin,
    the more so on a shared machine, and one thread gives the same bits on any core count.

    ``patience_steps``: the patience is at least this many gradient steps, in whole epochs.

    The defaults fit in seconds (issue 20, :data:`FAST_FIT`): mini-batches of 256 take ~60
    steps an epoch on 16,000 states, so the patience counted in epochs is 40, and never below
    200 gradient steps (a paper-map table of ~700 fitted states makes 3 steps an epoch). On the
    general preset's 20,000 states this fit both rules in 6.8 s of CPU against 16.0 s for the
    full-batch fit it replaced (``batch_size=None, patience=200, patience_steps=0,
    blas_threads=None``: :data:`FULL_BATCH`), with higher agreement fitted and held out (paper
    rule 42.5%/42.5% against 42.1%/40.9%, backprop 43.6%/41.5% against 42.9%/40.9%).
    """

    rule: str = "paper"
    hidden: int = 10
    learning_rate: float | None = None
    kohonen_rate: float = 0.05
    epochs: int = 5000
    batch_size: int | None = 256
    holdout: float = 0.2
    validation: float = 0.15
    patience: int = 40
    tolerance: float = 1e-2
    wta: bool = False
    blas_threads: int | None = 1
    patience_steps: int = 200

    def __post_init__(self) -> None:
        checks = [
            (self.rule in RULES, f"rule must be one of {', '.join(RULES)}"),
            (self.hidden >= 1, "hidden must be at least 1"),
            (
                self.learning_rate is None or (self.learning_rate > 0 and math.isfinite(self.learning_rate)),
                "learning_rate must be > 0",
            ),
            (0 < self.kohonen_rate <= 1, "kohonen_rate must be in (0, 1]"),
            (self.epochs >= 1, "epochs must be at least 1"),
            (self.batch_size is None or self.batch_size >= 1, "batch_size must be at least 1 (or None)"),
            (0 <= self.holdout < 1, "holdout must be in [0, 1)"),
            (0 <= self.validation < 1, "validation must be in [0, 1)"),
            (self.patience >= 1, "patience must be at least 1"),
            (0 <= self.tolerance < 1, "tolerance must be in [0, 1)"),
            (not self.wta or self.rule == "paper", "wta (eq. 10) applies to the paper rule only"),
            (
                self.blas_threads is None or self.blas_threads >= 1,
                "blas_threads must be at least 1 (or None)",
            ),
        ]
        for ok, message in checks:
            if not ok:
                raise ArgumentError(f"network config: {message}")

    @property
    def rate(self) -> float:
        """The learning rate in force (Adam's step size)."""
        return 0.01 if self.learning_rate is None else self.learning_rate


#: The fast fitting of :class:`NetworkConfig`'s docstring (its defaults), as fields to set on it.
FAST_FIT = {"batch_size": 256, "patience": 40, "patience_steps": 200, "blas_threads": 1}
#: The full-batch fitting that was the default before issue 20 (``builtin:general`` until then).
FULL_BATCH = {"batch_size": None, "patience": 200, "patience_steps": 0, "blas_threads": None}

#: Beyond the paper (see the module docstring): 64 hidden units, every weight by backprop,
#: no validation split, Adam step 0.02 for at most 1500 epochs.
WIDE = NetworkConfig(rule="backprop", hidden=64, learning_rate=0.02, epochs=1500, validation=0.0)

_sigmoid = netfit.sigmoid


@dataclass
class Network:
    """Weights of the 28-H-7 network.

    Attributes:
        w1: ``(hidden, 28)`` input-to-hidden weights; ``b1`` ``(hidden,)``.
        w2: ``(7, hidden)`` hidden-to-output weights (prototypes under the ``paper`` rule);
            ``b2`` ``(7,)`` (unused, zero, under ``paper``).
        rule: the training rule, which also fixes how scores are read.
    """

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    rule: str = "paper"

    @classmethod
    def initial(cls, hidden: int, rule: str, seed: int) -> Network:
        """Seeded small random weights (Glorot-uniform)."""
        rng = np.random.default_rng(seed)
        lim1 = math.sqrt(6.0 / (N_FEATURES + hidden))
        lim2 = math.sqrt(6.0 / (hidden + N_ACTIONS))
        w1 = rng.uniform(-lim1, lim1, (hidden, N_FEATURES))
        w2 = (
            rng.uniform(0.0, 1.0, (N_ACTIONS, hidden))
            if rule == "paper"
            else rng.uniform(-lim2, lim2, (N_ACTIONS, hidden))
        )
        return cls(w1, np.zeros(hidden), w2, np.zeros(N_ACTIONS), rule)

    @property
    def hidden(self) -> int:
        return int(self.w1.shape[0])

    def hidden_layer(self, x: np.ndarray) -> np.ndarray:
        """Hidden activations, ``(n, hidden)``, of inputs ``x`` ``(n, 28)``."""
        return _sigmoid(x @ self.w1.T + self.b1)

    def scores(self, x: np.ndarray) -> np.ndarray:
        """Output scores ``(n, 7)``; the action is their argmax (winner-take-all)."""
        p = self.hidden_layer(np.atleast_2d(np.asarray(x, dtype=np.float64)))
        if self.rule == "paper":
            return -((p[:, None, :] - self.w2[None, :, :]) ** 2).sum(axis=2)
        return p @ self.w2.T + self.b2

    def act(self, x: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """The winning action per input row, ``(n,)``; ``stop`` never wins (it is a rule), and
        with ``mask`` ``(n, 7)`` or ``(7,)`` only allowed actions compete."""
        s = self.scores(x)
        s[:, N_ACTIONS - 1] = -np.inf
        if mask is not None:
            s = np.where(np.broadcast_to(np.asarray(mask, dtype=bool), s.shape), s, -np.inf)
        return np.argmax(s, axis=1)

    # -- storage in model files ----------------------------------------------------------------
    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        """The weights as named arrays for :mod:`qnav.learn.model`."""
        return {
            f"{prefix}w1": self.w1,
            f"{prefix}b1": self.b1,
            f"{prefix}w2": self.w2,
            f"{prefix}b2": self.b2,
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], prefix: str, rule: str) -> Network:
        """Rebuild from :meth:`arrays`; raises ``KeyError`` if a weight is missing."""
        w1, b1 = arrays[f"{prefix}w1"], arrays[f"{prefix}b1"]
        w2, b2 = arrays[f"{prefix}w2"], arrays[f"{prefix}b2"]
        h = w1.shape[0]
        if (
            w1.shape != (h, N_FEATURES)
            or b1.shape != (h,)
            or w2.shape != (N_ACTIONS, h)
            or b2.shape != (N_ACTIONS,)
        ):
            raise ValueError("network weights have inconsistent shapes")
        return cls(w1, b1, w2, b2, rule)


@dataclass
class Agreement:
    """How often the network picks the table's action a*(s).

    ``confusion[i, j]`` counts states whose table action is ``i`` and network action ``j``.
    """

    train: float
    held_out: float | None
    all: float
    states: int
    matches: int
    per_action: dict[str, float] = field(default_factory=dict)
    confusion: np.ndarray = field(default_factory=lambda: np.zeros((N_ACTIONS, N_ACTIONS), dtype=np.int64))

    def to_dict(self) -> dict[str, object]:
        return {
            "train": self.train,
            "held_out": self.held_out,
            "all": self.all,
            "states": self.states,
            "matches": self.matches,
            "per_action": self.per_action,
            "confusion": self.confusion.tolist(),
        }


def fit(
    x: np.ndarray,
    y: np.ndarray,
    cfg: NetworkConfig,
    seed: int = 0,
    net: Network | None = None,
    log: list[FitLog] | None = None,
    progress: Callable[[int], None] | None = None,
) -> Network:
    """Train a network on inputs ``x`` ``(n, 28)`` and table actions ``y`` ``(n,)`` in 0..5.

    ``net`` continues from given weights (trained in place and returned); otherwise the start
    is :meth:`Network.initial` of ``seed``. The validation split is drawn from ``seed`` too.
    With ``log``, the run's :class:`~qnav.learn.netfit.FitLog` is appended to it. ``progress``
    is called after each epoch with the epochs done (of at most ``cfg.epochs``).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.int64)
    if x.ndim != 2 or x.shape[1] != N_FEATURES or len(x) != len(y) or len(y) == 0:
        raise ArgumentError(f"network training needs (n, {N_FEATURES}) inputs and n labels, n > 0")
    if y.min() < 0 or y.max() >= N_ACTIONS - 1:
        raise ArgumentError("network labels must be moving actions 0..5 (stop is a rule, not learned)")
    net = net or Network.initial(cfg.hidden, cfg.rule, seed)
    _, val_idx = split(len(y), cfg.validation, seed + 1)
    if len(val_idx) == len(y):  # too few states to spare any: the training loss decides
        val_idx = val_idx[:0]
    names = ("w1", "b1", "w2") if cfg.rule == "paper" else ("w1", "b1", "w2", "b2")
    weights = {k: getattr(net, k) for k in names}
    if cfg.rule == "backprop":
        gradients = netfit.backprop_gradients
    else:
        gradients = netfit.paper_gradients if cfg.wta else netfit.paper_gradients_all
    schedule = netfit.Schedule(
        cfg.rate,
        cfg.epochs,
        cfg.patience,
        cfg.kohonen_rate,
        cfg.batch_size,
        cfg.tolerance,
        cfg.patience_steps,
    )
    with _blas_threads(cfg.blas_threads):
        best, run = netfit.train(
            weights, gradients, x, y, val_idx, schedule, kohonen=cfg.wta, seed=seed + 2, progress=progress
        )
    for k in names:
        getattr(net, k)[...] = best[k]
    if log is not None:
        log.append(run)
    return net


def _blas_threads(limit: int | None) -> AbstractContextManager[object]:
    """BLAS held to ``limit`` threads inside the block (``None``: left as it is)."""
    if limit is None:
        return contextlib.nullcontext()
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=limit, user_api="blas")


def split(n: int, holdout: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded train / held-out index split of ``n`` states."""
    order = np.random.default_rng(seed).permutation(n)
    cut = n - round(holdout * n)
    return np.sort(order[:cut]), np.sort(order[cut:])


def agreement(
    net: Network, x: np.ndarray, y: np.ndarray, train_idx: np.ndarray, held_idx: np.ndarray
) -> Agreement:
    """:class:`Agreement` of ``net`` with the table actions ``y``."""
    from qnav.robot.actions import Action

    pred = net.act(x)
    hit = pred == y
    confusion = np.zeros((N_ACTIONS, N_ACTIONS), dtype=np.int64)
    np.add.at(confusion, (y, pred), 1)
    per_action = {
        Action(a).name.lower(): float(hit[y == a].mean()) for a in range(N_ACTIONS - 1) if np.any(y == a)
    }
    return Agreement(
        train=float(hit[train_idx].mean()) if len(train_idx) else float("nan"),
        held_out=float(hit[held_idx].mean()) if len(held_idx) else None,
        all=float(hit.mean()),
        states=len(y),
        matches=int(hit.sum()),
        per_action=per_action,
        confusion=confusion,
    )


@numba.njit(cache=True, nogil=True)
def scores_of_key(
    key: np.int64, w1: np.ndarray, b1: np.ndarray, w2: np.ndarray, b2: np.ndarray, paper_rule: bool
) -> np.ndarray:
    """The network's 7 scores for one paper state key (compiled; the paper key of a state under
    any encoder is :func:`qnav.learn.encoders.network_key`)."""
    buffers = np.zeros((3, max(N_FEATURES, w1.shape[0], N_ACTIONS)))
    scores_into(key, w1, b1, w2, b2, paper_rule, buffers)
    return buffers[2, :N_ACTIONS].copy()


@numba.njit(cache=True, nogil=True)
def scores_into(
    key: np.int64,
    w1: np.ndarray,
    b1: np.ndarray,
    w2: np.ndarray,
    b2: np.ndarray,
    paper_rule: bool,
    buffers: np.ndarray,
) -> None:
    """:func:`scores_of_key` without allocating, for the training loop: ``buffers`` is float64
    ``(3, n)`` with n >= 28, hidden, 7; row 0 takes the input, row 1 the hidden layer and the
    scores land in ``buffers[2, :7]``."""
    write_features(key, buffers, 0)
    hidden = w1.shape[0]
    for j in range(hidden):
        z = b1[j]
        for i in range(N_FEATURES):
            z += w1[j, i] * buffers[0, i]
        buffers[1, j] = 1.0 / (1.0 + math.exp(-z))
    for a in range(N_ACTIONS):
        s = 0.0
        if paper_rule:
            for j in range(hidden):
                d = buffers[1, j] - w2[a, j]
                s -= d * d
        else:
            s = b2[a]
            for j in range(hidden):
                s += w2[a, j] * buffers[1, j]
        buffers[2, a] = s
