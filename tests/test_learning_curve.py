"""agents.learning_curve: every checkpoint of a run on the same validation scenarios (issue 16).

One tiny PPO run (512 steps, a checkpoint every 128: 128, 256, 384 and the final 512), 10 s episodes.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from test_training import _quick

from agents import learning_curve as LC
from agents import training
from agents.episodes import PolicySpec, evaluate_policy
from agents.sb3 import SB3Policy
from agents.seeds import VALIDATION_SEED


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("lc")
    argv = _quick(folder, n=512)
    argv[argv.index("--save-freq") + 1] = "128"
    argv[argv.index("episode_s:20.0")] = "episode_s:10.0"
    return Path(training.main(argv))


def test_checkpoints_are_every_saved_model_and_the_final_one_by_steps(run):
    ckpts = LC.checkpoints(run)
    assert [c.steps for c in ckpts] == [128, 256, 384, 512]
    assert ckpts[-1].model.name == "DrillString-v0.zip" and ckpts[-1].vec_normalize.name == "vecnormalize.pkl"
    assert all(c.vec_normalize is not None and c.vec_normalize.is_file() for c in ckpts)


def test_each_row_is_that_checkpoint_on_the_validation_scenarios(run, tmp_path):
    data = LC.evaluate_checkpoints(run, episodes=3, reps=200)
    assert [r["steps"] for r in data["rows"]] == [128, 256, 384, 512]
    assert data["validation_seeds"] == [VALIDATION_SEED, VALIDATION_SEED + 2]
    # the final row is exactly the run's final model on the same scenarios, through the evaluation's own path
    policy = SB3Policy.load(run)
    eps = evaluate_policy(PolicySpec(policy, policy.env_kwargs), policy.env_kwargs, VALIDATION_SEED, 3, {})
    final = np.array([e.metrics["return"] for e in eps])
    last = data["rows"][-1]
    assert last["mean"]["estimate"] == pytest.approx(final.mean(), rel=1e-12)
    assert last["worst"] == pytest.approx(final.min(), rel=1e-12)
    assert last["mean"]["low"] <= last["mean"]["estimate"] <= last["mean"]["high"]
    # the first checkpoint is another policy: its returns differ from the final one's
    assert data["rows"][0]["mean"]["estimate"] != last["mean"]["estimate"]
    md = LC.markdown(data)
    assert sum(ln.startswith("| ") for ln in md.splitlines()) == 1 + 4 and "| 512 |" in md  # header + rows
    out = tmp_path / "curve.json"
    assert LC.main([str(run), "--episodes", "2", "--out", str(out)]) == 0
    assert len(json.loads(out.read_text())["rows"]) == 4 and out.with_suffix(".md").is_file()


def test_a_folder_that_is_not_a_run_and_a_checkpoint_without_statistics_are_refused(run, tmp_path, capsys):
    assert LC.main([str(tmp_path), "--episodes", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("learning_curve: error: run_dir:"), err
    copy = tmp_path / "ppo" / run.name
    shutil.copytree(run, copy)
    (copy / "rl_model_vecnormalize_256_steps.pkl").unlink()
    with pytest.raises(ValueError, match="VecNormalize file is missing"):
        LC.evaluate_checkpoints(copy, episodes=1, reps=10)
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        LC.evaluate_checkpoints(run, episodes=0)


def test_rule_references_are_the_leaderboards_validation_means_on_the_same_scenarios():
    board = Path(__file__).resolve().parents[1] / "docs" / "leaderboard" / "DrillString-v0.json"
    v = json.loads(board.read_text())["protocol"]["validation"]
    refs = LC.rule_references(board, v["n"])
    assert {(x["rig"], x["rule"]) for x in refs} == set(v["strongest"].items())
    assert all(x["mean"] == v["scores"][x["rule"]] for x in refs)
    with pytest.raises(ValueError, match=f"use --episodes {v['n']}"):
        LC.rule_references(board, v["n"] // 2)


def test_refresh_rereads_the_rules_without_evaluating(tmp_path, capsys):
    root = Path(__file__).resolve().parents[1]
    board = root / "docs" / "leaderboard" / "DrillString-v0.json"
    curve = tmp_path / "curve.json"
    data = json.loads((root / "docs" / "learning_curves" / "ppo_surface_seed0.json").read_text())
    rows = data["rows"]
    data["references"] = [{"rig": "stiff", "rule": "nominal", "task": "DrillString-v0", "mean": -1.0}]
    curve.write_text(json.dumps(data))
    assert LC.main(["--refresh", str(curve), "--leaderboard", str(board)]) == 0
    new = json.loads(curve.read_text())
    assert new["rows"] == rows and new["references"] == LC.rule_references(board, data["episodes"])
    assert curve.with_suffix(".md").read_text() == LC.markdown(new)
    assert LC.main(["--refresh", str(curve)]) == 0  # default: the committed leaderboard of the curve's task
    assert json.loads(curve.read_text()) == new
    data["references"] = []
    curve.write_text(json.dumps(data))
    capsys.readouterr()
    assert LC.main(["--refresh", str(curve)]) == 2
    assert "quotes no leaderboard" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        LC.main([str(tmp_path), "--refresh", str(curve)])


def test_committed_curves_quote_their_leaderboards_rules():
    """A leaderboard regenerated after a curve was made: the curve's rule lines must be re-read
    (``python -m agents.learning_curve --refresh CURVE --leaderboard BOARD``)."""
    root = Path(__file__).resolve().parents[1]
    curves = sorted((root / "docs" / "learning_curves").glob("*.json"))
    checked = 0
    for path in curves:
        data = json.loads(path.read_text())
        refs = data.get("references") or []
        if not refs:
            continue
        board = root / "docs" / "leaderboard" / f"{refs[0]['task']}.json"
        assert refs == LC.rule_references(board, data["episodes"]), f"{path.name}: stale; --refresh it"
        assert path.with_suffix(".md").read_text() == LC.markdown(data), f"{path.name}: its .md is not its JSON's"
        checked += 1
    assert checked >= 10
