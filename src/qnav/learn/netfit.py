"""Training the 28-H-7 network to convergence: full-batch gradients, Adam, early stopping.

The weights are plain arrays ``w1 (h, 28)``, ``b1 (h,)``, ``w2 (7, h)``, ``b2 (7,)``, so this
module needs nothing of :class:`qnav.learn.network.Network`; ``network.fit`` wraps it.

Two losses, one per training rule of the network:

- :func:`paper_gradients`: the paper's eq. 9, the mean square error between the seven sigmoid
  outputs and the one-hot action, the outputs being sigmoid(score) with the winner-take-all
  score ``-||p - W_i||^2`` of prototype ``W_i`` and hidden pattern ``p``. The gradient reaches
  the input-to-hidden weights only; the prototypes move by the winner-take-all rule of eq. 10
  (:func:`kohonen_step`).
- :func:`backprop_gradients`: softmax cross-entropy of the linear scores ``W2 p + b2``, every
  weight by its gradient.

:func:`train` runs either: every epoch one full-batch gradient step with Adam (Kingma and Ba,
2015; the step size is the config's learning rate), the loss measured on a validation split,
and the weights of the best validation epoch kept. Training stops when the validation loss has
not improved for ``patience`` epochs, or at ``max_epochs``. Full batch and a fixed split keep it
deterministic: the same data, weights and seed give the same result.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qnav.robot.actions import N_ACTIONS

Weights = dict[str, np.ndarray]
#: ``(weights, x, one-hot targets) -> (loss, gradients by weight name)``.
Gradients = Callable[[Weights, np.ndarray, np.ndarray], tuple[float, Weights]]

_ADAM_BETA1, _ADAM_BETA2, _ADAM_EPS = 0.9, 0.999, 1e-8

log = logging.getLogger(__name__)


def sigmoid(z: np.ndarray) -> np.ndarray:
    """The logistic function in its stable form."""
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def _prototype_scores(w: Weights, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hidden patterns ``p`` ``(n, h)`` and scores ``-||p - W_i||^2`` ``(n, 7)``, expanded as
    ``-(|p|^2 - 2 p.W_i + |W_i|^2)`` so no ``(n, 7, h)`` array is made."""
    p = sigmoid(x @ w["w1"].T + w["b1"])
    w2 = w["w2"]
    s = 2.0 * p @ w2.T - (p * p).sum(axis=1, keepdims=True) - (w2 * w2).sum(axis=1)
    return p, np.minimum(s, 0.0)


def _paper(w: Weights, x: np.ndarray, t: np.ndarray, prototypes: bool) -> tuple[float, Weights]:
    p, s = _prototype_scores(w, x)
    o = sigmoid(s)
    loss = float(np.mean((o - t) ** 2))
    d_s = 2.0 * (o - t) * o * (1.0 - o) / t.size  # (n, 7)
    # d s_i / d p = -2 (p - W_i);  d s_i / d W_i = 2 (p - W_i)
    d_p = -2.0 * (p * d_s.sum(axis=1, keepdims=True) - d_s @ w["w2"])
    d_z = d_p * p * (1.0 - p)
    grads = {"w1": d_z.T @ x, "b1": d_z.sum(axis=0)}
    if prototypes:
        grads["w2"] = 2.0 * (d_s.T @ p - w["w2"] * d_s.sum(axis=0)[:, None])
    return loss, grads


def paper_gradients(w: Weights, x: np.ndarray, t: np.ndarray) -> tuple[float, Weights]:
    """Eq. 9's mean square error and its gradient for ``w1``, ``b1`` (the hidden layer).

    ``x`` ``(n, 28)``, ``t`` ``(n, 7)`` one-hot. The error is the mean over all n * 7 outputs.
    """
    return _paper(w, x, t, prototypes=False)


def paper_gradients_all(w: Weights, x: np.ndarray, t: np.ndarray) -> tuple[float, Weights]:
    """:func:`paper_gradients` with the gradient for the prototypes ``w2`` too (the ``paper``
    rule's default: the error reaches every weight)."""
    return _paper(w, x, t, prototypes=True)


def kohonen_step(w: Weights, x: np.ndarray, y: np.ndarray, rate: float) -> None:
    """Eq. 10 over the batch, in place: each prototype ``W_i`` moves toward the hidden patterns
    of the states labelled ``i``, ``W_i <- W_i + a (p - W_i)`` once per such state.

    With labels, the neuron that should win is the one pulled. ``k`` pulls of rate ``a`` toward
    patterns are one pull of ``1 - (1 - a)^k`` toward their mean.
    """
    p = sigmoid(x @ w["w1"].T + w["b1"])
    counts = np.bincount(y, minlength=N_ACTIONS)
    sums = np.zeros_like(w["w2"])
    np.add.at(sums, y, p)
    hit = counts > 0
    pull = 1.0 - (1.0 - rate) ** counts[hit]
    w["w2"][hit] += pull[:, None] * (sums[hit] / counts[hit, None] - w["w2"][hit])


def backprop_gradients(w: Weights, x: np.ndarray, t: np.ndarray) -> tuple[float, Weights]:
    """Mean softmax cross-entropy of ``W2 p + b2`` and its gradient for every weight."""
    p = sigmoid(x @ w["w1"].T + w["b1"])
    s = p @ w["w2"].T + w["b2"]
    s -= s.max(axis=1, keepdims=True)
    e = np.exp(s)
    prob = e / e.sum(axis=1, keepdims=True)
    loss = float(-np.mean(np.log(np.maximum((prob * t).sum(axis=1), 1e-300))))
    d_s = (prob - t) / len(t)
    d_z = (d_s @ w["w2"]) * p * (1.0 - p)
    return loss, {"w1": d_z.T @ x, "b1": d_z.sum(axis=0), "w2": d_s.T @ p, "b2": d_s.sum(axis=0)}


@dataclass
class FitLog:
    """What a training run did: epochs run, the best epoch (the epochs of updates behind the
    kept weights; 0 is the start) and the loss per epoch on the training states (before the
    epoch's update) and the validation states (after it; ``nan`` without validation)."""

    epochs: int
    best_epoch: int
    train_loss: np.ndarray
    val_loss: np.ndarray


@dataclass(frozen=True)
class Schedule:
    """How long and how fast: Adam step ``rate``, ``max_epochs``, ``patience`` epochs without a
    better validation loss before stopping, the eq. 10 ``kohonen_rate`` (``paper`` with the
    winner-take-all rule only), ``batch_size`` (``None``: full batch, one step an epoch) and
    ``tolerance``: an epoch improves only if it lowers the best loss so far by more than this
    share of it (the best weights are kept either way), so a loss that creeps down forever
    still stops. ``patience_steps``: the patience is at least this many gradient steps (with
    mini-batches of a small set, few steps make an epoch), rounded up to whole epochs."""

    rate: float
    max_epochs: int
    patience: int
    kohonen_rate: float = 0.05
    batch_size: int | None = None
    tolerance: float = 0.0
    patience_steps: int = 0


def train(
    w: Weights,
    gradients: Gradients,
    x: np.ndarray,
    y: np.ndarray,
    val_idx: np.ndarray,
    schedule: Schedule,
    kohonen: bool = False,
    seed: int = 0,
    progress: Callable[[int], None] | None = None,
) -> tuple[Weights, FitLog]:
    """Full-batch Adam on ``x`` ``(n, 28)``, labels ``y`` ``(n,)``; the states ``val_idx`` are
    held out of the gradient and decide early stopping. Returns the best weights (copies) and
    the log. Without validation states the training loss decides instead.

    ``kohonen`` moves ``w2`` by :func:`kohonen_step` each epoch (the ``paper`` rule) instead of
    by its gradient. ``seed`` orders the mini-batches (unused at full batch). ``progress`` is
    called after each epoch with the epochs done (``max_epochs`` is the cap; early stopping
    usually ends sooner).
    """
    t = np.eye(N_ACTIONS)[y]
    fit_mask = np.ones(len(y), dtype=bool)
    fit_mask[val_idx] = False
    xf, yf, tf = x[fit_mask], y[fit_mask], t[fit_mask]
    xv, tv = x[val_idx], t[val_idx]
    w = {k: v.copy() for k, v in w.items()}
    m = {k: np.zeros_like(v) for k, v in w.items()}
    v2 = {k: np.zeros_like(v) for k, v in w.items()}
    best = {k: v.copy() for k, v in w.items()}
    best_loss, best_epoch, since, ref = np.inf, 0, 0, np.inf
    train_loss = np.full(schedule.max_epochs, np.nan)
    val_loss = np.full(schedule.max_epochs, np.nan)
    rng = np.random.default_rng(seed)
    size = len(yf) if schedule.batch_size is None else schedule.batch_size
    # Without validation at full batch, the epoch's own loss judges the weights it started from.
    judge_start = not len(val_idx) and size >= len(yf)
    per_epoch = -(-len(yf) // size)
    patience = max(schedule.patience, -(-schedule.patience_steps // per_epoch))
    epoch, steps = 0, 0
    for epoch in range(1, schedule.max_epochs + 1):
        start = {k: v.copy() for k, v in w.items()} if judge_start else w
        order = np.arange(len(yf)) if size >= len(yf) else rng.permutation(len(yf))
        losses = []
        for i in range(0, len(yf), size):
            idx = order[i : i + size]
            loss, grads = gradients(w, xf[idx], tf[idx])
            losses.append(loss * len(idx))
            steps += 1
            for k, g in grads.items():
                m[k] = _ADAM_BETA1 * m[k] + (1 - _ADAM_BETA1) * g
                v2[k] = _ADAM_BETA2 * v2[k] + (1 - _ADAM_BETA2) * g * g
                m_hat = m[k] / (1 - _ADAM_BETA1**steps)
                v_hat = v2[k] / (1 - _ADAM_BETA2**steps)
                w[k] -= schedule.rate * m_hat / (np.sqrt(v_hat) + _ADAM_EPS)
            if kohonen:
                kohonen_step(w, xf[idx], yf[idx], schedule.kohonen_rate)
        train_loss[epoch - 1] = sum(losses) / len(yf)
        if len(val_idx):  # the weights after this epoch's update, on the held-out split
            judged, judged_w, judged_epoch = gradients(w, xv, tv)[0], w, epoch
            val_loss[epoch - 1] = judged
        elif judge_start:
            judged, judged_w, judged_epoch = train_loss[epoch - 1], start, epoch - 1
        else:
            judged, judged_w, judged_epoch = gradients(w, xf, tf)[0], w, epoch
        if progress is not None:
            progress(epoch)
        if judged < best_loss:
            best_loss, best_epoch = judged, judged_epoch
            best = {k: v.copy() for k, v in judged_w.items()}
        if judged < ref - schedule.tolerance * abs(ref) or not np.isfinite(ref):
            ref, since = judged, 0
        else:
            since += 1
            if since >= patience:
                break
    log.debug(
        "network fit on %d states: %d epochs, best epoch %d, loss %.4g", len(yf), epoch, best_epoch, best_loss
    )
    return best, FitLog(epoch, best_epoch, train_loss[:epoch], val_loss[:epoch])
