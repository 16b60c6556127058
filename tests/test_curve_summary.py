"""agents.curve_summary: grouping by seed suffix, the last checkpoint, and the flatness rule."""

from __future__ import annotations

import json

import pytest

from agents import curve_summary as C


def _curve(means: list[float], half: float = 10.0) -> dict:
    iv = lambda m: {"estimate": m, "low": m - half, "high": m + half}  # noqa: E731
    return {"episodes": 64, "rows": [{"steps": 1000 * (i + 1), "mean": iv(m), "cvar10": iv(m - 100)}
                                     for i, m in enumerate(means)]}


def test_group_name():
    assert C.group_name("docs/x/shipped_ppo_surface_seed3.json") == ("shipped_ppo_surface", 3)
    assert C.group_name("sac_surface_seed0_50k.json") == ("sac_surface_seed0_50k", None)


def test_rows_use_the_last_checkpoint_and_the_half_width_rule():
    rows = C.summary_rows([("a_seed1.json", _curve([0, 50, 59])), ("a_seed0.json", _curve([0, 50, 61]))])
    assert [r["seed"] for r in rows] == [0, 1]
    assert rows[0]["steps"] == 3000 and rows[0]["mean"]["estimate"] == 61
    assert rows[0]["change"] == pytest.approx(11) and rows[0]["flat"] is False
    assert rows[1]["change"] == pytest.approx(9) and rows[1]["flat"] is True
    md = C.markdown(rows, 64)
    assert "| [a](a_seed0.md) | 0 | 3,000 | 61.0 [51.0, 71.0] | -39.0 [-49.0, -29.0] | +11.0 (from 2,000) | no |" in md
    assert "- `a`: 2 runs, mean of the last means 60.0; flat at the budget in 1 of 2." in md


def test_cli_refuses_mixed_scenario_counts(tmp_path, capsys):
    a, b = tmp_path / "a_seed0.json", tmp_path / "a_seed1.json"
    a.write_text(json.dumps(_curve([1, 2])))
    b.write_text(json.dumps({**_curve([1, 2]), "episodes": 32}))
    assert C.main([str(a), str(b), "--out", str(tmp_path / "s.md")]) == 2
    assert "different numbers of scenarios" in capsys.readouterr().err
    assert C.main([str(a), "--out", str(tmp_path / "s.md")]) == 0 and (tmp_path / "s.md").is_file()
