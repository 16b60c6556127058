"""Compare policies on the same DrillString-v0 scenarios: metrics, report, figures.

Every policy drives the same scenarios, drawn from fixed seeds (``n_random`` scenarios from the
env's own distribution with ``reset(seed=seed)``) plus named cases fixed by reset options
(the paper's Table 2 and Table 3 and the 6000 m stick-slip case of Table 4). One batched
vector env steps all scenarios of a policy together; per-episode metrics are the env's
episode metrics at the episode's last step (``info``), so policies are judged by the same
code that defines the reward.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import drill_env  # noqa: F401  (registers DrillString-v0)
from drill_env.envs.config import PAPER_CASES
from drill_env.envs.wrappers import RecordTrajectory
from drill_env.io import write_text_atomic
from drill_env.params import RPM
from drill_env.plots import save_figure

from .base import Policy
from .heuristics import paper_pipe_choice

__all__ = ["EpisodeResult", "PolicySpec", "NAMED_CASES", "METRICS", "evaluate_policy", "compare", "write_report"]

NAMED_CASES: dict[str, dict[str, Any]] = {
    "table7_1000m": {**PAPER_CASES["table3"], "length_m": 1000.0, "wob_n": 10e3, "table_speed_rad_s": 4 * math.pi / 3},
    "table2_4000m": dict(PAPER_CASES["table2"]),
    "table4_6000m": {**PAPER_CASES["table2"], "length_m": 6000.0, "wob_n": 40e3, "table_speed_rad_s": math.pi},
}
NAMED_CASES["table7_1000m_paper_pipe"] = {**NAMED_CASES["table7_1000m"], "pipe": paper_pipe_choice("bounce")}
NAMED_CASES["table4_6000m_paper_pipe"] = {**NAMED_CASES["table4_6000m"], "pipe": paper_pipe_choice("stick_slip")}
"""Named scenarios (reset options; Table 1 rock, "5 b" pipe, start from rest): a short, a medium
and a long string, each starting at one of the paper's operating points: Table 7's 1000 m at
10 kN and 4 pi/3 rad/s (bounce study), Table 2's 4000 m at 40 kN and pi/3 rad/s, Table 4's
6000 m at 40 kN and pi rad/s (stick-slip studies); and the 1000 m and 6000 m cases again with
the pipe the paper recommends (``*_paper_pipe``: :func:`agents.heuristics.paper_pipe_choice`,
"5 1/2 a" against bounce, "6 5/8 a" against stick-slip). Policies choose the setpoints from
there on (within the env's rate limits), so a case fixes the string, the rock and the start."""

METRICS: tuple[tuple[str, str, bool], ...] = (
    ("return", "episode return", True),
    ("stuck_fraction", "fraction of time stuck", False),
    ("ssi", "stick-slip severity (SSI)", False),
    ("stick_slip_frequency_hz", "stick-slip frequency (Hz)", False),
    ("bounce_area_m_s", "bounce area (m s)", False),
    ("rop_m_h", "rate of penetration (m/h)", True),
    ("mse_mpa", "mechanical specific energy (MPa)", False),
)
"""(key, label, higher_is_better) of the metrics compared."""


@dataclass(frozen=True)
class PolicySpec:
    """A policy and the env keywords it runs with (e.g. ``top_drive_mode="pi"`` for soft-speed)."""

    policy: Policy
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    label: str | None = None
    group: str | None = None
    """Runs of one agent (e.g. training seeds) share a group; the intervals pool them as rows."""

    @property
    def name(self) -> str:
        return self.label or self.policy.name


@dataclass(frozen=True)
class EpisodeResult:
    """One policy on one scenario."""

    policy: str
    scenario: str
    metrics: dict[str, float]
    termination_reason: str


def _final_metrics(info: dict[str, Any], i: int, ret: float) -> dict[str, float]:
    mse = float(info["mse_pa"][i])
    return {
        "return": float(ret),
        "stuck_fraction": float(info["stuck_fraction"][i]),
        "ssi": float(info["ssi"][i]),
        "stick_slip_frequency_hz": float(info["stick_slip_frequency_hz"][i]),
        "bounce_area_m_s": float(info["bounce_area_m_s"][i]),
        "rop_m_h": float(info["rop_m_h"][i]),
        "mse_mpa": mse / 1e6 if math.isfinite(mse) else math.nan,
        "mean_bit_speed_rad_s": float(info["mean_bit_speed_rad_s"][i]),
        "drilled_m": float(info["drilled_m"][i]),
    }


def _run_batch(spec: PolicySpec, env_kwargs: dict[str, Any], reset: Callable[[gym.vector.VectorEnv], np.ndarray],
               n: int) -> tuple[list[dict[str, float]], list[str]]:
    """Run one episode in each of the ``n`` sub-envs; return metrics and termination reasons."""
    kw = {**env_kwargs, **spec.env_kwargs}
    venv = gym.make_vec("DrillString-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
    try:
        obs = reset(venv)
        spec.policy.reset(n, venv.unwrapped.config if hasattr(venv, "unwrapped") else venv.config)
        _, out, reasons = rollout(venv, obs, spec.policy.act)
        return out, reasons
    finally:
        venv.close()


def rollout(venv: Any, obs: np.ndarray, act: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, list[dict[str, float]], list[str]]:
    """Step a freshly reset vector env with ``act(obs) -> actions`` until every sub-env has ended
    one episode. Returns the episode returns (n,), the final metrics and termination reasons."""
    n = obs.shape[0]
    live = np.ones(n, dtype=bool)
    ret = np.zeros(n)
    out: list[dict[str, float]] = [{}] * n
    reasons = [""] * n
    while live.any():
        obs, reward, term, trunc, info = venv.step(act(obs))
        ret += np.where(live, reward, 0.0)
        done = live & (term | trunc)
        for i in np.flatnonzero(done):
            out[i] = _final_metrics(info, i, ret[i])
            reasons[i] = str(info["termination_reason"][i])
        live &= ~done
    return ret, out, reasons


def evaluate_policy(spec: PolicySpec, env_kwargs: dict[str, Any], seed: int, n_random: int,
                    named: dict[str, dict[str, Any]]) -> list[EpisodeResult]:
    """Episodes of one policy: ``n_random`` seeded scenarios plus the ``named`` cases."""
    results: list[EpisodeResult] = []
    if n_random > 0:
        metrics, reasons = _run_batch(spec, env_kwargs, lambda v: v.reset(seed=seed)[0], n_random)
        results += [EpisodeResult(spec.name, f"random_{seed + i}", m, r) for i, (m, r) in enumerate(zip(metrics, reasons))]
    if named:
        names = list(named)

        def reset_named(v: Any) -> np.ndarray:
            obs = np.zeros(v.observation_space.shape, dtype=np.float32)
            for i, name in enumerate(names):
                mask = np.zeros(len(names), dtype=bool)
                mask[i] = True
                o, _ = v.reset(seed=seed if i == 0 else None, options={**named[name], "reset_mask": mask})
                obs[i] = o[i]
            return obs

        metrics, reasons = _run_batch(spec, env_kwargs, reset_named, len(names))
        results += [EpisodeResult(spec.name, n, m, r) for n, m, r in zip(names, metrics, reasons)]
    return results


def record_case(spec: PolicySpec, env_kwargs: dict[str, Any], options: dict[str, Any], seed: int,
                sample_dt_s: float = 0.02) -> drill_env.Trajectory:
    """Full-resolution trajectory of one policy on one named case (for figures)."""
    env = RecordTrajectory(gym.make("DrillString-v0", **{**env_kwargs, **spec.env_kwargs}), sample_dt_s=sample_dt_s)
    try:
        obs, _ = env.reset(seed=seed, options=options)
        spec.policy.reset(1, env.unwrapped.config)
        done = False
        while not done:
            obs, _, term, trunc, _ = env.step(spec.policy.act(obs[None, :])[0])
            done = term or trunc
        return env.trajectory
    finally:
        env.close()


def compare(specs: Sequence[PolicySpec], env_kwargs: dict[str, Any] | None = None, seed: int = 0, n_random: int = 16,
            named: dict[str, dict[str, Any]] | None = None, progress: bool = False) -> list[EpisodeResult]:
    """Every policy on the same scenarios; returns all episode results."""
    env_kwargs = dict(env_kwargs or {})
    named = NAMED_CASES if named is None else named
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names must be unique, got {names}")
    it: Any = specs
    if progress:
        from tqdm import tqdm

        it = tqdm(specs, desc="policies", unit="policy")
    out: list[EpisodeResult] = []
    for spec in it:
        out += evaluate_policy(spec, env_kwargs, seed, n_random, named)
    return out


def summarize(results: Sequence[EpisodeResult], scenarios: Callable[[str], bool] = lambda s: True) -> dict[str, dict[str, Any]]:
    """Per policy: mean, std and count of every metric over the selected scenarios."""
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
            row[key] = {"mean": float(v.mean()) if v.size else None, "std": float(v.std()) if v.size else None}
        out[pol] = row
    return out


def return_matrix(results: Sequence[EpisodeResult], policy: str, prefix: str = "random_") -> tuple[list[str], np.ndarray]:
    """The policy's episode returns on the scenarios named ``<prefix><i>`` (default: the seeded
    random scenarios), as a (1, scenarios) matrix in the order of i (one run: a rule, or one
    trained model)."""
    rs = sorted((r for r in results if r.policy == policy and r.scenario.startswith(prefix)),
                key=lambda r: int(r.scenario[len(prefix):]))
    return [r.scenario for r in rs], np.array([[r.metrics["return"] for r in rs]], dtype=float)


def return_intervals(results: Sequence[EpisodeResult], specs: Sequence[PolicySpec], prefix: str = "random_") -> dict[str, Any]:
    """IQM return with its 95 % stratified bootstrap interval per policy (agents/stats.py) on the
    scenarios named ``<prefix><i>`` (default: the seeded random scenarios), the strongest rule
    (highest IQM among policies that are neither learned nor oracles, ``policy.oracle``), and
    each learned policy's paired difference to it. Specs that share a ``group`` (training seeds
    of one agent) are pooled as the rows of one (runs, scenarios) matrix."""
    from .stats import intervals, paired_difference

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
    if not mats:
        return {}
    iv = intervals(mats)
    learned_groups = {s.group or s.name for s in specs if getattr(s.policy, "learned", False)}
    oracle_groups = {s.group or s.name for s in specs if getattr(s.policy, "oracle", False)}
    rules = [g for g in iv if g not in learned_groups | oracle_groups]
    learned = [g for g in iv if g in learned_groups]
    best_rule = max(rules, key=lambda k: iv[k].estimate) if rules else None
    diffs = {k: paired_difference(mats[k], mats[best_rule]) for k in learned} if best_rule else {}
    return {"iqm": iv, "strongest_rule": best_rule, "paired_vs_strongest": diffs}


def subset_interval_section(results: Sequence[EpisodeResult], specs: Sequence[PolicySpec],
                            sets: dict[str, str], out: str | None = None) -> tuple[list[str], dict[str, Any]]:
    """Markdown lines and JSON data of one IQM / interval table per scenario set (``sets``:
    title -> scenario-name prefix, e.g. the out-of-distribution sets ``"ood_long_"``), by
    :func:`return_intervals` on that set, plus each set's mean metrics (:func:`summarize`).
    With ``out`` (a folder), also each set's Pareto figure (:func:`_pareto_figure`: ROP against
    stick-slip and bounce, ``pareto_<prefix without its trailing _>.png``), embedded after its table."""
    lines: list[str] = []
    data: dict[str, Any] = {}
    members: dict[str, set[str]] = {}  # pooled agent -> its runs
    for sp in specs:
        if sp.group:
            members.setdefault(sp.group, set()).add(sp.name)
    for title, prefix in sets.items():
        ci = return_intervals(results, specs, prefix)
        if not ci:
            continue
        summ = summarize(results, lambda sc, p=prefix: sc.startswith(p))
        data[prefix] = {"return_iqm": {k: vars(v) for k, v in ci["iqm"].items()}, "strongest_rule": ci["strongest_rule"],
                        "paired_vs_strongest": {k: vars(v) for k, v in ci["paired_vs_strongest"].items()}, "summary": summ}
        n = len({r.scenario for r in results if r.scenario.startswith(prefix)})
        lines += [f"### {title} (`{prefix}*`, {n} scenarios)", "", _verdict_sentence(ci), "",
                  "| policy | IQM return [95 % CI] | paired difference to the strongest rule | mean ROP (m/h) | mean stuck fraction |",
                  "|---|---|---|---|---|"]
        for k, v in ci["iqm"].items():
            d = ci["paired_vs_strongest"].get(k)
            mark = " (strongest rule)" if k == ci["strongest_rule"] else ""
            if k in members:  # a pooled agent: the mean over its runs' episodes on this set
                eps = [r.metrics for r in results if r.policy in members[k] and r.scenario.startswith(prefix)]
                rop = float(np.mean([m["rop_m_h"] for m in eps])) if eps else None
                stuck = float(np.mean([m["stuck_fraction"] for m in eps])) if eps else None
            else:
                row = summ.get(k, {})
                rop = row.get("rop_m_h", {}).get("mean")
                stuck = row.get("stuck_fraction", {}).get("mean")
            lines.append(f"| {k}{mark} | {v.text()} | {d.text() if d else ''} | "
                         f"{'n/a' if rop is None else f'{rop:.3g}'} | {'n/a' if stuck is None else f'{stuck:.3g}'} |")
        lines.append("")
        if out is not None:
            fig = os.path.basename(_pareto_figure(
                summ, os.path.join(out, f"pareto_{prefix.rstrip('_')}.png"),
                f"{title}: ROP against stick-slip and bounce (markers: means; bars: std over scenarios; faint dots: "
                "episodes)", [r for r in results if r.scenario.startswith(prefix)]))
            data[prefix]["figure"] = fig
            lines += ["Trade-offs on this set (as for the random scenarios; dashed: the non-dominated means):", "",
                      f"![{prefix}*: ROP against stick-slip and bounce]({fig})", ""]
    return lines, data


def _verdict_sentence(ci: dict[str, Any]) -> str:
    """One sentence: does the best agent beat the strongest rule, and by how much."""
    if not ci or not ci["paired_vs_strongest"]:
        return "No learned policy was evaluated." if ci else ""
    best = max(ci["paired_vs_strongest"], key=lambda k: ci["iqm"][k].estimate)
    d = ci["paired_vs_strongest"][best]
    rule = ci["strongest_rule"]
    if d.low > 0:
        verdict = f"beats the strongest rule `{rule}`"
    elif d.high < 0:
        verdict = f"is beaten by the strongest rule `{rule}`"
    else:
        verdict = f"cannot be told apart from the strongest rule `{rule}`"
    return (f"The best agent, `{best}` (IQM return {ci['iqm'][best].text()}), {verdict}: paired difference "
            f"{d.text()} (IQM over scenarios, 95 % stratified bootstrap interval).")


def _bar_figure(summary: dict[str, dict[str, Any]], path: str, title: str,
                bit_speed_rpm: dict[str, tuple[float, float]] | None = None) -> str:
    """One bar panel per metric of ``METRICS`` (mean, std error bar); the last panel is the mean
    bit speed in rpm (``bit_speed_rpm``: policy -> (mean, std)) where given."""
    pols = list(summary)
    fig = Figure(figsize=(12, 7), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 4).ravel()
    for ax, (key, label, better_high) in zip(axes, METRICS):
        means = [summary[p][key]["mean"] or 0.0 for p in pols]
        stds = [summary[p][key]["std"] or 0.0 for p in pols]
        ax.bar(range(len(pols)), means, yerr=stds, color="tab:blue" if better_high else "tab:red", alpha=0.75)
        ax.set_xticks(range(len(pols)), pols, rotation=60, ha="right", fontsize=7)
        ax.set_title(f"{label} ({'higher' if better_high else 'lower'} is better)", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    last = axes[-1]
    if bit_speed_rpm:
        means = [bit_speed_rpm.get(p, (0.0, 0.0))[0] for p in pols]
        stds = [bit_speed_rpm.get(p, (0.0, 0.0))[1] for p in pols]
        last.bar(range(len(pols)), means, yerr=stds, color="tab:gray", alpha=0.75)
        last.set_xticks(range(len(pols)), pols, rotation=60, ha="right", fontsize=7)
        last.set_title("mean bit speed (rpm)", fontsize=8)
        last.grid(axis="y", alpha=0.3)
    else:
        last.axis("off")
    fig.suptitle(title)
    return save_figure(fig, path)


def _trajectory_figure(trajs: dict[str, drill_env.Trajectory], path: str, title: str, max_columns: int = 6) -> str:
    """Small multiples: one column per policy (at most ``max_columns`` a block; more policies
    wrap into further blocks below), one shared scale per signal. Rows: bit and table
    speed (rpm), axial displacement x (mm) with the bounce line -s0, WOB setpoint and hook-load
    reading ``string_force_n`` (kN), surface torque (kN m)."""
    names = list(trajs)
    n = max(len(names), 1)
    ncol = min(n, max_columns)
    nblk = -(-n // ncol)
    fig = Figure(figsize=(max(6.0, 2.6 * ncol + 1.0), 8.5 * nblk), layout="constrained")
    FigureCanvasAgg(fig)
    grid = np.asarray(fig.subplots(4 * nblk, ncol, sharex=True, squeeze=False))
    for r in range(4):  # one y scale per signal, over all blocks
        row = grid[r::4].ravel()
        for ax in row[1:]:
            ax.sharey(row[0])
    for k in range(len(names), nblk * ncol):  # unused panels of the last block
        for ax in grid[4 * (nblk - 1):, k % ncol]:
            ax.axis("off")
    for j, name in enumerate(names):
        tr = trajs[name]
        b, c = divmod(j, ncol)
        col = grid[4 * b:4 * b + 4, c]
        a_speed, a_x, a_wob, a_tq = col
        a_speed.plot(tr.t_s, tr.bit_speed_rad_s * RAD_S_TO_RPM, lw=0.6, color="tab:blue", label="bit")
        a_speed.plot(tr.t_s, tr.table_speed_rad_s * RAD_S_TO_RPM, lw=0.9, color="k", ls="--", label="table")
        a_x.plot(tr.t_s, tr.x_m * 1e3, lw=0.5, color="tab:green", label="x")
        a_x.axhline(-tr.profile_amplitude_m * 1e3, color="tab:red", ls=":", lw=1, label="bounce line -s0")
        hook = getattr(tr, "string_force_n", None)
        if hook is not None:
            a_wob.plot(tr.t_s, np.asarray(hook) / 1e3, lw=0.5, color="tab:orange", alpha=0.8, label="hook-load reading")
        a_wob.plot(tr.t_s, tr.wob_setpoint_n / 1e3, lw=1.0, color="k", label="setpoint")
        a_tq.plot(tr.t_s, tr.surface_torque_n_m / 1e3, lw=0.6, color="tab:purple", label="surface torque")
        a_speed.set_title(name, fontsize=9)
        a_tq.set_xlabel("time (s)")
        a_tq.tick_params(labelbottom=True)
        for ax in col:
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
            if c > 0:
                ax.tick_params(labelleft=False)
    for b in range(nblk):
        for ax, lab in zip(grid[4 * b:4 * b + 4, 0], ("speed (rpm)", "x (mm)", "WOB (kN)", "surface torque (kN m)")):
            ax.set_ylabel(lab)
    if names:
        for ax in grid[:3, 0]:
            ax.legend(fontsize=6, loc="upper right", framealpha=0.7)
    fig.suptitle(title)
    return save_figure(fig, path)


RAD_S_TO_RPM = 1.0 / RPM
"""rad/s -> rpm (speed axes of the figures are in rpm)."""

PARETO_KEYS: tuple[str, ...] = ("rop_m_h", "stuck_fraction", "bounce_area_m_s")
"""Metrics of the Pareto figure: ROP (higher is better) against time stuck and bounce area (lower is better)."""


def pareto_points(summary: dict[str, dict[str, Any]]) -> dict[str, dict[str, tuple[float, float]]]:
    """Per policy and Pareto metric (``PARETO_KEYS``): (mean, std) over the summary's scenarios,
    the points and error bars of :func:`_pareto_figure`. Policies without a finite mean of every
    metric are left out."""
    out: dict[str, dict[str, tuple[float, float]]] = {}
    for pol, row in summary.items():
        vals = {k: row[k] for k in PARETO_KEYS}
        if any(v["mean"] is None for v in vals.values()):
            continue
        out[pol] = {k: (float(v["mean"]), float(v["std"] or 0.0)) for k, v in vals.items()}
    return out


def pareto_front(points: dict[str, dict[str, tuple[float, float]]], cost: str) -> list[str]:
    """Policies not dominated in (ROP high, ``cost`` low) by another policy's means, by ROP."""
    front = []
    for p, v in points.items():
        r, c = v["rop_m_h"][0], v[cost][0]
        if not any((w["rop_m_h"][0] >= r and w[cost][0] <= c) and (w["rop_m_h"][0] > r or w[cost][0] < c)
                   for q, w in points.items() if q != p):
            front.append(p)
    return sorted(front, key=lambda p: points[p]["rop_m_h"][0])


def _policy_colors(names: Sequence[str]) -> dict[str, Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10" if len(names) <= 10 else "tab20"]
    return {n: cmap(i % cmap.N) for i, n in enumerate(names)}


def _mean_bit_speed_rpm(results: Sequence[EpisodeResult]) -> dict[str, tuple[float, float]]:
    """Per policy: (mean, std) of the episodes' mean bit speed in rpm."""
    by: dict[str, list[float]] = {}
    for r in results:
        v = r.metrics.get("mean_bit_speed_rad_s", math.nan)
        if math.isfinite(v):
            by.setdefault(r.policy, []).append(v * RAD_S_TO_RPM)
    return {p: (float(np.mean(v)), float(np.std(v))) for p, v in by.items()}


def _label_offsets(xy: dict[str, tuple[float, float]], span: tuple[float, float] | None = None,
                   near: tuple[float, float] = (0.15, 0.035)) -> dict[str, tuple[float, float]]:
    """Label offsets (points) that stack the labels of markers closer than ``near`` (x, y:
    fractions of ``span``, the axes' ranges, by default the points' range; labels run to the
    right) below each other instead of over each other."""
    if not xy:
        return {}
    arr = np.array(list(xy.values()), dtype=float)
    rng = np.asarray(span, dtype=float) if span is not None else np.ptp(arr, axis=0)
    span = np.where(rng > 0, rng, 1.0)
    placed: list[tuple[np.ndarray, int]] = []
    out: dict[str, tuple[float, float]] = {}
    for name in sorted(xy, key=lambda k: (-xy[k][1], xy[k][0])):
        u = np.asarray(xy[name], dtype=float) / span
        k = sum(1 for q, _ in placed if np.all(np.abs(q - u) < np.asarray(near)))
        placed.append((u, k))
        out[name] = (6.0, 4.0 - 10.0 * k)
    return out


def _pareto_figure(summary: dict[str, dict[str, Any]], path: str, title: str,
                   results: Sequence[EpisodeResult] = ()) -> str:
    """ROP against fraction of time stuck and against bounce area: one labelled marker per policy
    at its means, error bars the std over scenarios, faint dots the single episodes of
    ``results`` (those of the summary's policies), a dashed line through the non-dominated ones."""
    pts = pareto_points(summary)
    colors = _policy_colors(list(pts))
    fig = Figure(figsize=(13, 6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2, sharey=True)
    costs = (("stuck_fraction", "fraction of time stuck (lower is better)"),
             ("bounce_area_m_s", "bounce area, m s (lower is better)"))
    for ax, (cost, label) in zip(axes, costs):
        for r in results:
            if r.policy in pts and math.isfinite(r.metrics[cost]) and math.isfinite(r.metrics["rop_m_h"]):
                ax.plot(r.metrics[cost], r.metrics["rop_m_h"], "o", ms=3, alpha=0.18, color=colors[r.policy], mew=0)
        for p, v in pts.items():
            (c, cs), (rop, rs) = v[cost], v["rop_m_h"]
            # std bars, cut at zero (neither metric can be negative)
            ax.errorbar(c, rop, xerr=[[min(cs, c)], [cs]], yerr=[[min(rs, rop)], [rs]], fmt="o", ms=7,
                        color=colors[p], mec="k", mew=0.6, elinewidth=0.8, capsize=2, alpha=0.9, zorder=3, label=p)
        front = pareto_front(pts, cost)
        if len(front) > 1:
            ax.plot([pts[p][cost][0] for p in front], [pts[p]["rop_m_h"][0] for p in front], "k--", lw=0.8,
                    alpha=0.6, zorder=2, label="non-dominated (means)")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
        ax.set_xlim(left=min(0.0, ax.get_xlim()[0]))
    for ax, (cost, _) in zip(axes, costs):
        span = (np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()))
        for p, (dx, dy) in _label_offsets({p: (v[cost][0], v["rop_m_h"][0]) for p, v in pts.items()}, span).items():
            ax.annotate(p, (pts[p][cost][0], pts[p]["rop_m_h"][0]), xytext=(dx, dy), textcoords="offset points",
                        fontsize=7, zorder=4, arrowprops={"arrowstyle": "-", "lw": 0.4, "alpha": 0.5} if dy != 4 else None)
    axes[0].set_ylabel("rate of penetration, m/h (higher is better)")
    axes[1].legend(fontsize=7, loc="best", framealpha=0.8)
    fig.suptitle(title)
    return save_figure(fig, path)


def _md_table(summary: dict[str, dict[str, Any]]) -> str:
    head = "| policy | episodes | failures | " + " | ".join(label for _, label, _ in METRICS) + " |"
    sep = "|" + "---|" * (3 + len(METRICS))
    rows = []
    for pol, row in summary.items():
        cells = []
        for key, _, _ in METRICS:
            m = row[key]
            cells.append("n/a" if m["mean"] is None else f"{m['mean']:.3g} ± {m['std']:.2g}")
        rows.append(f"| {pol} | {row['episodes']} | {row['failures']} | " + " | ".join(cells) + " |")
    return "\n".join([head, sep, *rows])


def _best(summary: dict[str, dict[str, Any]], key: str, high: bool) -> str:
    cands = [(row[key]["mean"], p) for p, row in summary.items() if row[key]["mean"] is not None]
    if not cands:
        return "n/a"
    v, p = max(cands) if high else min(cands)
    return f"{p} ({v:.3g})"


def write_report(results: Sequence[EpisodeResult], out: str, specs: Sequence[PolicySpec], env_kwargs: dict[str, Any],
                 seed: int, n_random: int, trajectories: dict[str, dict[str, drill_env.Trajectory]] | None = None,
                 notes: Sequence[str] = ()) -> dict[str, Any]:
    """Write report.md, results.json, episodes.csv and PNG figures into ``out``; return the JSON dict."""
    import json

    os.makedirs(out, exist_ok=True)
    random_summary = summarize(results, lambda s: s.startswith("random_"))
    named = sorted({r.scenario for r in results if not r.scenario.startswith("random_")})
    named_summary = {n: summarize(results, lambda s, n=n: s == n) for n in named}
    figs: dict[str, str] = {}
    if random_summary:
        rnd = [r for r in results if r.scenario.startswith("random_")]
        figs["random"] = os.path.basename(_bar_figure(random_summary, os.path.join(out, "policies_random.png"),
                                                      f"{n_random} seeded random scenarios (mean ± std)",
                                                      _mean_bit_speed_rpm(rnd)))
        figs["pareto"] = os.path.basename(_pareto_figure(
            random_summary, os.path.join(out, "pareto_random.png"),
            f"{n_random} seeded random scenarios: ROP against stick-slip and bounce "
            "(markers: means; bars: std over scenarios; faint dots: episodes)", rnd))
    for n in named:
        case_res = [r for r in results if r.scenario == n]
        figs[f"pareto_{n}"] = os.path.basename(_pareto_figure(
            named_summary[n], os.path.join(out, f"pareto_{n}.png"),
            f"case {n}: ROP against stick-slip and bounce (one episode per policy)", case_res))
    for case, trajs in (trajectories or {}).items():
        figs[f"traj_{case}"] = os.path.basename(_trajectory_figure(trajs, os.path.join(out, f"trajectories_{case}.png"),
                                                                   f"{case}: speed, axial displacement, WOB and surface "
                                                                   "torque, one column per policy"))
    # CSV of every episode
    buf = io.StringIO()
    keys = [k for k, _, _ in METRICS] + ["mean_bit_speed_rad_s", "drilled_m"]
    w = csv.writer(buf)
    w.writerow(["policy", "scenario", *keys, "termination_reason"])
    for r in results:
        w.writerow([r.policy, r.scenario, *[r.metrics[k] for k in keys], r.termination_reason])
    write_text_atomic(os.path.join(out, "episodes.csv"), buf.getvalue())
    data = {
        "seed": seed,
        "n_random": n_random,
        "env_kwargs": env_kwargs,
        "policies": {s.name: {"env_kwargs": s.env_kwargs} for s in specs},
        "named_cases": {n: NAMED_CASES.get(n, {}) for n in named},
        "summary_random": random_summary,
        "summary_named": named_summary,
        "episodes": [{"policy": r.policy, "scenario": r.scenario, "termination_reason": r.termination_reason,
                      **{k: (v if math.isfinite(v) else None) for k, v in r.metrics.items()}} for r in results],
        "figures": figs,
    }
    write_text_atomic(os.path.join(out, "results.json"), json.dumps(data, indent=1, allow_nan=False) + "\n")
    lines = [
        "# Policy comparison on DrillString-v0",
        "",
        f"Every policy drives the same scenarios: {n_random} drawn from the env's scenario distribution with seed "
        f"{seed} (string length, Table 8 pipe, rock strength and friction, initial setpoints; start from rest), and the "
        f"named cases {', '.join(named) or 'none'}. Env keywords: `{env_kwargs}`. Metrics are the env's episode metrics "
        "(docs/env.md); `return` is the env's reward summed over the episode.",
        "",
    ]
    ci = return_intervals(results, specs)
    if ci:
        data["return_iqm"] = {k: vars(v) for k, v in ci["iqm"].items()}
        data["strongest_rule"] = ci["strongest_rule"]
        data["paired_vs_strongest"] = {k: vars(v) for k, v in ci["paired_vs_strongest"].items()}
        write_text_atomic(os.path.join(out, "results.json"), json.dumps(data, indent=1, allow_nan=False) + "\n")
        lines += ["## Return with intervals", "", _verdict_sentence(ci), "",
                  "| policy | IQM return [95 % CI] | paired difference to the strongest rule |", "|---|---|---|"]
        for k, v in ci["iqm"].items():
            d = ci["paired_vs_strongest"].get(k)
            mark = " (strongest rule)" if k == ci["strongest_rule"] else ""
            lines.append(f"| {k}{mark} | {v.text()} | {d.text() if d else ''} |")
        runs = {g: sum(1 for s in specs if (s.group or s.name) == g) for g in ci["iqm"]}
        pooled = ", ".join(f"`{g}`: {n} runs" for g, n in runs.items() if n > 1) or "none"
        lines += ["", "Intervals: rliable's stratified bootstrap with task resampling over the seeded scenarios and, "
                  f"within them, over the runs of an agent (agents/stats.py). Pooled runs (training seeds): {pooled}; "
                  "a rule is one run.", ""]
    if random_summary:
        lines += ["## Seeded random scenarios", "", _md_table(random_summary), "",
                  f"Highest return: **{_best(random_summary, 'return', True)}**; least time stuck: "
                  f"{_best(random_summary, 'stuck_fraction', False)}; least bounce: "
                  f"{_best(random_summary, 'bounce_area_m_s', False)}; fastest drilling: {_best(random_summary, 'rop_m_h', True)}.",
                  "", f"![policies on random scenarios]({figs['random']})", "",
                  "Trade-offs: mean ROP against the mean fraction of time stuck (left) and the mean bounce area "
                  "(right), one marker per policy, error bars the std over the scenarios, faint dots the single "
                  "episodes; the dashed line joins the policies no other policy beats on both means.", "",
                  f"![ROP against stick-slip and bounce]({figs['pareto']})", ""]
    for n in named:
        lines += [f"## Case `{n}`", "", f"Options: `{NAMED_CASES.get(n, {})}`", "", _md_table(named_summary[n]), ""]
        lines += [f"Trade-offs on `{n}` (one episode per policy; dashed: non-dominated):", "",
                  f"![{n}: ROP against stick-slip and bounce]({figs[f'pareto_{n}']})", ""]
        if f"traj_{n}" in figs:
            lines += [f"![{n}]({figs[f'traj_{n}']})", ""]
    lines += ["## Policies", ""]
    for s in specs:
        doc = getattr(s.policy, "description", "") or (type(s.policy).__doc__ or "").strip().split("\n")[0]
        lines.append(f"- `{s.name}`: {doc} Env keywords: `{s.env_kwargs or {}}`.")
    if notes:
        lines += ["", "## Notes", "", *[f"- {n}" for n in notes]]
    write_text_atomic(os.path.join(out, "report.md"), "\n".join(lines) + "\n")
    return data
