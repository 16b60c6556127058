"""Aggregate scores with seeded, reproducible intervals, the rliable way (Agarwal et al. 2021, NeurIPS).

A policy's scores form a matrix ``(runs, scenarios)``: one row per training seed (a single row
for a deterministic rule), one column per test scenario. Three aggregates over all cells are
reported side by side (:data:`STATISTICS`): the mean, the interquartile mean (IQM, which trims
the worst quarter: it hides rare disasters) and the worst-decile mean (CVaR 10 %, the mean of
the lowest tenth of the cells: it shows them). Each gets a 95 % percentile interval from the
stratified bootstrap of rliable's ``StratifiedBootstrap(task_bootstrap=True)``: every
replication resamples the scenarios with replacement and, within each drawn scenario, the runs,
so the interval covers both sources of variation. Paired differences compare two policies on
the same scenarios cell by cell (a rule's single row is broadcast over the agent's seeds); their
headline is the mean of the differences (the IQM of differences can have the opposite sign to
the difference of IQMs).

The resampling is done here, from a :class:`numpy.random.Generator` seeded by ``seed``: rliable
1.x draws its indices from numpy's global random state and ignores its ``random_state``
argument, so its ends moved from call to call. Identical calls give identical intervals, and a
policy's interval does not depend on which other policies share the call.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import scipy.stats

__all__ = ["Interval", "STATISTICS", "STATISTIC_LABELS", "BOOTSTRAP_REPS", "CONFIDENCE", "CVAR_FRACTION", "iqm", "cvar",
           "interval", "intervals", "aggregates", "paired_difference", "normalised_score", "normalised_interval"]

BOOTSTRAP_REPS = 2000
"""Bootstrap replications (rliable's default is 50,000; 2,000 keeps the report fast and moves the
interval ends by well under their width)."""

CONFIDENCE = 0.95
"""Coverage of the percentile intervals."""

CVAR_FRACTION = 0.10
"""Share of the cells averaged by the worst-decile mean (:func:`cvar`)."""

_MAX_CELLS_PER_CHUNK = 2_000_000
"""Resampled cells held at once (replications are drawn in chunks of at most this many cells)."""


@dataclass(frozen=True)
class Interval:
    """A point estimate with its 95 % bootstrap interval (same unit as the scores)."""

    estimate: float
    low: float
    high: float

    def text(self, fmt: str = ".1f") -> str:
        """``"12.3 [10.1, 14.2]"``."""
        return f"{self.estimate:{fmt}} [{self.low:{fmt}}, {self.high:{fmt}}]"

    @property
    def excludes_zero(self) -> bool:
        """True when the whole interval lies on one side of 0."""
        return self.low > 0 or self.high < 0


def _iqm_last_axis(x: np.ndarray) -> np.ndarray:
    return np.asarray(scipy.stats.trim_mean(x, proportiontocut=0.25, axis=-1))


def _cvar_last_axis(x: np.ndarray) -> np.ndarray:
    k = max(1, math.ceil(CVAR_FRACTION * x.shape[-1]))
    return np.sort(x, axis=-1)[..., :k].mean(axis=-1)


STATISTICS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "mean": lambda x: x.mean(axis=-1),
    "iqm": _iqm_last_axis,
    "cvar10": _cvar_last_axis,
}
"""Aggregates over the last axis (the cells of one replication): the mean, the IQM (25 %
trimmed mean) and the worst-decile mean (mean of the lowest ``ceil(CVAR_FRACTION * cells)``
cells, at least one)."""

STATISTIC_LABELS: dict[str, str] = {"mean": "mean", "iqm": "IQM", "cvar10": "worst-decile mean (CVaR 10 %)"}
"""How the report names each of :data:`STATISTICS`."""


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean (25 % trimmed mean) over every cell of ``scores``."""
    return float(STATISTICS["iqm"](np.asarray(scores, dtype=float).ravel()))


def cvar(scores: np.ndarray) -> float:
    """Worst-decile mean (CVaR 10 %) over every cell of ``scores``: the mean of the lowest
    ``ceil(0.1 * cells)`` cells (at least one)."""
    return float(STATISTICS["cvar10"](np.asarray(scores, dtype=float).ravel()))


def _as_matrix(name: str, scores: np.ndarray) -> np.ndarray:
    a = np.asarray(scores, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f"scores of {name!r} must be a non-empty (runs, scenarios) matrix, got shape {np.shape(scores)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"scores of {name!r} must be finite")
    return a


def _check(statistic: str, reps: int, seed: int) -> None:
    if statistic not in STATISTICS:
        raise ValueError(f"statistic must be one of {list(STATISTICS)}, got {statistic!r}")
    try:
        r, s = operator.index(reps), operator.index(seed)
    except TypeError:
        raise ValueError(f"reps and seed must be integers, got reps={reps!r}, seed={seed!r}") from None
    if r < 1:
        raise ValueError(f"reps must be >= 1, got {r}")
    if s < 0:
        raise ValueError(f"seed must be >= 0, got {s}")


def _bootstrap(a: np.ndarray, statistic: str, reps: int, seed: int) -> np.ndarray:
    """``reps`` replications of ``statistic`` on ``a`` (runs, scenarios) resampled the rliable way
    (scenarios with replacement, then runs within each drawn scenario), from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    n, m = a.shape
    stat = STATISTICS[statistic]
    chunk = max(1, _MAX_CELLS_PER_CHUNK // (n * m))
    out = np.empty(reps)
    for start in range(0, reps, chunk):
        k = min(chunk, reps - start)
        tasks = rng.integers(0, m, size=(k, 1, m))
        runs = rng.integers(0, n, size=(k, n, m))
        out[start:start + k] = stat(a[runs, tasks].reshape(k, n * m))
    return out


def interval(scores: np.ndarray, statistic: str = "mean", reps: int = BOOTSTRAP_REPS, seed: int = 0,
             name: str = "x") -> Interval:
    """``statistic`` (a key of :data:`STATISTICS`) over every cell of ``scores`` (runs,
    scenarios) with its 95 % stratified-bootstrap percentile interval; reproducible for a
    given ``seed`` (>= 0) and ``reps`` (>= 1)."""
    _check(statistic, reps, seed)
    a = _as_matrix(name, scores)
    boot = _bootstrap(a, statistic, int(reps), int(seed))
    tail = 100.0 * (1.0 - CONFIDENCE) / 2.0
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return Interval(float(STATISTICS[statistic](a.ravel())), float(low), float(high))


def intervals(scores: Mapping[str, np.ndarray], statistic: str = "mean", reps: int = BOOTSTRAP_REPS,
              seed: int = 0) -> dict[str, Interval]:
    """:func:`interval` for each policy's ``(runs, scenarios)`` scores (each from the same ``seed``)."""
    return {k: interval(v, statistic, reps, seed, name=k) for k, v in scores.items()}


def aggregates(scores: Mapping[str, np.ndarray], reps: int = BOOTSTRAP_REPS, seed: int = 0) -> dict[str, dict[str, Interval]]:
    """Per policy, every one of :data:`STATISTICS` with its interval: ``{policy: {"mean": ..., "iqm": ..., "cvar10": ...}}``."""
    return {k: {s: interval(v, s, reps, seed, name=k) for s in STATISTICS} for k, v in scores.items()}


def paired_difference(a: np.ndarray, b: np.ndarray, statistic: str = "mean", reps: int = BOOTSTRAP_REPS,
                      seed: int = 0) -> Interval:
    """``statistic`` (default the mean) of the cell-by-cell difference a - b on the same
    scenarios, with its interval.

    ``a`` and ``b`` are ``(runs, scenarios)``; a single-row matrix (a deterministic rule) is
    broadcast over the other's runs.

    Raises:
        ValueError: the scenario counts differ, or both have several runs of different counts.
    """
    a, b = _as_matrix("a", a), _as_matrix("b", b)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"paired scores need the same scenarios, got {a.shape[1]} and {b.shape[1]} columns")
    if a.shape[0] != b.shape[0] and 1 not in (a.shape[0], b.shape[0]):
        raise ValueError(f"paired scores need equal run counts or a single row, got {a.shape[0]} and {b.shape[0]}")
    return interval(a - b, statistic, reps, seed, name="a - b")


def normalised_score(score: float, rule: float, oracle: float) -> float:
    """``(score - rule) / (oracle - rule)``: 0 at the best rule chosen on validation seeds, 1 at
    the per-scenario ceiling (:func:`agents.scoring.hindsight_ceiling`; any one aggregate, e.g. the mean return, of the three on one task's
    test scenarios). NaN where the oracle does not score above the rule (the scale is undefined).

    Raises:
        ValueError: an argument is not a finite number.
    """
    vals = {"score": score, "rule": rule, "oracle": oracle}
    for k, v in vals.items():
        if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(float(v)):
            raise ValueError(f"normalised_score: {k} must be a finite number, got {v!r}")
    gap = float(oracle) - float(rule)
    return (float(score) - float(rule)) / gap if gap > 0 else math.nan


def normalised_interval(agent: np.ndarray, rule: np.ndarray, oracle: np.ndarray, reps: int = BOOTSTRAP_REPS,
                        seed: int = 0) -> Interval:
    """:func:`normalised_score` of the mean returns of ``agent``, ``rule`` and ``oracle``
    (each ``(runs, scenarios)`` on the same scenarios) with its interval: every replication
    draws one set of scenarios for all three (then runs within each), so the three stay paired.
    Replications where the oracle does not beat the rule are dropped; NaN ends if all are.

    Raises:
        ValueError: the scenario counts differ, or ``reps`` / ``seed`` are out of range.
    """
    _check("mean", reps, seed)
    mats = [_as_matrix(k, v) for k, v in (("agent", agent), ("rule", rule), ("oracle", oracle))]
    m = mats[0].shape[1]
    if any(a.shape[1] != m for a in mats):
        raise ValueError(f"normalised_interval needs the same scenarios, got {[a.shape[1] for a in mats]} columns")
    rng = np.random.default_rng(int(seed))
    chunk = max(1, _MAX_CELLS_PER_CHUNK // (max(a.shape[0] for a in mats) * m))
    boot = np.empty(int(reps))
    for start in range(0, int(reps), chunk):
        k = min(chunk, int(reps) - start)
        tasks = rng.integers(0, m, size=(k, 1, m))
        means = [a[rng.integers(0, a.shape[0], size=(k, a.shape[0], m)), tasks].mean(axis=(1, 2)) for a in mats]
        boot[start:start + k] = [normalised_score(*v) for v in zip(*means)]
    boot = boot[np.isfinite(boot)]
    tail = 100.0 * (1.0 - CONFIDENCE) / 2.0
    low, high = np.percentile(boot, [tail, 100.0 - tail]) if boot.size else (math.nan, math.nan)
    return Interval(normalised_score(*(float(a.mean()) for a in mats)), float(low), float(high))
