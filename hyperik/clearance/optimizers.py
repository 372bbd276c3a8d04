"""The optimizers of the clearance search over the trials of one backbone: a seeded, vectorised differential
evolution (scipy's) from a Latin hypercube, and a local polish of its best (compass search or Nelder-Mead)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy._lib._util import rng_integers
from scipy.optimize import minimize
from scipy.optimize._differentialevolution import DifferentialEvolutionSolver

from hyperik.clearance.settings import SearchSettings
from hyperik.clearance.trials import BackboneTrials
from hyperik.jit import njit

STALL_GENERATIONS = 12  # differential evolution stops when its best has not improved for this many


def latin_hypercube(size: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """(size, d) Latin hypercube sample in the unit cube: each column has one point at a uniform place in each
    of the ``size`` equal strata of [0, 1], in a random order.  The draws of
    ``scipy.stats.qmc.LatinHypercube(d, rng=parent).random(size)`` where ``rng`` is ``parent.spawn(1)[0]``,
    number for number: importing scipy.stats would cost a plan 0.3-1 s."""
    offsets = rng.uniform(size=(size, d))
    strata = np.tile(np.arange(1, size + 1), (d, 1))
    for i in range(d):
        rng.shuffle(strata[i, :])
    return (strata.T - offsets) / size


def initial_population(bounds: np.ndarray, size: int, seeds: list[np.ndarray], seed: int) -> np.ndarray:
    """(size, N) Latin hypercube population in ``bounds`` (N, 2), its first rows replaced by ``seeds``."""
    low, high = bounds[:, 0], bounds[:, 1]
    unit = latin_hypercube(size, bounds.shape[0], np.random.default_rng(seed).spawn(1)[0])
    pop = unit * (high - low) + low
    for i, s in enumerate(seeds[: size // 2]):
        pop[i] = np.clip(s, low, high)
    return pop


def _compass_polish(trials: BackboneTrials, x: np.ndarray, f: float, budget: int) -> tuple[np.ndarray, float]:
    """Compass search from ``x``: the 4N steps of +-s and +-s/3 along each axis one batch; move to the best if
    it improves, else shrink s ninefold; until the budget is spent or s is below 1e-4 of the bounds."""
    bounds = np.array(trials.bounds)
    width = bounds[:, 1] - bounds[:, 0]
    step = 0.05 * width
    n = x.size
    used = 0
    while used + 4 * n <= budget and np.max(step / width) > 1e-4:
        moves = np.concatenate([np.diag(step), -np.diag(step), np.diag(step / 3), -np.diag(step / 3)])
        polls = trials.clamp(x + moves)
        values = trials.evaluate(polls)[0]
        used += 4 * n
        k = int(np.argmin(values))
        if values[k] < f - 1e-12:
            x, f = polls[k], float(values[k])
        else:
            step = step / 9.0
    return x, f


def _nelder_mead_polish(
    trials: BackboneTrials, x: np.ndarray, f: float, budget: int
) -> tuple[np.ndarray, float]:
    res = minimize(
        lambda v: float(trials.evaluate(v[None])[0][0]),
        x,
        method="Nelder-Mead",
        bounds=trials.bounds,
        options={"maxfev": max(budget, 1), "xatol": 1e-5, "fatol": 1e-7},
    )
    if res.fun < f:
        return np.asarray(res.x, dtype=float), float(res.fun)
    return x, f


POLISH: dict[str, Callable] = {"compass": _compass_polish, "nelder-mead": _nelder_mead_polish}

SAMPLES = 5  # the members scipy's mutation draws for each trial (_mutate_many asks _select_samples for 5)


def generation_samples(rng: np.random.Generator, index: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """(S, 5) the members scipy's differential evolution draws for the trials of ``candidates`` (S,), number
    for number, at once: scipy shuffles the index ``index`` (P,) in place for each candidate and takes the
    first five of its first six but the candidate (four where P is 5); the draws alone decide each shuffle, so
    the S shuffles are the rows of one ``rng.permuted`` applied in turn, ``index`` left shuffled."""
    n = index.size
    perms = rng.permuted(np.broadcast_to(np.arange(n), (len(candidates), n)), axis=1)
    out = np.empty((len(candidates), min(SAMPLES, n - 1)), dtype=index.dtype)
    shuffled_samples(perms, index, np.asarray(candidates, dtype=index.dtype), out)
    return out


@njit
def shuffled_samples(perms: np.ndarray, index: np.ndarray, candidates: np.ndarray, out: np.ndarray) -> None:
    """The shuffles of :func:`generation_samples`, compiled: for each row m of ``perms`` (S, P) in turn,
    ``index = index[perms[m]]`` (in place) and ``out[m]`` the first W of ``index``'s first W + 1 entries that
    are not ``candidates[m]``."""
    n, width = index.shape[0], out.shape[1]
    current = index.copy()
    for m in range(perms.shape[0]):
        for i in range(n):
            index[i] = current[perms[m, i]]
        for i in range(n):
            current[i] = index[i]
        got = 0
        for i in range(min(width + 1, n)):
            if got < width and current[i] != candidates[m]:
                out[m, got] = current[i]
                got += 1
        for i in range(min(width + 1, n)):  # (a candidate among the first: it follows the others, as scipy's)
            if got < width and current[i] == candidates[m]:
                out[m, got] = current[i]
                got += 1


@njit
def mutated(population: np.ndarray, samples: np.ndarray, scale: float, fill_point: np.ndarray,
            uniforms: np.ndarray, cross_over: float) -> tuple[np.ndarray, int]:
    """scipy's best1bin trials (P, N) in the unit cube, and how many of their variables lie outside [0, 1]:
    member i's variable v is the mutant's, ``population[0] + scale * (population[r0] - population[r1])`` (r0,
    r1 the first two of ``samples[i]``), where ``uniforms[i, v] < cross_over`` or v is ``fill_point[i]``."""
    n_members, n = population.shape
    trial = np.empty((n_members, n))
    outside = 0
    for i in range(n_members):
        r0, r1 = samples[i, 0], samples[i, 1]
        for v in range(n):
            if uniforms[i, v] < cross_over or v == fill_point[i]:
                value = population[0, v] + scale * (population[r0, v] - population[r1, v])
            else:
                value = population[i, v]
            trial[i, v] = value
            if value > 1.0 or value < 0.0:
                outside += 1
    return trial, outside


@njit
def accepted(population: np.ndarray, energies: np.ndarray, trial: np.ndarray, trial_energies: np.ndarray) -> None:
    """scipy's deferred update where every member is feasible, in place: each trial (P, N) with an energy at
    most its member's replaces it; then the best member (``np.argmin``'s: the first least, or the first nan)
    swaps places with the first."""
    n_members = population.shape[0]
    for i in range(n_members):
        if trial_energies[i] <= energies[i]:
            population[i, :] = trial[i, :]
            energies[i] = trial_energies[i]
    best = 0
    for i in range(n_members):
        if np.isnan(energies[i]):
            best = i
            break
        if energies[i] < energies[best]:
            best = i
    if best:
        energies[0], energies[best] = energies[best], energies[0]
        for v in range(population.shape[1]):
            population[0, v], population[best, v] = population[best, v], population[0, v]


class _Solver(DifferentialEvolutionSolver):
    """scipy's differential evolution (best1bin, deferred updating, no constraints) with a leaner generation:
    the samples drawn at once, the trials made, accepted and the best promoted by two compiled calls; the same
    draws in the same order, the same trials and population.  It also stops when the best has not improved by
    ``stall_m`` over ``stall_generations`` generations (where a callback would have stopped scipy's)."""

    def __init__(self, func, *args, stall_generations: int = 0, stall_m: float = 0.0, **kwargs) -> None:
        super().__init__(func, *args, **kwargs)
        self._objective = func
        self._stall = (stall_generations, stall_m)
        self._bests: list[float] = []  # the best energy after each generation

    def __next__(self):
        if np.all(np.isinf(self.population_energies)):  # (the first: scipy evaluates the population)
            x, fun = super().__next__()
            self._bests.append(float(self.population_energies[0]))
            return x, fun
        rng = self.random_number_generator
        if self.dither is not None:
            self.scale = rng.uniform(self.dither[0], self.dither[1])
        if self._nfev >= self.maxfun:
            raise StopIteration
        size = self.num_population_members
        rng_trials = self._drawn_trials(rng, size)
        trial, outside = mutated(self.population, *rng_trials, self.cross_over_probability)
        if outside:
            self._ensure_constraint(trial)
        count = int(min(size, self.maxfun - self._nfev))
        parameters = self._scale_parameters(trial[:count]).T
        if count == size:
            energies = np.asarray(self._objective(parameters), dtype=float)
        else:
            energies = np.full(size, np.inf)
            energies[:count] = self._objective(parameters)
        self._nfev += 1  # (scipy counts a vectorised call once)
        accepted(self.population, self.population_energies, trial, energies)
        self._bests.append(float(self.population_energies[0]))
        return self.x, self.population_energies[0]

    def _drawn_trials(self, rng: np.random.Generator, size: int) -> tuple:
        """The draws of one generation's mutation and crossover, in scipy's order, and the mutation's
        scale."""
        samples = generation_samples(rng, self._random_population_index, np.arange(size))
        fill_point = rng_integers(rng, self.parameter_count, size=size)
        uniforms = rng.uniform(size=(size, self.parameter_count))
        return samples, float(self.scale), np.asarray(fill_point, dtype=np.int64), uniforms

    def _mutate_many(self, candidates):  # (every member, deferred updating's)
        rng = self.random_number_generator
        return mutated(self.population, *self._drawn_trials(rng, len(candidates)), self.cross_over_probability)[0]

    def converged(self) -> bool:
        """The stall (the best not improved by ``stall_m`` over the last ``stall_generations`` generations), or
        scipy's test, the energies' standard deviation at most ``atol + tol * |mean|``; not computed where their
        range alone puts it above (it is at least range / sqrt(2 P))."""
        generations, stall_m = self._stall
        bests = self._bests
        if generations and len(bests) > generations and bests[-generations - 1] - bests[-1] < stall_m:
            return True
        energies = self.population_energies
        low, high = float(energies.min()), float(energies.max())
        if np.isfinite(low) and np.isfinite(high):
            bound = self.atol + self.tol * abs(float(energies.mean()))
            if (high - low) / np.sqrt(2.0 * energies.size) > 1.01 * bound:
                return False
        return super().converged()

    @property
    def convergence(self) -> float:
        return np.inf


def differential_evolution(
    trials: BackboneTrials, budget: int, seeds: list[np.ndarray], settings: SearchSettings, seed: int
) -> tuple[np.ndarray, float]:
    """Best variable vector and objective of a seeded, vectorised differential evolution within ``budget``
    trials, stopping when the best has not improved by 1e-6 m for ``STALL_GENERATIONS``."""
    bounds = np.array(trials.bounds)
    size = min(max(5, settings.popsize * bounds.shape[0]), max(5, budget))
    init = initial_population(bounds, size, seeds, seed)
    generations = max(budget // size - 1, 0)
    if generations == 0:
        values = trials.evaluate(init)[0]
        k = int(np.argmin(values))
        return init[k], float(values[k])
    with _Solver(
        lambda xt: trials.evaluate(xt.T)[0],
        bounds=[tuple(b) for b in bounds],
        init=init,
        maxiter=generations,
        rng=np.random.default_rng(seed),
        polish=False,
        vectorized=True,
        updating="deferred",
        tol=0.0,
        atol=1e-7,
        stall_generations=STALL_GENERATIONS,
        stall_m=1e-6,
    ) as solver:
        res = solver.solve()
    return np.asarray(res.x, dtype=float), float(res.fun)
