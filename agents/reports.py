"""drill_env reports: ``evaluate.py paper`` and ``evaluate.py policies`` (subcommands; each takes its own flags).

* ``paper``: the paper reproduction. Runs every study of Sections 4-6 of the source paper
  (Tables 2-7, the Table 8 pipes, the WOB sweep) and writes ``report.md``, ``results.json``
  and PNG figures to ``--out`` (default ``reports/paper``). The studies and the claim
  verdicts are in :mod:`drill_env.paper`, the figures in :mod:`drill_env.plots`.
  Deterministic. Flags: ``--quick``, ``--dt``, ``--out``, ``--no-progress``.

* ``policies``: every policy on the same seeded DrillString-v0 scenarios: the paper's
  heuristics (higher RPM, higher WOB, both), the stick-slip mitigation and start-up rules, the
  1 Hz soft-torque rule (:class:`agents.controllers.SoftTorque`), soft-speed
  (PI) top-drive control at the nominal setpoints, the tuned controllers (``*_tuned``) and the
  best-constant oracle (:mod:`agents.baselines`), and each SB3 run given with ``--model``
  (a train.py / RL Zoo run folder, ``logs/<algo>/DrillString-v0_<k>``). Writes ``report.md``,
  ``results.json``, ``episodes.csv`` and PNG figures to ``--out`` (default ``reports/policies``).
  Flags: ``--model``, ``--best``, ``--episodes``, ``--env-kwargs``, ``--seed``, ``--quick``,
  ``--out``, ``--no-progress``. See :mod:`agents.evaluation`. Out-of-distribution scenarios
  (longer strings, harder rock: :func:`agents.baselines.ood_cases`) get their own section.

* ``leaderboard``: one named task's leaderboard (:mod:`agents.leaderboard`): every rule and
  each ``--model`` on the task's test seeds, the best rule of each rig chosen on validation
  seeds; writes ``--out FILE`` (JSON) and the Markdown table beside it. Flags: ``--task``,
  ``--episodes`` (default 256), ``--model``, ``--best``, ``--seed``, ``--validation-episodes``,
  ``--bootstrap-seed``, ``--quick``, ``--no-progress``.

The old spellings ``--paper`` / ``--policies`` still select the mode. Run without a mode, it
prints the modes and exits with status 2 (it does not guess a mode).

Examples::

    python evaluate.py paper --out reports/paper
    python evaluate.py paper --quick --out /tmp/paper_quick   # short runs for CI; not the report's numbers
    python evaluate.py policies --model logs/ppo/DrillString-v0_1 --episodes 16 --out reports/policies
    python evaluate.py leaderboard --task DrillString-v0 --model models/ppo/DrillString-v0_1 --out reports/leaderboard/DrillString-v0.json

Every output is written to a temp file in the output folder and renamed into place.

SECURITY: a model folder holds pickles (``*.zip``, ``vecnormalize.pkl``), which run code when
loaded: evaluate only run folders you trust. A ``SHA256SUMS`` file in the folder (train.py
writes one) is checked before anything is unpickled.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

from .threads import configure_threads, set_torch_threads

configure_threads()  # before torch or numba's OpenMP runtime starts (agents.threads)

from drill_env import paper  # noqa: E402
from drill_env.io import write_text_atomic  # noqa: E402
from drill_env.simulator import DEFAULT_DT_S, SimulationError  # noqa: E402

from .seeds import TEST_SEED, VALIDATION_SEED  # noqa: E402

__all__ = ["build_parser", "main", "parse_env_kwargs", "run_paper", "run_policies"]

MODES = ("paper", "policies", "leaderboard")


def _step(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not math.isfinite(v) or not 1e-5 <= v <= 0.01:
        raise argparse.ArgumentTypeError(f"must be in [1e-05, 0.01] s, got {text!r}")
    return v


def _nonneg(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {v}")
    return v


def parse_env_kwargs(items: Sequence[str] | None, flag: str = "--env-kwargs") -> dict[str, Any]:
    """``key:value`` pairs (values: Python/YAML literals) -> dict; ``ValueError`` naming ``flag`` otherwise."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition(":")
        if not sep or not key.strip():
            raise ValueError(f"{flag}: expected key:value, got {item!r}")
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            try:
                value = yaml.safe_load(raw)
            except yaml.YAMLError:
                raise ValueError(f"{flag}: cannot read the value of {item!r}") from None
        out[key.strip()] = value
    return out


MODELS_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "models")
"""The shipped, trained models (Zoo run folders ``models/<algo>/<env>_<k>``, with SHA256SUMS)."""


def shipped_models() -> list[str]:
    """Run folders under :data:`MODELS_DIR`, sorted (empty if there are none)."""
    if not os.path.isdir(MODELS_DIR):
        return []
    return sorted(os.path.join(MODELS_DIR, a, r) for a in os.listdir(MODELS_DIR) if os.path.isdir(os.path.join(MODELS_DIR, a))
                  for r in os.listdir(os.path.join(MODELS_DIR, a)) if os.path.isdir(os.path.join(MODELS_DIR, a, r)))


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser: one subcommand per mode, each with its own flags."""
    ap = argparse.ArgumentParser(
        prog="evaluate.py",
        description="drill_env reports. paper: reproduce the paper's studies and judge each of its claims; "
                    "policies: compare policies on the same seeded scenarios.",
    )
    sub = ap.add_subparsers(dest="mode", metavar="{paper,policies,leaderboard}")
    p = sub.add_parser("paper", help="paper reproduction: report.md, results.json, PNG figures")
    p.add_argument("--out", default=None, help="output folder (created if missing; default reports/paper)")
    p.add_argument("--quick", action="store_true", help="short runs and 3-point sweeps for tests/CI; NOT the report's numbers")
    p.add_argument("--dt", type=_step, default=DEFAULT_DT_S,
                   help=f"fixed integration step, s, in [1e-5, 0.01] (default {DEFAULT_DT_S:g}, the model's)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    q = sub.add_parser("policies", help="policy comparison on the same seeded env scenarios")
    q.add_argument("--model", action="append", default=[], metavar="RUN_DIR",
                   help="a train.py / RL Zoo run folder to include (repeatable); only load folders you trust")
    q.add_argument("--no-shipped", action="store_true",
                   help="without --model, compare the rules only (default: also the shipped models under models/)")
    q.add_argument("--best", action="store_true", help="use each run's best_model.zip instead of its final model")
    q.add_argument("--episodes", type=_nonneg, default=16,
                   help="seeded random scenarios per policy, besides the named paper cases (default 16)")
    q.add_argument("--env-kwargs", nargs="+", default=None, metavar="KEY:VALUE",
                   help="env keywords, e.g. episode_s:120 observation_mode:'downhole'")
    q.add_argument("--seed", type=int, default=TEST_SEED,
                   help=f"first seed of the test scenarios (default {TEST_SEED}, disjoint from training seeds: agents/seeds.py)")
    q.add_argument("--out", default=None, help="output folder (created if missing; default reports/policies)")
    q.add_argument("--quick", action="store_true", help="short episodes, no named cases, for tests/CI")
    q.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _leaderboard_parser(sub)
    return ap


def _leaderboard_parser(sub: Any) -> None:
    """The ``leaderboard`` subcommand's flags (:mod:`agents.leaderboard`)."""
    from drill_env.envs.tasks import TASK_IDS

    from .leaderboard import DEFAULT_EPISODES, VALIDATION_EPISODES

    lb = sub.add_parser("leaderboard", help="one task's leaderboard: every rule and the given agents on its test seeds "
                                            "(FILE as JSON and a Markdown table beside it)")
    lb.add_argument("--task", required=True, choices=TASK_IDS, metavar="ID", help=f"a named task: {', '.join(TASK_IDS)}")
    lb.add_argument("--episodes", type=_positive, default=DEFAULT_EPISODES,
                    help=f"test scenarios per policy (default {DEFAULT_EPISODES}, the protocol's minimum)")
    lb.add_argument("--model", action="extend", nargs="+", default=[], metavar="RUN_DIR",
                    help="train.py / RL Zoo run folders (repeatable); runs of one algorithm and observation are pooled; "
                         "only load folders you trust")
    lb.add_argument("--best", action="store_true", help="use each run's best_model.zip instead of its final model")
    lb.add_argument("--out", required=True, metavar="FILE", help="the JSON file to write (the Markdown goes beside it, .md)")
    lb.add_argument("--seed", type=int, default=TEST_SEED, help=f"first test seed (default {TEST_SEED}; must be test seeds)")
    lb.add_argument("--validation-episodes", type=_positive, default=VALIDATION_EPISODES,
                    help=f"validation scenarios for the choice of each rig's best rule (default {VALIDATION_EPISODES})")
    lb.add_argument("--bootstrap-seed", type=_nonneg, default=0, help="seed of the bootstrap intervals (default 0)")
    lb.add_argument("--quick", action="store_true", help="20 s episodes and 2 validation scenarios for tests/CI; NOT the task's numbers")
    lb.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def _positive(text: str) -> int:
    v = _nonneg(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def run_leaderboard_mode(args: argparse.Namespace) -> int:
    """``evaluate.py leaderboard``: write the task's leaderboard; return the exit status."""
    from .leaderboard import markdown_path, run_leaderboard

    try:
        if args.model:
            set_torch_threads()
        data = run_leaderboard(args.task, args.out, episodes=args.episodes, models=args.model, best=args.best,
                               seed=args.seed, validation_episodes=args.validation_episodes,
                               bootstrap_seed=args.bootstrap_seed, quick=args.quick, progress=not args.no_progress)
    except ValueError as e:
        print(f"evaluate.py: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        return _disk_full(e, os.path.dirname(os.path.abspath(args.out)))
    top = data["rows"][0]["policy"] if data["rows"] else "none"
    print(f"leaderboard {args.task}: {len(data['rows'])} rows, best mean return {top}; best rule per rig "
          f"{data['best_rule']} (validation seeds) -> {args.out}, {markdown_path(args.out)}")
    return 0


def _out_dir(ap: argparse.ArgumentParser, out: str | None, default: str) -> str:
    path = os.path.abspath(out or default)
    if os.path.exists(path) and not os.path.isdir(path):
        ap.error(f"--out: {path} exists and is not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        ap.error(f"--out: cannot create {path}: {e.strerror}")
    if not os.access(path, os.W_OK):
        ap.error(f"--out: {path} is not writable")
    return path


def run_paper(out: str, quick: bool, dt_s: float, progress: bool) -> dict[str, int]:
    """Run the paper mode into ``out``; return the headline claim counts."""
    t0 = time.perf_counter()
    cfg = paper.study_config(quick=quick, dt_s=dt_s)
    run = paper.run_studies(cfg, progress=progress)
    claims = paper.evaluate_claims(run.results)
    figs = paper.draw_figures(run, out)
    runtime = time.perf_counter() - t0
    results = dict(run.results)
    results["claims"] = claims
    results["claim_counts"] = paper.claim_counts(claims)
    results["runtime_s"] = runtime
    results["figures"] = figs
    write_text_atomic(os.path.join(out, "results.json"), json.dumps(results, indent=1, allow_nan=False) + "\n")
    write_text_atomic(os.path.join(out, "report.md"), paper.render_report(run.results, claims, figs, runtime))
    return results["claim_counts"]


def same_setting_notes(specs: Sequence[Any]) -> list[str]:
    """A note for each constant-setpoint policy that runs the same setting as an earlier one (the
    same setpoints and env keywords, ``top_drive_mode`` "pi" read as its alias "soft"): their
    rows are the same runs under two names."""
    from .heuristics import ConstantSetpoints

    def key(spec: Any) -> tuple | None:
        pol = spec.policy
        if type(pol) is not ConstantSetpoints:
            return None
        kw = dict(spec.env_kwargs)
        if kw.get("top_drive_mode") == "pi":
            kw["top_drive_mode"] = "soft"
        return pol.table_speed_rad_s, pol.wob_n, tuple(sorted(kw.items()))

    seen: dict[tuple, str] = {}
    notes = []
    for spec in specs:
        k = key(spec)
        if k is None:
            continue
        if k in seen:
            notes.append(f"`{spec.name}` is the same setting as `{seen[k]}` (the same setpoints and top drive): "
                         "their rows are the same runs under two names.")
        else:
            seen[k] = spec.name
    return notes


def run_policies(out: str, models: Sequence[str], episodes: int, seed: int, env_kwargs: dict, progress: bool,
                 quick: bool, best: bool = False) -> dict:
    """Run the policy comparison into ``out``; return the results dict."""
    from . import baselines as bl
    from . import evaluation as ev
    from .controllers import SoftTorque, StartupRule, StickSlipMitigation
    from .heuristics import ConstantSetpoints, paper_heuristics

    specs = [ev.PolicySpec(p) for p in paper_heuristics()]
    specs.append(ev.PolicySpec(StickSlipMitigation()))
    specs.append(ev.PolicySpec(StartupRule()))
    specs.append(ev.PolicySpec(SoftTorque()))
    specs.append(ev.PolicySpec(ConstantSetpoints(math.pi, 40e3, "soft_speed_nominal"), {"top_drive_mode": "pi"}))
    specs.append(ev.PolicySpec(ConstantSetpoints(7 * math.pi / 3, 70e3, "soft_speed_max"), {"top_drive_mode": "pi"}))
    notes = ["`soft_speed_nominal` and `soft_speed_max` hold the nominal setpoints (pi rad/s, 40 kN) and the top of the "
             "action box (7 pi/3 rad/s, 70 kN) with the PI top drive (`top_drive_mode='pi'`, docs/model.md Eq. M14) "
             "instead of the paper's ideal rotary table."]
    specs += bl.tuned_specs()
    notes += same_setting_notes(specs)
    if models:
        set_torch_threads()
        from .sb3 import SB3Policy
    loaded = [SB3Policy.load(run_dir, best=best) for run_dir in models]
    # runs of one algorithm with one observation mode are training seeds of one agent: pooled
    kinds = [f"{pol.name}[{pol.env_kwargs.get('observation_mode', 'surface')}]" for pol in loaded]
    for i, (run_dir, pol, kind) in enumerate(zip(models, loaded, kinds)):
        n_kind = kinds.count(kind)
        base = os.path.basename(os.path.normpath(run_dir))
        label = f"{kind}_{base}" if len(models) > 1 else pol.name
        kw = {k: v for k, v in pol.env_kwargs.items() if k not in env_kwargs}
        specs.append(ev.PolicySpec(pol, kw, label=label, group=f"{kind} ({n_kind} runs)" if n_kind > 1 else None))
        notes.append(f"`{label}` is the SB3 model of `{run_dir}` ({'best' if best else 'final'} model, deterministic actions, saved VecNormalize "
                     f"statistics, env keywords of its training `{pol.env_kwargs}`; policy {i + 1} of {len(models)}).")
    named = {} if quick else ev.NAMED_CASES
    # the strongest rule of each rig is chosen on validation seeds, before and apart from the test runs
    rules = [s for s in specs if ev.policy_kind(s) == "rule"]
    n_val = 2 if quick else ev.VALIDATION_SCENARIOS
    validation = ev.compare(rules, env_kwargs, seed=VALIDATION_SEED, n_random=n_val, named={}, progress=progress)
    selection = ev.select_strongest_rules(validation, rules, env_kwargs)
    results = ev.compare(specs, env_kwargs, seed=seed, n_random=episodes, named=named, progress=progress)
    # the oracle sees each scenario: its episodes are the best grid point's, not a policy's run
    oracles = [(bl.BestConstantOracle(), {}),
               (bl.BestConstantOracle(name="best_constant_oracle_soft"), {"top_drive_mode": "soft"})]
    for o, okw in oracles:
        results += bl.best_constant_oracle({**env_kwargs, **okw}, seed, episodes, named, o.n_speed, o.n_wob, o.name)[0]
    report_specs = [*specs, *(ev.PolicySpec(o, okw) for o, okw in oracles)]
    o = oracles[0][0]
    notes.append("`best_constant_oracle` (the env's top drive) and `best_constant_oracle_soft` (soft-speed top drive) are "
                 "ORACLES, not policies: for each scenario they take the constant setpoints "
                 f"of a {o.n_speed} x {o.n_wob} grid over the action box that score best on that very scenario "
                 "(same seed and options; agents/baselines.py). They bound what constant setpoints on that top drive can "
                 "reach (on the grid) and are never the strongest rule.")
    notes.append("`*_tuned` are the classical controllers (and the soft-speed constant setpoints) at their best setting by "
                 f"mean return on {bl.TUNE_SCENARIOS} validation scenarios (seeds {bl.TUNE_SEED}-{bl.TUNE_SEED + bl.TUNE_SCENARIOS - 1}, "
                 "never test seeds): agents/baselines.py TUNED_SETTINGS, reproduced by `python -m agents.baselines tune`.")
    n_ood = 2 if quick else bl.OOD_SCENARIOS
    ood = bl.ood_cases(n_ood)
    ood_results = ev.compare(specs, env_kwargs, seed=bl.OOD_SEED, n_random=0, named=ood, progress=progress)
    for o, okw in oracles:
        ood_results += bl.best_constant_oracle({**env_kwargs, **okw}, bl.OOD_SEED, 0, ood, o.n_speed, o.n_wob, o.name)[0]
    trajs = {}
    if not quick:
        case = "table4_6000m"
        trajs[case] = {s.name: ev.record_case(s, env_kwargs, ev.NAMED_CASES[case], seed) for s in specs}
    if quick:
        notes.append("QUICK mode: short episodes, no named cases; not the report's numbers.")
    data = ev.write_report(results, out, report_specs, env_kwargs, seed, episodes, trajs, notes, selection)
    sets = {f"Longer strings, {bl.OOD_LENGTH_M[0]:.0f}-{bl.OOD_LENGTH_M[1]:.0f} m (training: 1000-7000 m)": "ood_long_",
            f"Harder rock, {bl.OOD_SPECIFIC_ENERGY_PA[0] / 1e6:.0f}-{bl.OOD_SPECIFIC_ENERGY_PA[1] / 1e6:.0f} MPa, one layer "
            "(training: 40-90 MPa)": "ood_hard_"}
    lines, ood_data = ev.subset_interval_section(ood_results, report_specs, sets, out, env_kwargs, selection)
    if lines:
        path = os.path.join(out, "report.md")
        with open(path, encoding="utf-8") as f:
            text = f.read()
        head = ["## Out-of-distribution scenarios (reported apart)", "",
                f"{n_ood} seeded scenarios per set (agents/baselines.py `ood_cases`, seed {bl.OOD_SEED}), outside the "
                "training distribution of docs/env.md; every other part of the scenario is drawn as usual. Intervals and the "
                "strongest rules (chosen on in-distribution validation seeds) as above.",
                ""]
        write_text_atomic(path, text + "\n" + "\n".join(head + lines))
        data["ood"] = {"seed": bl.OOD_SEED, "cases": ood, "sets": ood_data, "episodes": ev.episodes_json(ood_results)}
        write_text_atomic(os.path.join(out, "results.json"), json.dumps(data, indent=1, allow_nan=False) + "\n")
    return data


def closing_best(data: dict) -> str:
    """The closing line's verdict: the policy with the highest mean return on the seeded scenarios,
    oracles excluded (they see the scenario), with its rig."""
    from .scoring import best_non_oracle

    kinds = {k: v.get("kind", "rule") for k, v in data["policies"].items()}
    best = best_non_oracle(data["summary_random"], kinds)
    if best is None:
        return "no seeded scenarios"
    rig = data["policies"].get(best, {}).get("rig")
    return f"highest mean return on the seeded scenarios (oracles excluded): {best}" + (f" ({rig} rig)" if rig else "")


def _legacy(argv: list[str]) -> list[str]:
    """``--paper`` / ``--policies`` (the old mode flags) -> the subcommand, moved to the front."""
    flags = [a for a in argv if a in ("--paper", "--policies")]
    if len(flags) > 1:
        raise SystemExit("evaluate.py: error: choose one mode: paper or policies")
    if flags and not (argv and argv[0] in MODES):
        rest = [a for a in argv if a != flags[0]]
        return [flags[0][2:], *rest]
    return argv


def _disk_full(e: OSError, out: str) -> int:
    """A full disk while writing into ``out``: one line, status 1; any other ``OSError`` is raised again."""
    from .faults import disk_full_message, is_disk_full

    if not is_disk_full(e):
        raise e
    print(f"evaluate.py: error: {disk_full_message(e, out)}", file=sys.stderr)
    return 1


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    ap = build_parser()
    args = ap.parse_args(_legacy(list(sys.argv[1:] if argv is None else argv)))
    if args.mode is None:
        ap.print_usage(sys.stderr)
        print("evaluate.py: choose a mode: paper (the paper reproduction report; old spelling --paper), policies "
              "(policy comparison; --policies) or leaderboard (one named task's leaderboard). "
              "Example: python evaluate.py paper --out reports/paper", file=sys.stderr)
        return 2
    if args.mode == "leaderboard":
        return run_leaderboard_mode(args)
    if args.mode == "policies":
        try:
            env_kwargs = parse_env_kwargs(args.env_kwargs)
            if args.quick:
                env_kwargs.setdefault("episode_s", 20.0)
            out = _out_dir(ap, args.out, os.path.join("reports", "policies"))
            models = args.model or ([] if args.no_shipped else [str(m) for m in shipped_models()])
            data = run_policies(out, models, args.episodes, args.seed, env_kwargs,
                                progress=not args.no_progress, quick=args.quick, best=args.best)
        except ValueError as e:
            print(f"evaluate.py: error: {e}", file=sys.stderr)
            return 2
        except OSError as e:
            return _disk_full(e, args.out or os.path.join("reports", "policies"))
        print(f"policy comparison: {len(data['policies'])} policies; {closing_best(data)} -> {os.path.join(out, 'report.md')}")
        return 0
    out = _out_dir(ap, args.out, os.path.join("reports", "paper"))
    try:
        counts = run_paper(out, quick=args.quick, dt_s=args.dt, progress=not args.no_progress)
    except SimulationError as e:
        print(f"evaluate.py: a simulation blew up: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        return _disk_full(e, out)
    print(f"paper reproduction{' (QUICK mode: not the report numbers)' if args.quick else ''}: "
          f"{counts['reproduced']} of {counts['total']} claims reproduced -> {os.path.join(out, 'report.md')}")
    return 0
