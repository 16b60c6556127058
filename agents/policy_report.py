"""The policy comparison's report: ``report.md``, ``results.json``, ``episodes.csv`` and the
figures (:mod:`agents.policy_figures`), from the episodes of :mod:`agents.episodes` and the
scores of :mod:`agents.scoring`.

Tables: the mean, IQM and worst-decile mean (CVaR 10 %) return of every policy with their
intervals, its rig, its paired mean difference to the strongest rule of its rig (chosen on
validation seeds) and its normalised score; per-metric means with their std over scenarios
(``n = 1`` where a case has one episode: a std of one value says nothing).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

import drill_env

from . import policy_figures as figures
from .episodes import METRICS, NAMED_CASES, EpisodeResult, PolicySpec, policy_kind, rig_of
from .scoring import CEILING_TEXT, RuleSelection, best_non_oracle, return_intervals, summarize, verdict_sentences
from .stats import STATISTICS

__all__ = ["write_report", "subset_interval_section", "interval_table", "ci_json", "episodes_json"]

_STAT_HEAD = {"mean": "mean return", "iqm": "IQM return", "cvar10": "CVaR 10 % return"}
"""Column heads of :data:`agents.stats.STATISTICS` in the tables."""


def _cell(m: Mapping[str, Any]) -> str:
    """``mean ± std`` of one metric's summary, ``mean (n = 1)`` for a single value, ``n/a`` for none."""
    if m["mean"] is None:
        return "n/a"
    if m.get("n") == 1:
        return f"{m['mean']:.3g} (n = 1)"
    return f"{m['mean']:.3g} ± {m['std']:.2g}"


def _md_table(summary: dict[str, dict[str, Any]], rigs: Mapping[str, str] | None = None) -> str:
    """Per-metric means of each policy (:func:`_cell`), with its rig where ``rigs`` (policy -> rig) is given."""
    rigs = rigs or {}
    head = "| policy | " + ("rig | " if rigs else "") + "episodes | failures | " + " | ".join(lab for _, lab, _ in METRICS) + " |"
    sep = "|" + "---|" * (3 + bool(rigs) + len(METRICS))
    rows = [f"| {pol} | " + (f"{rigs.get(pol, '')} | " if rigs else "") + f"{row['episodes']} | {row['failures']} | "
            + " | ".join(_cell(row[k]) for k, _, _ in METRICS) + " |" for pol, row in summary.items()]
    return "\n".join([head, sep, *rows])


def _best(summary: dict[str, dict[str, Any]], key: str, high: bool, kinds: Mapping[str, str] | None = None) -> str:
    """``"policy (value)"`` of the best mean ``key`` among the non-oracles (``kinds``), or ``"n/a"``."""
    p = best_non_oracle(summary, kinds or {}, key, high)
    return "n/a" if p is None else f"{p} ({summary[p][key]['mean']:.3g})"


def _iv_json(iv: Any) -> dict[str, float | None]:
    """An interval as a JSON-ready dict (NaN as None)."""
    return {k: (v if math.isfinite(v) else None) for k, v in vars(iv).items()}


def ci_json(ci: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`agents.scoring.return_intervals`'s dict, JSON-ready (intervals as dicts, NaN as None)."""
    return {"return_aggregates": {g: {s: vars(iv) for s, iv in a.items()} for g, a in ci["aggregates"].items()},
            "rig": ci["rig"], "kind": ci["kind"], "strongest_rule": ci["strongest_rule"], "oracle": ci["oracle"],
            "paired_vs_strongest": {g: vars(v) for g, v in ci["paired_vs_strongest"].items()},
            "paired_vs_rules": {g: {r: vars(v) for r, v in d.items()} for g, d in ci["paired_vs_rules"].items()},
            "normalised": {g: _iv_json(v) for g, v in ci["normalised"].items()}}


def interval_table(ci: Mapping[str, Any], extra: Mapping[str, Mapping[str, str]] | None = None) -> list[str]:
    """Markdown rows: policy, rig, each statistic with its interval, the paired mean difference
    to the rig's strongest rule, the normalised score, then the ``extra`` columns (head -> group -> cell)."""
    extra = extra or {}
    head = ["policy", "rig", *(f"{_STAT_HEAD[s]} [95 % CI]" for s in STATISTICS),
            "paired mean difference to the rig's strongest rule", "normalised score", *extra]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    strongest = set(ci["strongest_rule"].values())
    for g, agg in ci["aggregates"].items():
        d = ci["paired_vs_strongest"].get(g)
        norm = ci["normalised"].get(g)
        mark = " (strongest rule)" if g in strongest else " (ORACLE)" if ci["kind"][g] == "oracle" else ""
        cells = [f"{g}{mark}", ci["rig"][g], *(agg[s].text() for s in STATISTICS), d.text() if d else "",
                 "" if norm is None else ("n/a" if math.isnan(norm.estimate) else norm.text(".2f")),
                 *(col.get(g, "") for col in extra.values())]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _protocol_lines(ci: Mapping[str, Any], specs: Sequence[PolicySpec], selection: RuleSelection | None) -> list[str]:
    """The paragraph under the interval table: how the intervals, the strongest rules and the normalised score are made."""
    runs = {g: sum(1 for s in specs if (s.group or s.name) == g) for g in ci["aggregates"]}
    pooled = ", ".join(f"`{g}`: {n} runs" for g, n in runs.items() if n > 1) or "none"
    if selection is None:
        chosen = "No rule was chosen on validation seeds, so there is no strongest rule and no paired difference."
    else:
        first, n = selection.as_json()["first_seed"], len(selection.seeds)
        chosen = (f"The strongest rule of each rig is the rule with the highest mean return on {n} validation scenarios "
                  f"(seeds {first}-{first + n - 1}, agents/seeds.py), never on these test scenarios: "
                  + ", ".join(f"{rig}: `{g}`" for rig, g in selection.strongest.items()) + ".")
    return ["", "Intervals: seeded stratified bootstrap (rliable's scheme, agents/stats.py) over the scenarios and, "
            f"within them, over the runs of an agent. Pooled runs (training seeds): {pooled}; a rule is one run. "
            "CVaR 10 %: the mean of the worst tenth of the episodes. " + chosen + " Paired differences are per scenario, "
            "on the same scenarios and the same rig. Normalised score (mean return): 0 = the rig's strongest rule, "
            f"1 = {CEILING_TEXT}.", ""]


def _pooled_means(results: Sequence[EpisodeResult], specs: Sequence[PolicySpec], prefix: str,
                  summ: Mapping[str, Mapping[str, Any]], keys: Sequence[str]) -> dict[str, dict[str, str]]:
    """Per metric of ``keys``: group -> its mean over the episodes of ``prefix`` (a pooled agent: over all its runs)."""
    members: dict[str, set[str]] = {}
    for sp in specs:
        members.setdefault(sp.group or sp.name, set()).add(sp.name)
    out: dict[str, dict[str, str]] = {k: {} for k in keys}
    for g, names in members.items():
        eps = [r.metrics for r in results if r.policy in names and r.scenario.startswith(prefix)]
        for k in keys:
            v = float(np.mean([m[k] for m in eps])) if len(names) > 1 and eps else summ.get(g, {}).get(k, {}).get("mean")
            out[k][g] = "n/a" if v is None else f"{v:.3g}"
    return out


def subset_interval_section(results: Sequence[EpisodeResult], specs: Sequence[PolicySpec], sets: dict[str, str],
                            out: str | None = None, env_kwargs: Mapping[str, Any] | None = None,
                            selection: RuleSelection | None = None) -> tuple[list[str], dict[str, Any]]:
    """Markdown lines and JSON data of one score table per scenario set (``sets``: title ->
    scenario-name prefix, e.g. the out-of-distribution sets ``"ood_long_"``), by
    :func:`agents.scoring.return_intervals` on that set (strongest rules: ``selection``, made on
    validation seeds), plus each set's mean metrics (:func:`agents.scoring.summarize`). With
    ``out`` (a folder), also each set's Pareto figure (``pareto_<prefix without its trailing _>.png``),
    embedded after its table."""
    lines: list[str] = []
    data: dict[str, Any] = {}
    for title, prefix in sets.items():
        ci = return_intervals(results, specs, env_kwargs, selection, prefix)
        if not ci:
            continue
        summ = summarize(results, lambda sc, p=prefix: sc.startswith(p))
        data[prefix] = {**ci_json(ci), "summary": summ}
        n = len({r.scenario for r in results if r.scenario.startswith(prefix)})
        means = _pooled_means(results, specs, prefix, summ, ("rop_m_h", "stuck_fraction"))
        extra = {"mean ROP (m/h)": means["rop_m_h"], "mean stuck fraction": means["stuck_fraction"]}
        lines += [f"### {title} (`{prefix}*`, {n} scenarios)", "", *verdict_sentences(ci), "", *interval_table(ci, extra), ""]
        if out is not None:
            fig = os.path.basename(figures._pareto_figure(
                summ, os.path.join(out, f"pareto_{prefix.rstrip('_')}.png"),
                f"{title}: ROP against stick-slip and bounce (markers: means; bars: std over scenarios; faint dots: "
                "episodes)", [r for r in results if r.scenario.startswith(prefix)]))
            data[prefix]["figure"] = fig
            lines += ["Trade-offs on this set (as for the random scenarios; dashed: the non-dominated means):", "",
                      f"![{prefix}*: ROP against stick-slip and bounce]({fig})", ""]
    return lines, data


def _draw_figures(results: Sequence[EpisodeResult], out: str, n_random: int, random_summary: dict[str, Any],
                  named_summary: dict[str, Any], trajectories: Mapping[str, Mapping[str, drill_env.Trajectory]]) -> dict[str, str]:
    """The report's PNG figures in ``out``; returns key -> file name."""
    figs: dict[str, str] = {}
    if random_summary:
        rnd = [r for r in results if r.scenario.startswith("random_")]
        figs["random"] = os.path.basename(figures._bar_figure(random_summary, os.path.join(out, "policies_random.png"),
                                                              f"{n_random} seeded random scenarios (mean ± std)",
                                                              figures._mean_bit_speed_rpm(rnd)))
        figs["pareto"] = os.path.basename(figures._pareto_figure(
            random_summary, os.path.join(out, "pareto_random.png"),
            f"{n_random} seeded random scenarios: ROP against stick-slip and bounce "
            "(markers: means; bars: std over scenarios; faint dots: episodes)", rnd))
    for n in named_summary:
        figs[f"pareto_{n}"] = os.path.basename(figures._pareto_figure(
            named_summary[n], os.path.join(out, f"pareto_{n}.png"),
            f"case {n}: ROP against stick-slip and bounce (one episode per policy)", [r for r in results if r.scenario == n]))
    for case, trajs in trajectories.items():
        figs[f"traj_{case}"] = os.path.basename(figures._trajectory_figure(
            dict(trajs), os.path.join(out, f"trajectories_{case}.png"),
            f"{case}: speed, axial displacement, WOB and surface torque, one column per policy"))
    return figs


def _episodes_csv(results: Sequence[EpisodeResult]) -> str:
    """Every episode as CSV: policy, scenario, metrics, termination reason."""
    buf = io.StringIO()
    keys = [k for k, _, _ in METRICS] + ["mean_bit_speed_rad_s", "drilled_m"]
    w = csv.writer(buf)
    w.writerow(["policy", "scenario", *keys, "termination_reason"])
    for r in results:
        w.writerow([r.policy, r.scenario, *[r.metrics[k] for k in keys], r.termination_reason])
    return buf.getvalue()


def episodes_json(results: Sequence[EpisodeResult]) -> list[dict[str, Any]]:
    """Every episode as a JSON-ready dict (non-finite metrics as None)."""
    return [{"policy": r.policy, "scenario": r.scenario, "termination_reason": r.termination_reason,
             **{k: (v if math.isfinite(v) else None) for k, v in r.metrics.items()}} for r in results]


def _random_lines(random_summary: dict[str, Any], figs: Mapping[str, str], kinds: Mapping[str, str],
                  rigs: Mapping[str, str]) -> list[str]:
    """The section of the seeded random scenarios: metric table, bests (oracles excluded), figures."""
    return ["## Seeded random scenarios", "", _md_table(random_summary, rigs), "",
            f"Highest return (oracles excluded): **{_best(random_summary, 'return', True, kinds)}**; least time stuck: "
            f"{_best(random_summary, 'stuck_fraction', False, kinds)}; least bounce: "
            f"{_best(random_summary, 'bounce_area_m_s', False, kinds)}; fastest drilling: "
            f"{_best(random_summary, 'rop_m_h', True, kinds)}.",
            "", f"![policies on random scenarios]({figs['random']})", "",
            "Trade-offs: mean ROP against the mean fraction of time stuck (left) and the mean bounce area "
            "(right), one marker per policy, error bars the std over the scenarios (cut at each metric's physical "
            "range), faint dots the single episodes; the dashed line joins the policies no other policy beats on "
            "both means.", "", f"![ROP against stick-slip and bounce]({figs['pareto']})", ""]


def _named_lines(named_summary: dict[str, Any], figs: Mapping[str, str], rigs: Mapping[str, str]) -> list[str]:
    """One section per named case: options, metric table (``n = 1``), Pareto and trajectory figures."""
    lines: list[str] = []
    for n, summ in named_summary.items():
        lines += [f"## Case `{n}`", "", f"Options: `{NAMED_CASES.get(n, {})}`", "", _md_table(summ, rigs), "",
                  f"Trade-offs on `{n}` (one episode per policy; dashed: non-dominated):", "",
                  f"![{n}: ROP against stick-slip and bounce]({figs[f'pareto_{n}']})", ""]
        if f"traj_{n}" in figs:
            lines += [f"![{n}]({figs[f'traj_{n}']})", ""]
    return lines


def _policy_lines(specs: Sequence[PolicySpec], env_kwargs: Mapping[str, Any], notes: Sequence[str]) -> list[str]:
    """The list of policies (with their rig) and the notes."""
    lines = ["## Policies", ""]
    for s in specs:
        doc = getattr(s.policy, "description", "") or (type(s.policy).__doc__ or "").strip().split("\n")[0]
        lines.append(f"- `{s.name}` ({rig_of(s, dict(env_kwargs))} rig): {doc} Env keywords: `{s.env_kwargs or {}}`.")
    if notes:
        lines += ["", "## Notes", "", *[f"- {n}" for n in notes]]
    return lines


def write_report(results: Sequence[EpisodeResult], out: str, specs: Sequence[PolicySpec], env_kwargs: dict[str, Any],
                 seed: int, n_random: int, trajectories: dict[str, dict[str, drill_env.Trajectory]] | None = None,
                 notes: Sequence[str] = (), selection: RuleSelection | None = None) -> dict[str, Any]:
    """Write report.md, results.json, episodes.csv and PNG figures into ``out``; return the JSON dict.
    ``selection``: the strongest rule of each rig, chosen on validation seeds
    (:func:`agents.scoring.select_strongest_rules`); without it no paired verdict is made."""
    from drill_env.io import write_text_atomic

    os.makedirs(out, exist_ok=True)
    random_summary = summarize(results, lambda s: s.startswith("random_"))
    named = sorted({r.scenario for r in results if not r.scenario.startswith("random_")})
    named_summary = {n: summarize(results, lambda s, n=n: s == n) for n in named}
    figs = _draw_figures(results, out, n_random, random_summary, named_summary, trajectories or {})
    write_text_atomic(os.path.join(out, "episodes.csv"), _episodes_csv(results))
    kinds = {s.name: policy_kind(s) for s in specs}
    rigs = {s.name: rig_of(s, env_kwargs) for s in specs}
    data: dict[str, Any] = {
        "seed": seed, "n_random": n_random, "env_kwargs": env_kwargs,
        "policies": {s.name: {"env_kwargs": s.env_kwargs, "rig": rigs[s.name], "kind": kinds[s.name]} for s in specs},
        "named_cases": {n: NAMED_CASES.get(n, {}) for n in named}, "summary_random": random_summary,
        "summary_named": named_summary, "episodes": episodes_json(results), "figures": figs,
        "rule_selection": selection.as_json() if selection is not None else None,
    }
    lines = ["# Policy comparison on DrillString-v0", "",
             f"Every policy drives the same scenarios: {n_random} drawn from the env's scenario distribution with seed "
             f"{seed} (string length, Table 8 pipe, rock strength and friction, initial setpoints; start from rest), and "
             f"the named cases {', '.join(named) or 'none'}. Env keywords: `{env_kwargs}`. Metrics are the env's episode "
             "metrics (docs/env.md); `return` is the env's reward summed over the episode. Each row says the rig "
             "(top drive) it runs on; no comparison spans two rigs.", ""]
    ci = return_intervals(results, specs, env_kwargs, selection)
    if ci:
        data.update(ci_json(ci))
        lines += ["## Return with intervals", "", *verdict_sentences(ci), "", *interval_table(ci),
                  *_protocol_lines(ci, specs, selection)]
    if random_summary:
        lines += _random_lines(random_summary, figs, kinds, rigs)
    lines += _named_lines(named_summary, figs, rigs) + _policy_lines(specs, env_kwargs, notes)
    write_text_atomic(os.path.join(out, "results.json"), json.dumps(data, indent=1, allow_nan=False) + "\n")
    write_text_atomic(os.path.join(out, "report.md"), "\n".join(lines) + "\n")
    return data
