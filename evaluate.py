"""Reports of drill_env (a thin command-line front end).

Modes (one per run; argparse):

* ``--paper``: the paper reproduction. Runs every study of Sections 4-6 of the source paper
  (Tables 2-7, the Table 8 pipes, the WOB sweep) and writes ``report.md``, ``results.json``
  and PNG figures to ``--out`` (default ``reports/paper``). The studies and the claim
  verdicts are in :mod:`drill_env.paper`, the figures in :mod:`drill_env.plots`.

Run without a mode, it prints the available modes and exits with status 2 (it does not
guess a mode; a later ``--policies`` mode will sit beside ``--paper``).

Examples::

    python evaluate.py --paper --out reports/paper
    python evaluate.py --paper --quick --out /tmp/paper_quick   # short runs for CI; not the report's numbers

Every output is written to a temp file in the output folder and renamed into place, so no
asked-for file is ever left half-written. Runs are deterministic; ``--seed`` is accepted
and ignored.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence

from drill_env import paper, plots
from drill_env.simulator import SimulationError


def _step(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not math.isfinite(v) or not 1e-5 <= v <= 0.01:
        raise argparse.ArgumentTypeError(f"must be in [1e-05, 0.01] s, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser (modes as a mutually exclusive group)."""
    ap = argparse.ArgumentParser(
        prog="evaluate.py",
        description="drill_env reports. --paper: reproduce the paper's studies and judge each of its claims.",
    )
    modes = ap.add_mutually_exclusive_group()
    modes.add_argument("--paper", action="store_true", help="paper reproduction: report.md, results.json, PNG figures")
    ap.add_argument("--out", default=None, help="output folder (created if missing; default reports/<mode>)")
    ap.add_argument("--quick", action="store_true",
                    help="short runs and 3-point sweeps for tests/CI; its numbers are NOT the report's")
    ap.add_argument("--dt", type=_step, default=1e-3, help="fixed integration step, s, in [1e-5, 0.01] (default 1e-3)")
    ap.add_argument("--seed", type=int, default=None, help="accepted and ignored: every run is deterministic")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return ap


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


def _figures(run: paper.PaperRun, out: str) -> dict[str, str]:
    """Draw every figure into ``out``; return figure key -> file name (relative to ``out``)."""
    res, tr, cfg = run.results, run.traces, run.config
    figs: dict[str, str] = {}

    plots.case_figure(tr["table2"], os.path.join(out, "table2_stick_slip.png"),
                      f"Table 2: 40 kN, 4000 m, pi/3 rad/s, {cfg.phase_portrait_s:g} s from rest")
    figs["table2"] = "table2_stick_slip.png"
    plots.case_figure(tr["table3"], os.path.join(out, "table3_bit_bounce.png"),
                      f"Table 3: 10 kN, 4000 m, 1.5 pi rad/s, {cfg.bounce_s:g} s from rest")
    figs["table3"] = "table3_bit_bounce.png"
    plots.displacement_grid([(f"{L:g} m", tr[("bounce_vs_length", L)]) for L in cfg.lengths_m],
                            os.path.join(out, "bounce_vs_length_traces.png"),
                            "Axial displacement, 10 kN, pi/3 rad/s, per pipe length (cf. Fig. 13)")
    figs["bounce_vs_length_traces"] = "bounce_vs_length_traces.png"
    plots.displacement_grid([(paper.speed_label(w) + " rad/s", tr[("bounce_vs_speed", w)]) for w in cfg.speeds_rad_s],
                            os.path.join(out, "bounce_vs_speed_traces.png"),
                            "Axial displacement, 10 kN, 1000 m, per table speed (cf. Fig. 15)")
    figs["bounce_vs_speed_traces"] = "bounce_vs_speed_traces.png"
    plots.bit_speed_grid([(f"{L:g} m", tr[("frequency_vs_length", L)]) for L in cfg.lengths_m],
                         os.path.join(out, "frequency_vs_length_traces.png"),
                         "Bit speed, 40 kN, pi rad/s, per pipe length (cf. Fig. 9)")
    figs["frequency_vs_length_traces"] = "frequency_vs_length_traces.png"
    axes = {"length": ("length_m", "pipe length l_d (m)"), "speed": ("table_speed_rad_s", "table speed (rad/s)"),
            "pipe": ("pipe", "Table 8 pipe"), "wob": ("wob_n", "WOB (kN)")}
    for key in paper.STUDY_KEYS:
        kind, sweep = key.split("_vs_")
        xkey, xlabel = axes[sweep]
        name = f"{key}.png"
        title = paper.STUDY_TITLES[key][0]
        fn = plots.frequency_sweep_figure if kind == "frequency" else plots.bounce_sweep_figure
        fn(res[key], xkey, xlabel, os.path.join(out, name), title)
        figs[key] = name
    return figs


def run_paper(out: str, quick: bool, dt_s: float, progress: bool) -> dict[str, int]:
    """Run the paper mode into ``out``; return the headline claim counts."""
    t0 = time.perf_counter()
    cfg = paper.study_config(quick=quick, dt_s=dt_s)
    run = paper.run_studies(cfg, progress=progress)
    claims = paper.evaluate_claims(run.results)
    figs = _figures(run, out)
    runtime = time.perf_counter() - t0
    results = dict(run.results)
    results["claims"] = claims
    results["claim_counts"] = paper.claim_counts(claims)
    results["runtime_s"] = runtime
    results["figures"] = figs
    paper.write_text_atomic(os.path.join(out, "results.json"), json.dumps(results, indent=1, allow_nan=False) + "\n")
    paper.write_text_atomic(os.path.join(out, "report.md"), paper.render_report(run.results, claims, figs, runtime))
    return results["claim_counts"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    ap = build_parser()
    args = ap.parse_args(argv)
    if not args.paper:
        ap.print_usage(sys.stderr)
        print("evaluate.py: choose a mode: --paper (the paper reproduction report). "
              "Example: python evaluate.py --paper --out reports/paper", file=sys.stderr)
        return 2
    out = _out_dir(ap, args.out, os.path.join("reports", "paper"))
    try:
        counts = run_paper(out, quick=args.quick, dt_s=args.dt, progress=not args.no_progress)
    except SimulationError as e:
        print(f"evaluate.py: a simulation blew up: {e}", file=sys.stderr)
        return 1
    print(f"paper reproduction{' (QUICK mode: not the report numbers)' if args.quick else ''}: "
          f"{counts['reproduced']} of {counts['total']} claims reproduced -> {os.path.join(out, 'report.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
