"""Baselines a reviewer asks for (issue 7, points 4 and 5), on the same scenarios as the agents.

* :func:`best_constant_oracle`: for each test scenario, the constant (table speed, WOB) that
  scores best **on that scenario** over a grid of the action box (an upper bound for constant
  policies; an *oracle*: it sees the scenario, no real driller can). Every grid point runs on
  the scenario's own reset seed and options, all of them in one native vector env
  (:class:`drill_env.envs.DrillStringVectorEnv`: one compiled call per step for every scenario
  and grid point); the oracle's episode is the best grid point's episode, so its metrics are
  exactly those :class:`agents.heuristics.ConstantSetpoints` gets on that scenario.
* :data:`TUNED_SETTINGS`: the classical controllers (:class:`agents.controllers.StickSlipMitigation`,
  :class:`agents.controllers.StartupRule`, the 1 Hz soft-torque rule
  :class:`agents.controllers.SoftTorque` on the stiff top drive) and the soft-speed constant
  setpoints at their best settings, found by :func:`tune` (grid search, best mean return) on
  **validation** seeds (:data:`TUNE_SEED` + i, agents/seeds.py; never test seeds). The
  result is a constant here so that the report does not search again; reproduce it (all
  controllers in one run; it prints where each optimum lies on its grid, :func:`edge_report`,
  and the block to paste) with::

      python -m agents.baselines tune

* :func:`ood_cases`: out-of-distribution scenarios, reported apart: longer strings
  (:data:`OOD_LENGTH_M`, beyond the training range 1000-7000 m) and harder rock
  (:data:`OOD_SPECIFIC_ENERGY_PA`, beyond 40-90 MPa), as seeded reset options.

Measured results: ``reports/policies/report.md`` (``python evaluate.py policies``) and the README's
policy table (one copy; not repeated here).
"""

from __future__ import annotations

import itertools
import math
import sys
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import drill_env  # noqa: F401  (registers DrillString-v0)
from drill_env.envs.config import EnvConfig

from .controllers import SoftTorque, StartupRule, StickSlipMitigation
from .episodes import EpisodeResult, rollout
from .heuristics import ConstantSetpoints
from .seeds import OOD_SEED, VALIDATION_SEED, seed_range

__all__ = [
    "BestConstantOracle", "TUNE_SEED", "TUNE_SCENARIOS", "TUNE_GRIDS", "TUNED_SETTINGS", "OOD_SEED", "OOD_SCENARIOS",
    "OOD_LENGTH_M",
    "OOD_SPECIFIC_ENERGY_PA", "PARAMETER_BOUNDS", "constant_grid", "run_blocks", "best_constant_oracle", "tune", "tuned_specs",
    "edge_report", "settings_source", "ood_cases",
]

TUNE_SEED = VALIDATION_SEED
"""First seed of the tuning scenarios: validation seeds (agents/seeds.py), disjoint from the
training, evaluation and test seeds."""
TUNE_SCENARIOS = 32
"""Validation scenarios per setting in :func:`tune` (the first of the 64 on which the leaderboard
chooses each rig's best rule)."""

OOD_SCENARIOS = 32
"""Seeded scenarios per out-of-distribution set (:func:`ood_cases`) in the policy report."""
OOD_LENGTH_M = (8000.0, 9000.0)
"""Length range of the long-string OOD scenarios, m (training: 1000-7000 m)."""
OOD_SPECIFIC_ENERGY_PA = (100e6, 150e6)
"""Rock specific-energy range of the hard-rock OOD scenarios, Pa (training: 40-90 MPa)."""

_PI = math.pi
_BOX_SPEED = EnvConfig().table_speed_range_rad_s
_BOX_WOB = EnvConfig().wob_range_n
TUNE_GRIDS: dict[str, dict[str, tuple[Any, ...]]] = {
    "stick_slip_mitigation": {
        "start_table_speed_rad_s": (4 * _PI / 3, 5 * _PI / 3, 2 * _PI),
        "start_wob_n": (17.5e3, 25e3, 32.5e3),
        "threshold": (5.0, 10.0, 20.0),
        "speed_step_rad_s": (0.2, 0.4, 0.8, 1.6),
        "wob_max_n": (17.5e3, 25e3, 32.5e3),
    },
    "startup_rule": {
        "spin_table_speed_rad_s": (_PI, 4 * _PI / 3, 5 * _PI / 3, 2 * _PI, 7 * _PI / 3),
        "spin_wob_n": (20e3, 30e3, 40e3, 50e3, 60e3),
        "drill_table_speed_rad_s": (2 * _PI, 7 * _PI / 3),
        "drill_wob_n": (25e3, 32.5e3, 40e3, 55e3),
    },
    "soft_torque": {
        "table_speed_rad_s": (5 * _PI / 3, 2 * _PI, 7 * _PI / 3),
        "wob_n": (55e3, 70e3),
        "gain_rad_s_per_kn_m": (0.5, 1.0, 1.5, 2.0),
        "filter_steps": (1.0, 2.0, 3.0, 5.0, 10.0),
    },
    "soft_speed": {
        "table_speed_rad_s": tuple(np.linspace(_PI / 3, 7 * _PI / 3, 5)),
        "wob_n": tuple(np.linspace(10e3, 70e3, 5)),
    },
}
"""The search grids of :func:`tune` (keywords of the controller; for ``soft_speed`` the
constant setpoints held with ``top_drive_mode="soft"``)."""

TUNED_SETTINGS: dict[str, dict[str, float]] = {
    "stick_slip_mitigation": {"start_table_speed_rad_s": 5 * _PI / 3, "start_wob_n": 25e3, "threshold": 10.0,
                              "speed_step_rad_s": 0.4, "wob_max_n": 25e3},
    "startup_rule": {"spin_table_speed_rad_s": 5 * _PI / 3, "spin_wob_n": 40e3, "drill_table_speed_rad_s": 7 * _PI / 3,
                     "drill_wob_n": 40e3},
    "soft_torque": {"table_speed_rad_s": 7 * _PI / 3, "wob_n": 70e3, "gain_rad_s_per_kn_m": 1.5, "filter_steps": 1.0},
    "soft_speed": {"table_speed_rad_s": 7 * _PI / 3, "wob_n": 70e3},
}
"""Best settings found by ``python -m agents.baselines tune`` (:func:`tune` on :data:`TUNE_GRIDS`,
default env keywords, paper-default physics, 180 s, dt 2.5 ms) on the first 32 validation
scenarios (:data:`TUNE_SEED`, :data:`TUNE_SCENARIOS`; Dec 17, main after 7f563f5; the search
before it used training seeds 0-7). Its output (mean returns on seeds 1500000..1500031; the
four kinds ran in two processes at once on the shared 2-core machine)::

    stick_slip_mitigation: best of 324 settings, mean return -35.6 on seeds 1500000..1500031 (108 s)
    startup_rule: best of 200 settings, mean return -11.1 on seeds 1500000..1500031 (105 s)
    soft_torque: best of 120 settings, mean return 151.5 on seeds 1500000..1500031 (65 s)
    soft_speed: best of 25 settings, mean return 177.9 on seeds 1500000..1500031 (8 s)

Where each optimum lies (:func:`edge_report`; tests/test_baselines.py checks that none is at an
edge): at a physical bound (:data:`PARAMETER_BOUNDS`), the top speed 70 rpm for the start-up
rule's drilling speed, soft-torque and soft-speed, the top WOB 70 kN for soft-torque and
soft-speed, the soft-torque filter of 1 interval (no memory); every other parameter inside its
grid. On 32 scenarios the grids had to be widened until no optimum sat at an edge: the start-up
rule's spin speed (to 7 pi/3), spin WOB (down to 20 kN) and drilling WOB (down to 25 kN); the
stick-slip rule four times (its start WOB and WOB cap down to 25 kN, its threshold up to 10, its
speed step up to 0.4 rad/s; the grid above is the last, centred on the optimum). That rule's optimum drifts towards constant setpoints: a
threshold on the surface-torque swing it seldom reaches, a low WOB cap; it stays the weakest
tuned rule. A leaderboard's sample budget of a ``*_tuned`` rule counts its final grid only
(agents/leaderboard.py); the widened searches before it cost the stick-slip rule 8.2x that
(2,652 settings in all against 324) and the start-up rule 1.5x (296 against 200)."""


def constant_grid(config: EnvConfig, n_speed: int = 5, n_wob: int = 5) -> list[tuple[float, float]]:
    """(table speed rad/s, WOB N) points evenly over the action box, speed-major."""
    s = np.linspace(*config.table_speed_range_rad_s, n_speed)
    w = np.linspace(*config.wob_range_n, n_wob)
    return [(float(a), float(b)) for a in s for b in w]


def run_blocks(policies: Sequence[Any], env_kwargs: Mapping[str, Any], seeds: Sequence[int],
               options: Sequence[Mapping[str, Any]] | None = None) -> tuple[np.ndarray, list[list[dict[str, float]]], list[list[str]]]:
    """Run each policy on each scenario in one native vector env (K policies x n scenarios).

    Scenario j is ``reset(seed=seeds[j], options=options[j])``, reset exactly as
    :func:`agents.evaluation.evaluate_policy` resets it (with ``options``: the named-case
    sequence, first all with ``options[0]``, then scenario j alone with ``options[j]``), so a
    block's episodes equal that policy's episodes there. Returns the returns (K, n), the
    metrics and the termination reasons ([K][n]).
    """
    k, n = len(policies), len(seeds)
    venv = gym.make_vec("DrillString-v0", num_envs=k * n, vectorization_mode="vector_entry_point", **dict(env_kwargs))
    try:
        seed_list = [int(seeds[j]) for _ in range(k) for j in range(n)]
        if options is None:
            obs, _ = venv.reset(seed=seed_list)
        else:
            obs, _ = venv.reset(seed=seed_list, options=dict(options[0]))
            for j in range(1, n):
                mask = np.zeros(k * n, dtype=bool)
                mask[j::n] = True
                obs, _ = venv.reset(options={**options[j], "reset_mask": mask})
        config = venv.unwrapped.config if hasattr(venv, "unwrapped") else venv.config
        for p in policies:
            p.reset(n, config)
        ret, out, reasons = rollout(
            venv, obs, lambda o: np.concatenate([p.act(o[b * n:(b + 1) * n]) for b, p in enumerate(policies)]))
    finally:
        venv.close()
    return (ret.reshape(k, n), [out[b * n:(b + 1) * n] for b in range(k)], [reasons[b * n:(b + 1) * n] for b in range(k)])


class BestConstantOracle:
    """Label and description of the best-constant oracle in reports (its episodes come from
    :func:`best_constant_oracle`, not from ``act``: it has to see the scenario)."""

    name = "best_constant_oracle"
    oracle = True
    learned = False

    def __init__(self, n_speed: int = 7, n_wob: int = 7, name: str = "best_constant_oracle") -> None:
        self.n_speed, self.n_wob, self.name = int(n_speed), int(n_wob), name
        self.description = (f"ORACLE (sees the scenario; an upper bound for constant policies, not a rule): per scenario the "
                            f"best of a {self.n_speed} x {self.n_wob} grid of constant setpoints over the action box "
                            "(7 x 7: 10-70 rpm by 10 rpm, 10-70 kN by 10 kN, which holds every paper operating point), "
                            "chosen by that scenario's own return.")

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        raise RuntimeError("best_constant_oracle chooses per scenario: use agents.baselines.best_constant_oracle")

    def act(self, obs: np.ndarray) -> np.ndarray:
        raise RuntimeError("best_constant_oracle chooses per scenario: use agents.baselines.best_constant_oracle")


def best_constant_oracle(env_kwargs: Mapping[str, Any], seed: int, n_random: int, named: Mapping[str, Mapping[str, Any]],
                         n_speed: int = 7, n_wob: int = 7, name: str = "best_constant_oracle"
                         ) -> tuple[list[EpisodeResult], dict[str, tuple[float, float]]]:
    """The oracle's episodes on the scenarios of :func:`agents.evaluation.evaluate_policy`
    (``n_random`` seeded from ``seed``, plus ``named``), and the chosen setpoints per scenario."""
    grid = constant_grid(EnvConfig.from_kwargs(**dict(env_kwargs)), n_speed, n_wob)
    pols = [ConstantSetpoints(s, w) for s, w in grid]
    batches: list[tuple[list[str], list[int], list[Mapping[str, Any]] | None]] = []
    if n_random > 0:
        batches.append(([f"random_{seed + i}" for i in range(n_random)], [seed + i for i in range(n_random)], None))
    if named:
        names = list(named)
        batches.append((names, [seed + i for i in range(len(names))], [named[k] for k in names]))
    results: list[EpisodeResult] = []
    chosen: dict[str, tuple[float, float]] = {}
    for labels, seeds, opts in batches:
        ret, metrics, reasons = run_blocks(pols, env_kwargs, seeds, opts)
        best = np.argmax(ret, axis=0)  # first maximum: ties go to the lower speed, then lower WOB
        for j, lab in enumerate(labels):
            b = int(best[j])
            results.append(EpisodeResult(name, lab, metrics[b][j], reasons[b][j]))
            chosen[lab] = grid[b]
    return results, chosen


def _make(kind: str, settings: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
    """(policy, env keywords) of one setting of a tuned controller."""
    if kind == "stick_slip_mitigation":
        return StickSlipMitigation(**settings), {}
    if kind == "startup_rule":
        return StartupRule(**settings), {}
    if kind == "soft_torque":
        return SoftTorque(**settings), {}
    if kind == "soft_speed":
        return ConstantSetpoints(settings["table_speed_rad_s"], settings["wob_n"]), {"top_drive_mode": "soft"}
    raise ValueError(f"unknown controller {kind!r}; known: {list(TUNE_GRIDS)}")


def tune(kind: str, grid: Mapping[str, Sequence[Any]] | None = None, env_kwargs: Mapping[str, Any] | None = None,
         seed: int = TUNE_SEED, n: int = TUNE_SCENARIOS) -> tuple[dict[str, float], float, list[tuple[dict[str, float], float]]]:
    """Grid search of one controller on validation scenarios ``seed + i`` (i < n): every setting
    of the grid (its Cartesian product) on the same scenarios in one vector env; the best by
    mean return (first in grid order on ties). Returns (best settings, its mean return, all).

    Raises:
        ValueError: a seed lies outside the validation seed set (agents/seeds.py).
    """
    seeds = seed_range("validation", seed, n)
    grid = TUNE_GRIDS[kind] if grid is None else grid
    keys = list(grid)
    settings = [dict(zip(keys, (float(x) for x in combo))) for combo in itertools.product(*(grid[k] for k in keys))]
    made = [_make(kind, s) for s in settings]
    kw = {**dict(env_kwargs or {}), **made[0][1]}
    ret, _, _ = run_blocks([p for p, _ in made], kw, seeds)
    means = ret.mean(axis=1)
    b = int(np.argmax(means))
    return settings[b], float(means[b]), [(s, float(m)) for s, m in zip(settings, means)]


PARAMETER_BOUNDS: dict[str, tuple[float, float]] = {
    "table_speed_rad_s": _BOX_SPEED, "start_table_speed_rad_s": _BOX_SPEED, "spin_table_speed_rad_s": _BOX_SPEED,
    "drill_table_speed_rad_s": _BOX_SPEED,
    "wob_n": _BOX_WOB, "start_wob_n": _BOX_WOB, "spin_wob_n": _BOX_WOB, "drill_wob_n": _BOX_WOB, "wob_max_n": _BOX_WOB,
    "threshold": (0.0, math.inf), "speed_step_rad_s": (0.0, math.inf),
    "gain_rad_s_per_kn_m": (0.0, math.inf), "filter_steps": (1.0, math.inf),
}
"""Physical bounds of each tuned parameter: speeds and WOBs the default action box (10-70 rpm,
10-70 kN), thresholds, steps and gains 0 (below it a rule reverses its sense), the
soft-torque filter 1 interval (no memory). A tuned optimum at a grid edge is acceptable only
where that edge is such a bound (:func:`edge_report`)."""


def _close(a: float, b: float) -> bool:
    return math.isfinite(b) and math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def edge_report(kind: str, best: Mapping[str, float], grid: Mapping[str, Sequence[Any]] | None = None) -> dict[str, str]:
    """Where each parameter of a tuned setting ``best`` lies on its grid (default
    :data:`TUNE_GRIDS` ``[kind]``): ``"interior"``, ``"bound"`` (at a grid edge that is a
    physical bound, :data:`PARAMETER_BOUNDS`: the grid cannot go further), ``"edge"`` (at a grid
    edge inside the physical bounds: widen the grid and tune again) or ``"fixed"`` (a
    one-value axis, not tuned)."""
    grid = TUNE_GRIDS[kind] if grid is None else grid
    out: dict[str, str] = {}
    for key, values in grid.items():
        vals = sorted(float(v) for v in values)
        v = float(best[key])
        lo, hi = PARAMETER_BOUNDS.get(key, (-math.inf, math.inf))
        if len(vals) < 2:
            out[key] = "fixed"
        elif _close(v, vals[0]):
            out[key] = "bound" if v <= lo or _close(v, lo) else "edge"
        elif _close(v, vals[-1]):
            out[key] = "bound" if v >= hi or _close(v, hi) else "edge"
        else:
            out[key] = "interior"
    return out


def tuned_specs(settings: Mapping[str, Mapping[str, float]] | None = None) -> list[Any]:
    """PolicySpecs ``<controller>_tuned`` of :data:`TUNED_SETTINGS` (those that were tuned)."""
    from .episodes import PolicySpec

    specs = []
    for kind, s in (TUNED_SETTINGS if settings is None else settings).items():
        pol, kw = _make(kind, s)
        desc = ", ".join(f"{k}={v:.4g}" for k, v in s.items())
        pol.name = f"{kind}_tuned"
        pol.description = (f"{kind} at its best setting on {TUNE_SCENARIOS} tuning scenarios (agents/baselines.py "
                           f"TUNED_SETTINGS, `python -m agents.baselines tune`): {desc}.")
        specs.append(PolicySpec(pol, kw))
    return specs


def ood_cases(n: int = OOD_SCENARIOS, seed: int = OOD_SEED) -> dict[str, dict[str, Any]]:
    """Out-of-distribution reset options: ``ood_long_<i>`` (length uniform in :data:`OOD_LENGTH_M`,
    the rest drawn as usual) and ``ood_hard_<i>`` (specific energy uniform in
    :data:`OOD_SPECIFIC_ENERGY_PA`, one rock: ``formation_changes=False``, since a change would
    draw a rock from the training range), i < n, drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    long = rng.uniform(*OOD_LENGTH_M, n)
    hard = rng.uniform(*OOD_SPECIFIC_ENERGY_PA, n)
    out: dict[str, dict[str, Any]] = {f"ood_long_{i}": {"length_m": float(v)} for i, v in enumerate(long)}
    out.update({f"ood_hard_{i}": {"specific_energy_pa": float(v), "formation_changes": False} for i, v in enumerate(hard)})
    return out


def _fmt(v: float) -> str:
    """A setting as Python source: multiples of pi/6 (speeds) as ``k * _PI / 6`` reduced, else repr."""
    k = v / (_PI / 6)
    if abs(v) > 0.5 and abs(k - round(k)) < 1e-9:
        n, d = int(round(k)), 6
        g = math.gcd(n, d)
        n, d = n // g, d // g
        return ("_PI" if n == 1 else f"{n} * _PI") + ("" if d == 1 else f" / {d}")
    return repr(v) if v != int(v) or abs(v) < 1e3 else f"{v / 1e3:g}e3"


def settings_source(found: Mapping[str, Mapping[str, float]]) -> str:
    """``TUNED_SETTINGS = {...}`` as Python source, to paste into this module."""
    lines = ["TUNED_SETTINGS: dict[str, dict[str, float]] = {"]
    for kind, s in found.items():
        items = [f'"{k}": {_fmt(float(v))}' for k, v in s.items()]
        line = f'    "{kind}": {{' + ", ".join(items) + "},"
        if len(line) <= 120:
            lines.append(line)
        else:  # one parameter a line
            lines += [f'    "{kind}": {{', *(f"        {it}," for it in items), "    },"]
    lines.append("}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m agents.baselines tune [KIND ...]``: run the search of every controller (or the
    ones named), print each best setting, its mean return and where it lies on its grid
    (:func:`edge_report`), and the ``TUNED_SETTINGS`` block to paste. Exit status 0; 3 if an
    optimum sits at a grid edge that is not a physical bound (widen that grid)."""
    import time

    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] != "tune" or any(a not in TUNE_GRIDS for a in args[1:]):
        print("usage: python -m agents.baselines tune [" + " ".join(TUNE_GRIDS) + "]", file=sys.stderr)
        return 2
    kinds = args[1:] or list(TUNE_GRIDS)
    found = {}
    open_edges = []
    t_all = time.perf_counter()
    for kind in kinds:
        t0 = time.perf_counter()
        best, score, allres = tune(kind)
        n_set = len(allres)
        print(f"{kind}: best of {n_set} settings, mean return {score:.1f} on seeds {TUNE_SEED}..{TUNE_SEED + TUNE_SCENARIOS - 1} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
        for key, where in edge_report(kind, best).items():
            print(f"    {key} = {best[key]:.6g}: {where}" + ("  <- AT A GRID EDGE: widen the grid" if where == "edge" else ""),
                  flush=True)
            if where == "edge":
                open_edges.append(f"{kind}.{key}")
        found[kind] = best
    print(f"total {time.perf_counter() - t_all:.0f} s")
    print(settings_source(found))
    if open_edges:
        print("optima at grid edges inside the physical bounds: " + ", ".join(open_edges), file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
