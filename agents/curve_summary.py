"""One table over many learning curves (``python -m agents.learning_curve`` JSON files)::

    python -m agents.curve_summary docs/learning_curves/shipped_*.json --out docs/learning_curves/shipped_summary.md

Files are grouped by name without the trailing ``_seed<k>`` (``shipped_ppo_surface_seed3`` ->
``shipped_ppo_surface``). Per run: the last checkpoint's mean and CVaR 10 % return with their
intervals and the change of the mean over the last two checkpoints; per group: the mean over its
runs of the last checkpoint's mean return, and how many runs' last change lies inside the last
checkpoint's 95 % interval half-width (flat at the budget, in that sense).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drill_env.io import write_text_atomic

__all__ = ["group_name", "summary_rows", "markdown", "main"]

_SEED = re.compile(r"_seed(\d+)$")


def group_name(path: str | Path) -> tuple[str, int | None]:
    """(group, seed) of a learning-curve file name: ``x_seed3.json`` -> ``("x", 3)``."""
    stem = Path(path).stem
    m = _SEED.search(stem)
    return (stem[: m.start()], int(m.group(1))) if m else (stem, None)


def summary_rows(curves: Sequence[tuple[str | Path, dict[str, Any]]]) -> list[dict[str, Any]]:
    """One row per curve: group, seed, budget (last checkpoint's env steps), last mean and CVaR
    intervals, the last change of the mean and whether it is inside the last half-width.

    Raises:
        ValueError: a curve has no checkpoint.
    """
    rows = []
    for path, data in curves:
        pts = data["rows"]
        if not pts:
            raise ValueError(f"{path}: a learning curve without checkpoints")
        last, prev = pts[-1], pts[-2] if len(pts) > 1 else None
        change = None if prev is None else last["mean"]["estimate"] - prev["mean"]["estimate"]
        half = (last["mean"]["high"] - last["mean"]["low"]) / 2.0
        g, seed = group_name(path)
        rows.append({"group": g, "seed": seed, "file": Path(path).with_suffix(".md").name, "steps": int(last["steps"]),
                     "prev_steps": None if prev is None else int(prev["steps"]), "mean": last["mean"],
                     "cvar10": last["cvar10"], "change": change,
                     "flat": None if change is None else abs(change) <= half})
    return sorted(rows, key=lambda r: (r["group"], -1 if r["seed"] is None else r["seed"]))


def _iv(iv: dict[str, float]) -> str:
    return f"{iv['estimate']:.1f} [{iv['low']:.1f}, {iv['high']:.1f}]"


def markdown(rows: Sequence[dict[str, Any]], episodes: int) -> str:
    """The summary table and one line per group."""
    lines = ["# Learning curves, summarised", "",
             f"The last checkpoint of each run on the same {episodes} validation scenarios (returns per episode, 95 % "
             "bootstrap intervals), and the change of its mean over the last two checkpoints: 'flat' where that change "
             "lies within the last checkpoint's interval half-width. Made by `python -m agents.curve_summary`.", "",
             "| run | seed | env steps | mean [95 % CI] | CVaR 10 % [95 % CI] | change since | flat |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ch = "" if r["change"] is None else f"{r['change']:+.1f} (from {r['prev_steps']:,})"
        flat = "" if r["flat"] is None else ("yes" if r["flat"] else "no")
        lines.append(f"| [{r['group']}]({r['file']}) | {'' if r['seed'] is None else r['seed']} | {r['steps']:,} | "
                     f"{_iv(r['mean'])} | {_iv(r['cvar10'])} | {ch} | {flat} |")
    lines.append("")
    for g in dict.fromkeys(r["group"] for r in rows):
        rs = [r for r in rows if r["group"] == g]
        m = sum(r["mean"]["estimate"] for r in rs) / len(rs)
        flat = sum(1 for r in rs if r["flat"])
        lines.append(f"- `{g}`: {len(rs)} runs, mean of the last means {m:.1f}; flat at the budget in {flat} of {len(rs)}.")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m agents.curve_summary", description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", type=Path, help="learning-curve JSON files")
    ap.add_argument("--out", type=Path, required=True, help="Markdown file to write")
    args = ap.parse_args(argv)
    try:
        curves = [(p, json.loads(p.read_text(encoding="utf-8"))) for p in args.files]
        episodes = {int(d["episodes"]) for _, d in curves}
        if len(episodes) != 1:
            raise ValueError(f"the curves were evaluated on different numbers of scenarios: {sorted(episodes)}")
        text = markdown(summary_rows(curves), episodes.pop())
    except (ValueError, OSError, KeyError) as e:
        print(f"curve_summary: error: {e}", file=sys.stderr)
        return 2
    write_text_atomic(args.out, text)
    print(f"summary -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
