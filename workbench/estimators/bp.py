"""BP and GA-BP multi-output regressors (paper 002, sec. 3.4).

**BP** (paper 002 eqs. 4-5): one hidden layer of sigmoid units, linear outputs, all outputs
(slip_x, slip_y) trained jointly by back-propagation. We use scikit-learn's ``MLPRegressor``
(logistic hidden units, identity outputs, squared loss, L-BFGS on the back-propagated gradient)
rather than a hand-written network.

**GA-BP**: a genetic algorithm searches the *initial* weights and thresholds; BP training then
starts from the best individual. Chromosome = every weight and threshold: ``m·l + l + l·n + n``
genes for ``m`` inputs, ``l`` hidden and ``n`` output units. (Paper 002 eq. 6 prints
``L = m + n + ml + ln``; the network of eqs. 4-5 has ``l`` hidden thresholds ``a_j`` and ``n``
output thresholds ``b_k``, so we count ``l + n`` thresholds.) Fitness is eq. 7,
``1 / (η1 Σ(ŝx - sx)² + η2 Σ(ŝy - sy)²)`` of the untrained network on the (normalised)
training set; selection is proportional to fitness (eq. 8, roulette wheel); crossover is
single-point with probability ``crossover_prob``; each gene mutates with a small probability
``mutation_prob`` (Gaussian step). The best individual is carried over unchanged (elitism,
``elite`` individuals; the paper does not say — 1 by default keeps the search monotone).

The GA is written in numpy: Optuna's genetic sampler offers no single-point crossover and would
spend one storage round-trip per chromosome evaluation; the operators here are a few lines
each and tested on hand-made chromosomes. Everything is seeded through one
``numpy.random.Generator``.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted, validate_data


def chromosome_length(n_in: int, n_hidden: int, n_out: int) -> int:
    """Genes of a one-hidden-layer network: weights ``m·l + l·n`` and thresholds ``l + n``."""
    return n_in * n_hidden + n_hidden + n_hidden * n_out + n_out


def decode(chrom: np.ndarray, n_in: int, n_hidden: int, n_out: int):
    """Chromosome -> (W1 (m x l), b1 (l), W2 (l x n), b2 (n)), in that gene order."""
    i = 0
    w1 = chrom[i : i + n_in * n_hidden].reshape(n_in, n_hidden)
    i += n_in * n_hidden
    b1 = chrom[i : i + n_hidden]
    i += n_hidden
    w2 = chrom[i : i + n_hidden * n_out].reshape(n_hidden, n_out)
    i += n_hidden * n_out
    b2 = chrom[i : i + n_out]
    return w1, b1, w2, b2


def forward(chrom: np.ndarray, X: np.ndarray, n_hidden: int, n_out: int) -> np.ndarray:
    """Network output for every row of X (sigmoid hidden layer, linear outputs; eqs. 4-5).

    Thresholds enter with a plus sign as biases (``σ(X W1 + b1)``), which is eq. 4's
    ``f(Σ w x - a)`` with ``b1 = -a``: the same family of functions, scikit-learn's convention.
    """
    w1, b1, w2, b2 = decode(chrom, X.shape[1], n_hidden, n_out)
    h = 1.0 / (1.0 + np.exp(-(X @ w1 + b1)))
    return h @ w2 + b2


def fitness(chrom: np.ndarray, X: np.ndarray, Y: np.ndarray, n_hidden: int, weights: np.ndarray) -> float:
    """Paper 002 eq. 7: ``1 / Σ_k η_k Σ_i (ŷ_ik - y_ik)²``."""
    err = forward(chrom, X, n_hidden, Y.shape[1]) - Y
    return 1.0 / float(np.sum(weights * np.sum(err * err, axis=0)))


def roulette_select(fit: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``n`` parents drawn with probability ``p_i = f_i / Σ f_j`` (eq. 8)."""
    p = np.asarray(fit, float)
    if np.any(p < 0) or not np.isfinite(p).all() or p.sum() <= 0:
        raise ValueError("fitness values must be finite, non-negative and not all zero")
    return rng.choice(len(p), size=n, replace=True, p=p / p.sum())


def single_point_crossover(a: np.ndarray, b: np.ndarray, point: int) -> tuple[np.ndarray, np.ndarray]:
    """Children swapping the genes from ``point`` on: ``a[:point] + b[point:]`` and vice versa."""
    if not 0 < point < len(a):
        raise ValueError(f"crossover point must be in 1..{len(a) - 1}, got {point}")
    return np.concatenate([a[:point], b[point:]]), np.concatenate([b[:point], a[point:]])


def mutate(chrom: np.ndarray, prob: float, scale: float, rng: np.random.Generator) -> np.ndarray:
    """Each gene, with probability ``prob``, gets a Gaussian step of s.d. ``scale``."""
    mask = rng.random(chrom.shape) < prob
    out = chrom.copy()
    out[mask] += rng.normal(0.0, scale, int(mask.sum()))
    return out


def genetic_search(
    X: np.ndarray,
    Y: np.ndarray,
    n_hidden: int,
    rng: np.random.Generator,
    *,
    population: int = 40,
    generations: int = 40,
    crossover_prob: float = 0.8,
    mutation_prob: float = 0.02,
    mutation_scale: float = 0.3,
    init_scale: float = 1.0,
    elite: int = 1,
    weights=(1.0, 1.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Best chromosome found and the best fitness per generation (for the report)."""
    n_genes = chromosome_length(X.shape[1], n_hidden, Y.shape[1])
    w = np.asarray(weights, float)
    pop = rng.uniform(-init_scale, init_scale, (population, n_genes))
    fit = np.array([fitness(c, X, Y, n_hidden, w) for c in pop])
    history = [fit.max()]
    for _ in range(generations):
        order = np.argsort(fit)[::-1]
        elites = pop[order[:elite]].copy()
        parents = pop[roulette_select(fit, population - elite, rng)]
        children = parents.copy()
        for i in range(0, len(children) - 1, 2):
            if rng.random() < crossover_prob:
                point = int(rng.integers(1, n_genes))
                children[i], children[i + 1] = single_point_crossover(parents[i], parents[i + 1], point)
        children = np.array([mutate(c, mutation_prob, mutation_scale, rng) for c in children])
        pop = np.vstack([elites, children])
        fit = np.array([fitness(c, X, Y, n_hidden, w) for c in pop])
        history.append(fit.max())
    return pop[int(np.argmax(fit))], np.asarray(history)


class BPRegressor(RegressorMixin, BaseEstimator):
    """One-hidden-layer sigmoid network with linear outputs, multi-output, trained by back-propagation.

    Inputs and outputs are standardised on the training data (paper 002: "the data were
    normalized" after the split) and predictions are transformed back.

    Parameters
    ----------
    hidden : int
        Hidden units ``l``.
    max_iter : int
        L-BFGS iterations of back-propagation training.
    alpha : float
        L2 penalty.
    random_state : int or None
        Seeds the initial weights (BP) and the GA (GA-BP).
    """

    def __init__(self, hidden: int = 10, max_iter: int = 300, alpha: float = 1e-4, random_state: int | None = None):
        self.hidden = hidden
        self.max_iter = max_iter
        self.alpha = alpha
        self.random_state = random_state

    def _initial_chromosome(self, X: np.ndarray, Y: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        return None

    def fit(self, X, y):
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True)
        if not isinstance(self.hidden, int | np.integer) or self.hidden < 1:
            raise ValueError(f"hidden must be a positive integer, got {self.hidden!r}")
        Y = y.reshape(len(y), -1).astype(float)
        self._y_1d = y.ndim == 1
        self.x_scaler_ = StandardScaler().fit(X)
        self.y_scaler_ = StandardScaler().fit(Y)
        Xs, Ys = self.x_scaler_.transform(X), self.y_scaler_.transform(Y)
        rng = np.random.default_rng(self.random_state)
        chrom = self._initial_chromosome(Xs, Ys, rng)
        net = MLPRegressor(
            hidden_layer_sizes=(self.hidden,),
            activation="logistic",
            solver="lbfgs",
            alpha=self.alpha,
            max_iter=self.max_iter,
            random_state=int(rng.integers(2**31 - 1)),
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            if chrom is not None:
                # Start back-propagation from the GA's weights: fit one iteration to create the
                # network's state, overwrite the weights, then continue with warm_start.
                net.set_params(max_iter=1)
                net.fit(Xs, Ys)
                w1, b1, w2, b2 = decode(chrom, Xs.shape[1], self.hidden, Ys.shape[1])
                net.coefs_ = [w1.copy(), w2.copy()]
                net.intercepts_ = [b1.copy(), b2.copy()]
                net.set_params(max_iter=self.max_iter, warm_start=True)
            net.fit(Xs, Ys)
        self.net_ = net
        self.n_outputs_ = Ys.shape[1]
        return self

    def predict(self, X):
        check_is_fitted(self, "net_")
        X = validate_data(self, X, reset=False)
        out = self.net_.predict(self.x_scaler_.transform(X)).reshape(len(X), -1)
        out = self.y_scaler_.inverse_transform(out)
        return out.ravel() if self._y_1d else out

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags


class GABPRegressor(BPRegressor):
    """BP whose initial weights and thresholds come from a genetic algorithm (module docstring).

    Parameters
    ----------
    population, generations : int
        GA population size and number of generations.
    crossover_prob, mutation_prob, mutation_scale : float
        Single-point crossover probability; per-gene mutation probability and step s.d.
    eta : tuple of float
        Output weights ``η1, η2, ...`` of the fitness (eq. 7); default equal.
    elite : int
        Best individuals copied unchanged into the next generation.
    """

    def __init__(
        self,
        hidden: int = 10,
        max_iter: int = 300,
        alpha: float = 1e-4,
        random_state: int | None = None,
        population: int = 40,
        generations: int = 40,
        crossover_prob: float = 0.8,
        mutation_prob: float = 0.02,
        mutation_scale: float = 0.3,
        eta: tuple[float, ...] | None = None,
        elite: int = 1,
    ):
        super().__init__(hidden=hidden, max_iter=max_iter, alpha=alpha, random_state=random_state)
        self.population = population
        self.generations = generations
        self.crossover_prob = crossover_prob
        self.mutation_prob = mutation_prob
        self.mutation_scale = mutation_scale
        self.eta = eta
        self.elite = elite

    def _initial_chromosome(self, X, Y, rng):
        eta = np.ones(Y.shape[1]) if self.eta is None else np.asarray(self.eta, float)
        if eta.shape != (Y.shape[1],):
            raise ValueError(f"eta must have one weight per output ({Y.shape[1]}), got {self.eta!r}")
        # Fitness on a seeded subsample keeps the GA affordable on tens of thousands of rows.
        idx = rng.permutation(len(X))[:2000]
        best, history = genetic_search(
            X[idx], Y[idx], self.hidden, rng,
            population=self.population, generations=self.generations, crossover_prob=self.crossover_prob,
            mutation_prob=self.mutation_prob, mutation_scale=self.mutation_scale, elite=self.elite, weights=eta,
        )
        self.ga_history_ = history
        return best
