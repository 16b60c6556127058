"""agents/baselines.py: the best-constant oracle, the tuned controllers, the OOD scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents import baselines as bl
from agents import evaluation as ev
from agents.controllers import SoftTorque, StartupRule
from agents.heuristics import ConstantSetpoints
from agents.seeds import EVAL_SEED_OFFSET, SEED_SETS, TEST_SEED, VALIDATION_SEED
from drill_env.envs.config import DEFAULT_SCENARIO_RANGES, OPTION_LIMITS, EnvConfig

KW = {"episode_s": 4.0}


def test_constant_grid_spans_the_action_box():
    cfg = EnvConfig.from_kwargs()
    g = bl.constant_grid(cfg, 2, 3)
    assert g[0] == (cfg.table_speed_range_rad_s[0], cfg.wob_range_n[0])
    assert g[-1] == (cfg.table_speed_range_rad_s[1], cfg.wob_range_n[1])
    assert len(g) == 6 and len(set(g)) == 6


def test_oracle_picks_the_best_grid_point_of_each_scenario_exactly():
    named = {"table2_4000m": ev.NAMED_CASES["table2_4000m"], "table7_1000m": ev.NAMED_CASES["table7_1000m"]}
    res, chosen = bl.best_constant_oracle(KW, seed=TEST_SEED, n_random=2, named=named, n_speed=2, n_wob=2)
    grid = bl.constant_grid(EnvConfig.from_kwargs(**KW), 2, 2)
    runs = [ev.evaluate_policy(ev.PolicySpec(ConstantSetpoints(s, w)), KW, TEST_SEED, 2, named) for s, w in grid]
    by = {r.scenario: r for r in res}
    assert sorted(by) == sorted(r.scenario for r in runs[0])
    for j, sc in enumerate(r.scenario for r in runs[0]):
        rets = [run[j].metrics["return"] for run in runs]
        b = int(np.argmax(rets))
        assert chosen[sc] == grid[b]
        assert by[sc].metrics == runs[b][j].metrics  # the oracle's episode is that constant's episode, bit for bit
        assert by[sc].policy == "best_constant_oracle"


def test_tune_returns_the_setting_with_the_best_mean_return_on_validation_seeds():
    grid = {"spin_table_speed_rad_s": (math.pi, 5 * math.pi / 3), "drill_wob_n": (20e3, 70e3)}
    best, score, allres = bl.tune("startup_rule", grid, KW, seed=VALIDATION_SEED + 3, n=2)
    assert len(allres) == 4
    means = []
    for s, m in allres:
        r = ev.evaluate_policy(ev.PolicySpec(StartupRule(**s)), KW, VALIDATION_SEED + 3, 2, {})
        means.append(np.mean([x.metrics["return"] for x in r]))
        assert m == pytest.approx(means[-1], rel=1e-12, abs=1e-9)
    assert best == allres[int(np.argmax(means))][0] and score == max(m for _, m in allres)


def test_tune_runs_soft_torque_as_the_soft_torque_policy_on_the_stiff_rig():
    grid = {"table_speed_rad_s": (7 * math.pi / 3,), "wob_n": (70e3,), "gain_rad_s_per_kn_m": (0.0, 1.5),
            "filter_steps": (3.0,)}
    _, _, allres = bl.tune("soft_torque", grid, KW, seed=VALIDATION_SEED + 1, n=2)
    for s, m in allres:
        r = ev.evaluate_policy(ev.PolicySpec(SoftTorque(**s)), KW, VALIDATION_SEED + 1, 2, {})
        assert m == pytest.approx(np.mean([x.metrics["return"] for x in r]), rel=1e-12, abs=1e-9)


def test_tune_refuses_non_validation_seeds():
    """Tuning reads validation scenarios only: test seeds, training seeds and a run past the set's end are refused."""
    assert bl.TUNE_SEED == VALIDATION_SEED
    for seed in (TEST_SEED, 0, EVAL_SEED_OFFSET - 1, SEED_SETS["validation"][1] - 1):
        with pytest.raises(ValueError, match=r"validation seeds must lie in \["):
            bl.tune("soft_speed", env_kwargs=KW, seed=seed, n=2)


def test_tuned_settings_are_points_of_the_documented_grids():
    assert set(bl.TUNED_SETTINGS) == set(bl.TUNE_GRIDS)
    for kind, s in bl.TUNED_SETTINGS.items():
        assert set(s) == set(bl.TUNE_GRIDS[kind])
        for k, v in s.items():
            assert any(math.isclose(v, g) for g in bl.TUNE_GRIDS[kind][k]), (kind, k, v)
        # the protocol: no optimum at a grid edge that the grid could move past (widen it and tune again)
        assert "edge" not in bl.edge_report(kind, s).values(), (kind, bl.edge_report(kind, s))
    specs = bl.tuned_specs()
    assert [s.name for s in specs] == [f"{k}_tuned" for k in bl.TUNED_SETTINGS]
    soft = [s for s in specs if s.name == "soft_speed_tuned"][0]
    assert soft.env_kwargs == {"top_drive_mode": "soft"}
    st = [s for s in specs if s.name == "soft_torque_tuned"][0]
    assert st.env_kwargs == {}  # a setpoint policy on the env's own (stiff) top drive
    assert isinstance(st.policy, SoftTorque) and st.policy.gain == bl.TUNED_SETTINGS["soft_torque"]["gain_rad_s_per_kn_m"]


def test_edge_report_flags_optima_at_grid_edges_that_are_not_physical_bounds():
    grid = {"table_speed_rad_s": (math.pi, 7 * math.pi / 3), "wob_n": (40e3, 55e3, 70e3),
            "gain_rad_s_per_kn_m": (0.0, 1.0, 2.0), "filter_steps": (5.0, 10.0), "threshold": (0.5,)}
    best = {"table_speed_rad_s": 7 * math.pi / 3, "wob_n": 40e3, "gain_rad_s_per_kn_m": 2.0, "filter_steps": 10.0,
            "threshold": 0.5}
    assert bl.edge_report("soft_torque", best, grid) == {
        "table_speed_rad_s": "bound",  # top of the action box
        "wob_n": "edge",  # 40 kN: the box goes down to 10 kN
        "gain_rad_s_per_kn_m": "edge",  # the largest gain of the grid: no physical bound above
        "filter_steps": "edge",
        "threshold": "fixed"}
    best.update(gain_rad_s_per_kn_m=1.0, wob_n=55e3)
    rep = bl.edge_report("soft_torque", best, grid)
    assert rep["gain_rad_s_per_kn_m"] == "interior" and rep["wob_n"] == "interior"
    assert bl.edge_report("soft_torque", {**best, "gain_rad_s_per_kn_m": 0.0}, grid)["gain_rad_s_per_kn_m"] == "bound"
    assert bl.edge_report("soft_torque", {**best, "filter_steps": 5.0}, grid)["filter_steps"] == "edge"


def test_every_tuned_optimum_is_interior_or_at_a_physical_bound():
    for kind, s in bl.TUNED_SETTINGS.items():
        rep = bl.edge_report(kind, s)
        assert "edge" not in rep.values(), (kind, rep)


def test_tune_command_prints_edges_and_a_settings_block_that_reads_back(monkeypatch, capsys):
    at_edge = {**bl.TUNED_SETTINGS["soft_torque"], "gain_rad_s_per_kn_m": max(bl.TUNE_GRIDS["soft_torque"]["gain_rad_s_per_kn_m"])}
    monkeypatch.setattr(bl, "tune", lambda kind: (at_edge, 1.5, [(at_edge, 1.5)]))
    assert bl.main(["tune", "soft_torque"]) == 3
    out = capsys.readouterr().out
    assert "gain_rad_s_per_kn_m" in out and "AT A GRID EDGE" in out
    block = out[out.index("TUNED_SETTINGS"):]
    ns: dict = {"_PI": math.pi}
    exec(block, ns)
    assert ns["TUNED_SETTINGS"]["soft_torque"] == pytest.approx(at_edge, rel=1e-6)
    monkeypatch.setattr(bl, "tune", lambda kind: (bl.TUNED_SETTINGS[kind], 0.0, []))
    assert bl.main(["tune"]) == 0
    ns = {"_PI": math.pi}
    out = capsys.readouterr().out
    exec(out[out.index("TUNED_SETTINGS"):], ns)
    assert list(ns["TUNED_SETTINGS"]) == list(bl.TUNE_GRIDS)  # one run re-tunes every controller
    for kind, s in bl.TUNED_SETTINGS.items():
        assert ns["TUNED_SETTINGS"][kind] == pytest.approx(s, rel=1e-6)
    assert bl.main(["tune", "no_such_rule"]) == 2


def test_ood_options_lie_outside_the_training_distribution():
    cases = bl.ood_cases(4)
    lo_l, hi_l = DEFAULT_SCENARIO_RANGES["length_m"]
    lo_e, hi_e = DEFAULT_SCENARIO_RANGES["specific_energy_pa"]
    longs = [c for k, c in cases.items() if k.startswith("ood_long_")]
    hards = [c for k, c in cases.items() if k.startswith("ood_hard_")]
    assert len(longs) == len(hards) == 4
    for c in longs:
        assert hi_l < bl.OOD_LENGTH_M[0] <= c["length_m"] <= bl.OOD_LENGTH_M[1] <= OPTION_LIMITS["length_m"][1]
    for c in hards:
        assert hi_e < bl.OOD_SPECIFIC_ENERGY_PA[0] <= c["specific_energy_pa"] <= bl.OOD_SPECIFIC_ENERGY_PA[1]
        assert c["specific_energy_pa"] <= OPTION_LIMITS["specific_energy_pa"][1]
        assert c["formation_changes"] is False  # a change would draw a rock from the training range
    assert bl.ood_cases(4) == cases  # seeded
    assert bl.OOD_SEED > TEST_SEED + 100_000
    # the env takes them, and the scenario is what was asked for
    import gymnasium as gym

    env = gym.make("DrillString-v0", **KW)
    _, info = env.reset(seed=bl.OOD_SEED, options=hards[0])
    assert info["scenario"]["specific_energy_pa"] == hards[0]["specific_energy_pa"]
    assert info["scenario"]["formation_changes"] == 0
    _, info = env.reset(seed=bl.OOD_SEED, options=longs[0])
    assert info["scenario"]["length_m"] == longs[0]["length_m"]
    env.close()


def test_oracle_is_never_the_strongest_rule_and_subset_tables_select_by_prefix():
    def res(policy, prefix, vals):
        return [ev.EpisodeResult(policy, f"{prefix}{i}", {**{k: 0.0 for k, _, _ in ev.METRICS}, "return": v}, "time_limit")
                for i, v in enumerate(vals)]

    rule, oracle = ConstantSetpoints(1.0, 20e3, "rule"), bl.BestConstantOracle()
    specs = [ev.PolicySpec(rule), ev.PolicySpec(oracle)]
    rs = res("rule", "ood_long_", [1.0, 2.0, 3.0, 4.0]) + res("best_constant_oracle", "ood_long_", [9.0, 9.0, 9.0, 9.0])
    val = [ev.EpisodeResult(p, f"random_{VALIDATION_SEED}", {"return": v}, "time_limit")
           for p, v in (("rule", 5.0), ("best_constant_oracle", 99.0))]
    sel = ev.select_strongest_rules(val, specs)
    assert sel.strongest == {"stiff": "rule"}  # the oracle scores higher but is never a rule
    ci = ev.return_intervals(rs, specs, {}, sel, "ood_long_")
    assert ci["strongest_rule"] == {"stiff": "rule"} and ci["oracle"] == {"stiff": "best_constant_oracle"}
    assert ci["aggregates"]["best_constant_oracle"]["mean"].estimate == 9.0
    assert ci["aggregates"]["rule"]["mean"].estimate == pytest.approx(2.5)
    assert {g: v.estimate for g, v in ci["normalised"].items()} == {"rule": 0.0, "best_constant_oracle": 1.0}
    lines, data = ev.subset_interval_section(rs, specs, {"long": "ood_long_", "none": "ood_hard_"}, selection=sel)
    assert list(data) == ["ood_long_"]
    assert any(line.startswith("| rule (strongest rule) | stiff | 2.5") for line in lines)
    assert any(line.startswith("| best_constant_oracle (ORACLE) | stiff | 9.0") for line in lines)


def test_policy_report_has_the_oracle_the_tuned_controllers_and_the_ood_section(tmp_path):
    from agents import reports

    assert reports.main(["policies", "--quick", "--episodes", "2", "--no-shipped", "--out", str(tmp_path), "--no-progress"]) == 0
    text = (tmp_path / "report.md").read_text()
    data = __import__("json").loads((tmp_path / "results.json").read_text())
    assert "| best_constant_oracle |" in text and "| best_constant_oracle_soft |" in text and "ORACLE" in text
    assert data["policies"]["best_constant_oracle_soft"]["env_kwargs"] == {"top_drive_mode": "soft"}
    for kind in bl.TUNED_SETTINGS:
        assert f"| {kind}_tuned" in text
    assert set(data["strongest_rule"]) == {"stiff", "soft"}
    assert all(data["kind"][g] == "rule" and data["rig"][g] == rig for rig, g in data["strongest_rule"].items())
    assert data["rule_selection"]["first_seed"] == VALIDATION_SEED and data["rule_selection"]["n"] == 2
    assert "## Out-of-distribution scenarios (reported apart)" in text
    assert set(data["ood"]["sets"]) == {"ood_long_", "ood_hard_"}
    assert {e["scenario"] for e in data["ood"]["episodes"]} == set(bl.ood_cases(2))
    assert "| soft_torque |" in text and "| soft_torque_tuned |" in text
    for prefix, fig in (("ood_long_", "pareto_ood_long.png"), ("ood_hard_", "pareto_ood_hard.png")):
        assert data["ood"]["sets"][prefix]["figure"] == fig
        assert f"]({fig})" in text and (tmp_path / fig).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert text.index("pareto_ood_long.png") > text.index("## Out-of-distribution scenarios")


def test_subset_tables_give_a_pooled_agent_the_mean_rop_and_stuck_of_its_runs():
    def res(policy, vals, rop, stuck):
        m = {k: 0.0 for k, _, _ in ev.METRICS}
        return [ev.EpisodeResult(policy, f"ood_long_{i}", {**m, "return": v, "rop_m_h": rop, "stuck_fraction": stuck}, "time_limit")
                for i, v in enumerate(vals)]

    a, b, rule = ConstantSetpoints(1.0, 20e3, "a"), ConstantSetpoints(2.0, 20e3, "b"), ConstantSetpoints(3.0, 20e3, "rule")
    specs = [ev.PolicySpec(rule), ev.PolicySpec(a, group="agent (2 runs)"), ev.PolicySpec(b, group="agent (2 runs)")]
    rs = res("rule", [1.0, 2.0, 3.0, 4.0], 5.0, 0.5) + res("a", [2.0] * 4, 10.0, 0.1) + res("b", [3.0] * 4, 20.0, 0.3)
    lines, _ = ev.subset_interval_section(rs, specs, {"long": "ood_long_"})
    assert lines[4].endswith("| mean ROP (m/h) | mean stuck fraction |")
    row = next(line for line in lines if line.startswith("| agent (2 runs) |"))
    assert row.endswith("| 15 | 0.2 |")
