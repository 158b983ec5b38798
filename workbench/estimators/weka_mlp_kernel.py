"""The compiled (numba) loops of :class:`~workbench.estimators.weka_mlp.WekaMLPClassifier`.

One hidden layer of sigmoid units, sigmoid outputs, online back-propagation with momentum, in
the floating-point order of Weka 3.6's ``SigmoidUnit`` and ``NeuralNode`` so that the same
weights and rows give the same numbers:

- a unit's input is ``w[0] + x[0] * w[1] + x[1] * w[2] + ...``, summed left to right; its output
  is 0 below -45, 1 above 45, else ``1 / (1 + exp(-input))``;
- an output unit's error is ``(target - out) * (out * (1 - out))`` (target 1 for the row's class,
  else 0); a hidden unit's is ``(sum over outputs c of err_c * w_c[h + 1]) * (out * (1 - out))``,
  with the output weights *before* this row's update (Weka computes every error first);
- each weight moves by ``change = (rate * err) * input + momentum * previous change`` (the bias:
  input 1, ``rate * err + momentum * previous``).

numba compiles without fast-math, so no multiply-add is fused and no sum is reordered: the
loops round as Java does. The row loop is sequential (each row's update feeds the next row), so
it does not vectorise; compiled it costs ~0.13 us per row and epoch for 4 inputs, 3 hidden units
and 3 outputs (0.7 CPU s for 11,300 rows x 500 epochs), mostly the chain of two ``exp`` and two
divisions each row waits for.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sigmoid(v: float) -> float:  # pragma: no cover - compiled
    if v < -45.0:
        return 0.0
    if v > 45.0:
        return 1.0
    return 1.0 / (1.0 + math.exp(-v))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _forward(x: np.ndarray, w_hidden: np.ndarray, w_out: np.ndarray, out_hidden: np.ndarray,
             out: np.ndarray) -> None:  # pragma: no cover - compiled
    n_hidden, n_in = w_hidden.shape[0], x.shape[0]
    for h in range(n_hidden):
        v = w_hidden[h, 0]
        for a in range(n_in):
            v += x[a] * w_hidden[h, a + 1]
        out_hidden[h] = _sigmoid(v)
    for c in range(w_out.shape[0]):
        v = w_out[c, 0]
        for h in range(n_hidden):
            v += out_hidden[h] * w_out[c, h + 1]
        out[c] = _sigmoid(v)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def train(X: np.ndarray, codes: np.ndarray, w_hidden: np.ndarray, w_out: np.ndarray, learning_rate: float,
          momentum: float, n_epochs: int, decay: bool) -> bool:  # pragma: no cover - compiled; tested via fit
    """Train in place for ``n_epochs`` passes over the rows in order; False when the error diverged.

    ``X`` holds the normalised inputs in Weka's (shuffled) row order, ``codes`` the class index of
    each row. ``w_hidden`` is ``(n_hidden, n_in + 1)`` and ``w_out`` ``(n_classes, n_hidden + 1)``,
    bias first. With ``decay`` the rate of epoch ``e`` (from 1) is ``learning_rate / e``. The
    return is False as soon as an epoch's mean squared error is infinite or NaN (Weka then
    restarts with half the learning rate, or gives up). Outputs lie in [0, 1], so that error is
    never infinite, and it is NaN exactly when some output is: the loop checks the outputs and
    skips summing the squares.
    """
    n_rows, n_in = X.shape
    n_hidden, n_classes = w_hidden.shape[0], w_out.shape[0]
    d_hidden = np.zeros_like(w_hidden)
    d_out = np.zeros_like(w_out)
    out_hidden = np.empty(n_hidden)
    err_out = np.empty(n_classes)
    err_hidden = np.empty(n_hidden)
    for epoch in range(1, n_epochs + 1):
        rate = learning_rate / epoch if decay else learning_rate
        diverged = False
        for r in range(n_rows):
            for h in range(n_hidden):
                v = w_hidden[h, 0]
                for a in range(n_in):
                    v += X[r, a] * w_hidden[h, a + 1]
                out_hidden[h] = _sigmoid(v)
            for c in range(n_classes):
                v = w_out[c, 0]
                for h in range(n_hidden):
                    v += out_hidden[h] * w_out[c, h + 1]
                out = _sigmoid(v)
                diverged |= math.isnan(out)
                e = (1.0 if codes[r] == c else 0.0) - out
                err_out[c] = e * (out * (1.0 - out))
            for h in range(n_hidden):
                e = 0.0
                for c in range(n_classes):
                    e += err_out[c] * w_out[c, h + 1]
                err_hidden[h] = e * (out_hidden[h] * (1.0 - out_hidden[h]))
            for c in range(n_classes):
                step = rate * err_out[c]
                change = step + momentum * d_out[c, 0]
                w_out[c, 0] += change
                d_out[c, 0] = change
                for h in range(n_hidden):
                    change = step * out_hidden[h] + momentum * d_out[c, h + 1]
                    w_out[c, h + 1] += change
                    d_out[c, h + 1] = change
            for h in range(n_hidden):
                step = rate * err_hidden[h]
                change = step + momentum * d_hidden[h, 0]
                w_hidden[h, 0] += change
                d_hidden[h, 0] = change
                for a in range(n_in):
                    change = step * X[r, a] + momentum * d_hidden[h, a + 1]
                    w_hidden[h, a + 1] += change
                    d_hidden[h, a + 1] = change
        if diverged:
            return False
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def outputs(X: np.ndarray, w_hidden: np.ndarray, w_out: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """The output units' values for each row of the normalised ``X`` (before Weka's normalisation to a distribution)."""
    n_rows = X.shape[0]
    result = np.empty((n_rows, w_out.shape[0]))
    out_hidden = np.empty(w_hidden.shape[0])
    for r in range(n_rows):
        _forward(X[r], w_hidden, w_out, out_hidden, result[r])
    return result


__all__ = ["outputs", "train"]
