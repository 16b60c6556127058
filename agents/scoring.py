"""The evaluation protocol of the policy comparison: summaries, score matrices, the choice of
the strongest rule on validation seeds, and the intervals, paired differences and normalised
scores on the test scenarios.

* Every row of a comparison says its rig (:func:`agents.episodes.rig_of`); a learned policy is
  compared only with the strongest rule **of its own rig**, and a verdict never spans two rigs.
* The strongest rule of each rig is chosen by :func:`select_strongest_rules` on validation
  scenarios (:data:`agents.seeds.VALIDATION_SEED` + i), never on the test scenarios: it refuses
  results of any other seed set, and :func:`return_intervals` takes only its choice.
* Scores: the mean, the IQM and the worst-decile mean (CVaR 10 %) of the return, each with its
  seeded 95 % stratified-bootstrap interval (:mod:`agents.stats`); the paired mean difference
  to the rig's strongest rule on the same scenarios; the normalised score
  (:func:`agents.stats.normalised_score`: 0 = that rule, 1 = the rig's hindsight ceiling,
  :func:`hindsight_ceiling`: per scenario the best of its best-constant oracle and its rules).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .episodes import METRICS, EpisodeResult, PolicySpec, policy_kind, rig_of
from .seeds import check_seeds

__all__ = ["VALIDATION_SCENARIOS", "SELECTION_STATISTIC", "RuleSelection", "summarize", "return_matrix",
           "select_strongest_rules", "CEILING_TEXT", "hindsight_ceiling", "return_intervals", "verdict_sentences", "best_non_oracle"]

VALIDATION_SCENARIOS = 16
"""Validation scenarios (seeds :data:`agents.seeds.VALIDATION_SEED` + i) on which the strongest rule is chosen."""

SELECTION_STATISTIC = "mean"
"""Aggregate (a key of :data:`agents.stats.STATISTICS`) by which the strongest rule is chosen."""

_RANDOM = "random_"


def summarize(results: Sequence[EpisodeResult], scenarios: Callable[[str], bool] = lambda s: True) -> dict[str, dict[str, Any]]:
    """Per policy: mean, std and count ``n`` of the finite values of every metric over the
    selected scenarios, with the episode and failure counts."""
    by: dict[str, list[EpisodeResult]] = {}
    for r in results:
        if scenarios(r.scenario):
            by.setdefault(r.policy, []).append(r)
    out: dict[str, dict[str, Any]] = {}
    for pol, rs in by.items():
        row: dict[str, Any] = {"episodes": len(rs), "failures": sum(r.termination_reason not in ("time_limit", "") for r in rs)}
        for key, _, _ in METRICS:
            v = np.array([r.metrics[key] for r in rs], dtype=float)
            v = v[np.isfinite(v)]
            row[key] = {"mean": float(v.mean()) if v.size else None, "std": float(v.std()) if v.size else None, "n": int(v.size)}
        out[pol] = row
    return out


def return_matrix(results: Sequence[EpisodeResult], policy: str, prefix: str = _RANDOM) -> tuple[list[str], np.ndarray]:
    """The policy's episode returns on the scenarios named ``<prefix><i>`` (default: the seeded
    random scenarios), as a (1, scenarios) matrix in the order of i (one run: a rule, or one
    trained model)."""
    rs = sorted((r for r in results if r.policy == policy and r.scenario.startswith(prefix)),
                key=lambda r: int(r.scenario[len(prefix):]))
    return [r.scenario for r in rs], np.array([[r.metrics["return"] for r in rs]], dtype=float)


def _group_matrices(results: Sequence[EpisodeResult], specs: Sequence[PolicySpec], prefix: str) -> dict[str, np.ndarray]:
    """(runs, scenarios) return matrices per group (runs of one agent share a ``group``)."""
    groups: dict[str, list[PolicySpec]] = {}
    for s in specs:
        groups.setdefault(s.group or s.name, []).append(s)
    mats: dict[str, np.ndarray] = {}
    for g, members in groups.items():
        rows = [return_matrix(results, m.name, prefix) for m in members]
        rows = [(sc, r) for sc, r in rows if r.size]
        if rows:
            if any(sc != rows[0][0] for sc, _ in rows):
                raise ValueError(f"runs of {g!r} were evaluated on different scenarios")
            mats[g] = np.vstack([r for _, r in rows])
    return mats


def _group_attr(specs: Sequence[PolicySpec], env_kwargs: Mapping[str, Any], what: Callable[[PolicySpec], str]) -> dict[str, str]:
    """Per group, ``what(spec)`` (its rig or kind); the runs of one group must agree."""
    out: dict[str, str] = {}
    for s in specs:
        g, v = s.group or s.name, what(s)
        if out.setdefault(g, v) != v:
            raise ValueError(f"runs of {g!r} differ in rig or kind: {out[g]!r} and {v!r}")
    return out


@dataclass(frozen=True)
class RuleSelection:
    """The strongest rule of each rig, chosen on validation scenarios (:func:`select_strongest_rules`)."""

    strongest: dict[str, str]
    """rig -> name of its strongest rule."""
    scores: dict[str, float]
    """rule -> its :data:`SELECTION_STATISTIC` return on the validation scenarios."""
    seeds: list[int]
    """The validation seeds the choice was made on."""

    def as_json(self) -> dict[str, Any]:
        """A JSON-ready dict (``statistic``, ``seeds`` as first and count, ``scores``, ``strongest``)."""
        first = self.seeds[0] if self.seeds else None
        return {"statistic": SELECTION_STATISTIC, "first_seed": first, "n": len(self.seeds), "scores": self.scores,
                "strongest": self.strongest}


def select_strongest_rules(validation: Sequence[EpisodeResult], specs: Sequence[PolicySpec],
                           env_kwargs: Mapping[str, Any] | None = None) -> RuleSelection:
    """Per rig, the rule (neither learned nor an oracle) with the highest
    :data:`SELECTION_STATISTIC` return on the validation scenarios ``random_<seed>`` of
    ``validation`` (ties: the first in ``specs``).

    Raises:
        ValueError: a result is not a seeded scenario of the validation seed set
            (:data:`agents.seeds.SEED_SETS` ``["validation"]``), or the rules saw different scenarios.
    """
    from .stats import STATISTICS

    bad = [r.scenario for r in validation if not r.scenario.startswith(_RANDOM) or not r.scenario[len(_RANDOM):].isdigit()]
    if bad:
        raise ValueError(f"validation results must be seeded scenarios random_<seed>, got {bad[:3]}")
    seeds = sorted({int(r.scenario[len(_RANDOM):]) for r in validation})
    check_seeds("validation", seeds)
    env_kwargs = dict(env_kwargs or {})
    rules = [s for s in specs if policy_kind(s) == "rule"]
    mats = _group_matrices(validation, rules, _RANDOM)
    scores = {g: float(STATISTICS[SELECTION_STATISTIC](m.ravel())) for g, m in mats.items()}
    rigs = _group_attr(rules, env_kwargs, lambda s: rig_of(s, env_kwargs))
    strongest: dict[str, str] = {}
    for g, v in scores.items():
        if mats[g].shape[1] != len(seeds):
            raise ValueError(f"rule {g!r} ran on {mats[g].shape[1]} of the {len(seeds)} validation scenarios")
        r = rigs[g]
        if r not in strongest or v > scores[strongest[r]]:
            strongest[r] = g
    return RuleSelection(strongest, scores, seeds)


def _oracles(aggs: Mapping[str, Mapping[str, Any]], kinds: Mapping[str, str], rigs: Mapping[str, str]) -> dict[str, str]:
    """Per rig, its oracle (the one with the highest mean return where there are several)."""
    out: dict[str, str] = {}
    for g in aggs:
        if kinds[g] == "oracle" and (rigs[g] not in out or aggs[g]["mean"].estimate > aggs[out[rigs[g]]]["mean"].estimate):
            out[rigs[g]] = g
    return out


CEILING_TEXT = "the rig's hindsight ceiling: per scenario, the best of its best-constant oracle and its rules"
"""What the normalised score's 1 is (:func:`hindsight_ceiling`), as the reports and leaderboards say it."""


def hindsight_ceiling(mats: Mapping[str, np.ndarray], kinds: Mapping[str, str], rigs: Mapping[str, str],
                      rig: str) -> np.ndarray:
    """The normalised score's 1 on ``rig``: per scenario, the best mean return of the rig's
    oracles and rules, ``(1, scenarios)``.

    A hindsight choice among fixed policies, scenario by scenario: the best constant setpoints
    (the best-constant oracle) or the best of the rig's rules, whichever scores higher there.
    No driller can make it (it sees the scenario), and it is never below the rule chosen on
    validation seeds, so the scale ``ceiling - best rule`` is positive wherever the rules
    differ. With the best-constant oracle alone it was not: on the stiff rig the tuned
    soft-torque rule beats every constant on average (issue 16).

    Raises:
        ValueError: the rig has no oracle among ``mats``.
    """
    members = [g for g in mats if rigs[g] == rig and kinds[g] in ("oracle", "rule")]
    if not any(kinds[g] == "oracle" for g in members):
        raise ValueError(f"hindsight_ceiling: the {rig} rig has no oracle")
    return np.max(np.vstack([mats[g].mean(axis=0) for g in members]), axis=0, keepdims=True)


def return_intervals(results: Sequence[EpisodeResult], specs: Sequence[PolicySpec], env_kwargs: Mapping[str, Any] | None = None,
                     selection: RuleSelection | None = None, prefix: str = _RANDOM, seed: int = 0) -> dict[str, Any]:
    """The scores of the scenarios named ``<prefix><i>`` (default: the seeded random scenarios).

    Returns ``{}`` without such results, else a dict: ``aggregates`` (group -> statistic ->
    :class:`agents.stats.Interval`; groups are the specs' ``group``, pooled as rows, or names),
    ``rig`` and ``kind`` (group -> rig; "rule", "learned" or "oracle"), ``strongest_rule``
    (rig -> the rule ``selection`` chose on validation seeds, where it ran here),
    ``oracle`` (rig -> oracle), ``paired_vs_strongest`` (learned group -> paired mean
    difference to its rig's strongest rule), ``paired_vs_rules`` (learned group -> rule of its
    rig -> paired mean difference) and ``normalised`` (group -> normalised mean return on its
    rig with its interval, :func:`agents.stats.normalised_interval`: 0 = the strongest rule, 1 =
    :func:`hindsight_ceiling`; NaN without a scale).
    Without a ``selection`` there is no strongest rule: nothing is chosen on these results.
    """
    from .stats import aggregates, normalised_interval, paired_difference

    env_kwargs = dict(env_kwargs or {})
    mats = _group_matrices(results, specs, prefix)
    if not mats:
        return {}
    aggs = aggregates(mats, seed=seed)
    rigs = _group_attr(specs, env_kwargs, lambda s: rig_of(s, env_kwargs))
    kinds = _group_attr(specs, env_kwargs, policy_kind)
    chosen = selection.strongest if selection is not None else {}
    strongest = {r: g for r, g in chosen.items() if g in mats}
    for r, g in strongest.items():
        if kinds.get(g) != "rule" or rigs.get(g) != r:
            raise ValueError(f"the strongest rule of the {r} rig must be a rule on that rig, got {g!r}")
    oracles = _oracles(aggs, kinds, rigs)
    learned = [g for g in mats if kinds[g] == "learned"]
    vs_rules = {g: {r: paired_difference(mats[g], mats[r], seed=seed) for r in mats if kinds[r] == "rule" and rigs[r] == rigs[g]}
                for g in learned}
    paired = {g: vs_rules[g][strongest[rigs[g]]] for g in learned if rigs[g] in strongest}
    ceilings = {r: hindsight_ceiling(mats, kinds, rigs, r) for r in oracles}
    normalised = {g: normalised_interval(mats[g], mats[strongest[rigs[g]]], ceilings[rigs[g]], seed=seed)
                  for g in mats if rigs[g] in strongest and rigs[g] in oracles}
    return {"aggregates": aggs, "rig": {g: rigs[g] for g in mats}, "kind": {g: kinds[g] for g in mats},
            "strongest_rule": strongest, "oracle": oracles, "paired_vs_strongest": paired, "paired_vs_rules": vs_rules,
            "normalised": normalised}


def verdict_sentences(ci: Mapping[str, Any]) -> list[str]:
    """One sentence per rig with a learned policy: does the rig's best agent (by mean return)
    beat the strongest rule of that rig (chosen on validation seeds), by the paired mean difference."""
    if not ci:
        return []
    learned = [g for g, k in ci["kind"].items() if k == "learned"]
    if not learned:
        return ["No learned policy was evaluated."]
    out = []
    for rig in dict.fromkeys(ci["rig"][g] for g in learned):
        on_rig = [g for g in learned if ci["rig"][g] == rig]
        best = max(on_rig, key=lambda g: ci["aggregates"][g]["mean"].estimate)
        rule = ci["strongest_rule"].get(rig)
        if rule is None:
            out.append(f"On the {rig} rig no rule was chosen on validation seeds: `{best}` has no paired verdict.")
            continue
        d = ci["paired_vs_strongest"][best]
        verdict = ("beats" if d.low > 0 else "is beaten by" if d.high < 0 else "cannot be told apart from")
        out.append(f"On the {rig} rig, the best agent `{best}` (mean return {ci['aggregates'][best]['mean'].text()}) "
                   f"{verdict} the strongest rule of that rig, `{rule}` (chosen on validation seeds): paired mean "
                   f"difference {d.text()} (95 % stratified bootstrap interval over the same scenarios)."
                   + _against_rules(ci["paired_vs_rules"].get(best, {})))
    return out


def _against_rules(diffs: Mapping[str, Any]) -> str:
    """`` It beats ...; it is beaten by ...; it cannot be told apart from ...`` (paired mean
    differences to each rule of its rig; empty parts left out)."""
    parts = {"beats": [r for r, d in diffs.items() if d.low > 0], "is beaten by": [r for r, d in diffs.items() if d.high < 0],
             "cannot be told apart from": [r for r, d in diffs.items() if not d.excludes_zero]}
    said = [f"{k} {', '.join(f'`{r}`' for r in v)}" for k, v in parts.items() if v]
    return f" Against each rule of the rig it {'; it '.join(said)}." if said else ""


def best_non_oracle(summary: Mapping[str, Mapping[str, Any]], kinds: Mapping[str, str], key: str = "return",
                    high: bool = True) -> str | None:
    """The policy of ``summary`` with the best mean ``key`` among those that are not oracles
    (``kinds``: policy -> "rule", "learned" or "oracle"; unknown policies count as policies);
    None if none has a mean."""
    cands = [(row[key]["mean"], p) for p, row in summary.items()
             if kinds.get(p) != "oracle" and row[key]["mean"] is not None and math.isfinite(row[key]["mean"])]
    if not cands:
        return None
    return (max(cands) if high else min(cands))[1]

