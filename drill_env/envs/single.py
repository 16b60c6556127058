"""The single env's step: :class:`~drill_env.envs.core.DrillBatch`'s step for a batch of one, on
Python floats.

:class:`SingleStep` is a mixin of ``DrillBatch``: :meth:`SingleStep.step_one` runs the batch
step's hooks in the same order (apply the action, simulate, interval, reward, episode
accumulators, observe, info), each on Python floats instead of arrays of one and in the same
order of operations, so every value is bit for bit that of ``DrillBatch.step``
(:func:`~drill_env.envs.reward.reward_terms_one`, ``ObservationPlan.fill_row``). A part that
would divide by zero on floats takes the array version.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .. import kernel as K
from ..metrics import interval_mse, rop_m_h
from ..schema import S
from .episode import as_int64, nan_to_num
from .observations import N_DOWNHOLE, OBS_BOUND
from .reward import constraint_costs, fclip, fmax, fmin, interval_stats_one, reward_terms, reward_terms_one

__all__ = ["IntervalOne", "SingleStep"]


class IntervalOne(NamedTuple):
    """One control interval of a batch of one, on Python floats (``Interval`` of the batch step)."""

    s: list[float]  # interval statistics, schema ST, as a list
    st_arr: np.ndarray  # the same statistics, (1, N_STATS) (the array fallbacks)
    steps: int  # steps of the episode, this one included
    err: bool  # the integration failed
    y: float  # torsional yield, N m
    s0: float  # rock profile amplitude, m
    tint: float  # interval duration, s (>= 1e-12)
    twist_off: bool  # peak surface torque >= twist_off_fraction x torsional yield
    terminated: bool  # err or twist_off
    t_end: float  # simulated time at the interval's end, s


class SingleStep:
    """``DrillBatch.step_one`` and its hooks (a mixin: the attributes are ``DrillBatch``'s)."""

    sim: Any
    n: int
    cfg: Any
    ep: dict[str, np.ndarray]
    steps: np.ndarray
    prev_action: np.ndarray

    def step_one(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """``DrillBatch.step`` of a batch of one (the single env), ``action`` (action_dim,)
        validated finite; returns obs (d,) float32, reward, terminated, truncated and the info as
        Python scalars (what the single env returns). The hooks, in order:
        :meth:`_apply_action_one`, :meth:`_simulate_one`, :meth:`_interval_one`,
        :meth:`_reward_one`, :meth:`_accumulate_episode_one`, :meth:`_observe_one`,
        :meth:`_step_info_one`."""
        assert self.sim is not None and self.n == 1, "step_one: a batch of one"
        al, a, sp = self._apply_action_one(action)
        iv = self._interval_one(*self._simulate_one())
        terms, reward = self._reward_one(iv, al)
        self.prev_action = a
        ret, truncated = self._accumulate_episode_one(iv, reward)
        obs = self._observe_one(iv.s, iv.st_arr, iv.tint, iv.s0, al, iv.steps)
        return obs, reward, iv.terminated, truncated, self._step_info_one(iv, sp, terms, ret, truncated)

    def _apply_action_one(self, action: np.ndarray) -> tuple[list[float], np.ndarray, tuple[float, float]]:
        """Clip the action, enter a due rock layer, set the tuning and the setpoints; returns the
        clipped action as a list and as an array (1, action_dim), and the setpoints (rad/s, N)."""
        al = [fclip(x, -1.0, 1.0) for x in action.tolist()]
        a = np.array([al])
        lo, span = self._lo1, self._span1
        sp0 = lo[0] + (al[0] + 1.0) * 0.5 * span[0]
        sp1 = lo[1] + (al[1] + 1.0) * 0.5 * span[1]
        if self._next_change.item() <= self.steps.item() * self.cfg.control_interval_s + 1e-9:
            self._formation_changes()
        if self.action_dim == 3:
            self._set_tuning(a)
        if not (math.isfinite(sp0) and math.isfinite(sp1)):
            raise ValueError("setpoints must be finite")
        self.sim.setpoints[0, 0] = sp0
        self.sim.setpoints[0, 1] = sp1
        return al, a, (sp0, sp1)

    def _simulate_one(self) -> tuple[list[float], np.ndarray, int, bool]:
        """One control interval in one compiled call (``DrillBatch._simulate``'s lines on floats);
        returns the statistics as a list and as an array, the step count and the error flag."""
        self.last_records = self.sim.advance(self._interval_steps(), rec_every=self.record_every, raise_on_error=False)
        steps = self.steps.item() + 1
        self.steps[0] = steps
        st_arr = self.sim.stats
        err = as_int64(self.sim.state[0, S.ERR].item()) != 0  # BatchSimulator.errors() != 0
        return st_arr[0].tolist(), st_arr, steps, err

    def _interval_one(self, s: list[float], st_arr: np.ndarray, steps: int, err: bool) -> IntervalOne:
        """``DrillBatch._interval`` on floats: terminated on a simulation error or a twist-off."""
        y = self.yield_n_m.item()
        tint = fmax(s[K.ST.TIME], 1e-12)
        twist_off = s[K.ST.TS_MAX] / y >= self.cfg.twist_off_fraction
        return IntervalOne(s=s, st_arr=st_arr, steps=steps, err=err, y=y, s0=self.s0.item(), tint=tint,
                           twist_off=twist_off, terminated=err or twist_off,
                           t_end=steps * self.cfg.control_interval_s)

    def _reward_one(self, iv: IntervalOne, al: list[float]) -> tuple[dict[str, float], float]:
        """``DrillBatch._reward`` on floats (``al``: the clipped action, against the previous one
        for the effort); the reward terms and their sum."""
        prev = self.prev_action[0].tolist()
        effort = 0.0
        for i, x in enumerate(al):
            d = x - prev[i]
            effort = d * d if i == 0 else effort + d * d
        stats = interval_stats_one(iv.s, {
            "s0_m": iv.s0, "bit_radius_m": self.bit_radius.item(), "eps_pa": self.eps.item(), "yield_n_m": iv.y,
            "effort_sq": effort, "action_dim": float(self.action_dim), "error": float(iv.err),
            "terminated": float(iv.terminated)})
        cfg = self.cfg
        if cfg.reward_version == 1:
            stats.update(d_speed_action=abs(al[0] - prev[0]), d_wob_action=abs(al[1] - prev[1]),
                         d_tuning_action=abs(al[2] - prev[2]) if self.action_dim == 3 else 0.0)
        try:
            terms = reward_terms_one(stats, cfg)
        except (ZeroDivisionError, OverflowError, ValueError):
            terms = {k: v.tolist()[0] for k, v in reward_terms({k: np.array([v]) for k, v in stats.items()}, cfg).items()}
        return terms, sum(terms.values())

    def _accumulate_episode_one(self, iv: IntervalOne, reward: float) -> tuple[float, bool]:
        """``DrillBatch._accumulate_episode`` on floats; returns the return so far and the
        truncation flag."""
        e, s = self.ep, iv.s
        ok = not iv.err
        for key, col, how in self._ep_folds:
            acc = e[key].item()
            new = s[col]
            if how == "first":
                v = new if acc != acc else acc
            elif how == "sum":
                v = acc + (new if ok else 0.0)
            elif not ok:
                v = acc
            elif how == "min":
                v = fmin(acc, new)
            elif how in ("max", "peak"):
                v = fmax(acc, new)
            elif how == "last":
                v = new
            else:
                raise ValueError(f"no episode fold for the reduction {how!r}")
            e[key][0] = v
        if ok and s[K.ST.ONSETS] > 0:
            if e["t_first_onset"].item() != e["t_first_onset"].item():
                e["t_first_onset"][0] = iv.t_end
            e["t_last_onset"][0] = iv.t_end
        ret = e["ret"].item() + reward
        e["ret"][0] = ret
        return ret, iv.steps >= self.max_steps and not iv.terminated

    def _observe_one(self, s: list[float], st_arr: np.ndarray, tint: float, s0: float, al: list[float],
                     steps: int) -> np.ndarray:
        """``DrillBatch._observe_step`` of a batch of one on floats (``s``: the statistics as a
        list, ``al``: the clipped action as a list); returns the observation (d,) float32."""
        if self.downhole:
            try:
                dh = [0.0] * N_DOWNHOLE
                self._dh_plan.fill_row(dh, s, tint, s0, al)
            except (ZeroDivisionError, OverflowError, ValueError):
                self._update_telemetry(st_arr)
            else:
                L = self.latency_steps
                self._dh_buf[0, steps % (L + 1)] = dh
                if steps % self.period_steps == 0:
                    self._dh_held[0] = self._dh_buf[0, (steps - L) % (L + 1)]
                    self._dh_step[0] = steps - L
        o = [0.0] * self.obs_dim
        env: dict[str, Any] = {"length_m": self.length_m.item(), "steps": steps, "max_steps": self.max_steps}
        if self.downhole:
            env["age_s"] = (steps - self._dh_step.item()) * self.cfg.control_interval_s
            o[self._dh_cols] = self._dh_held[0].tolist()
        try:
            self._plan.fill_row(o, s, tint, s0, al, env)
        except (ZeroDivisionError, OverflowError, ValueError):
            return self._observe(st_arr, slice(None), np.ones(1, dtype=bool))[0]
        if self._noisy1 and self.rng_of is not None:
            z = self._z1
            self.rng_of(0).standard_normal(out=z)
            for (col, sd), x in zip(self._noisy1, z.tolist()):
                o[col] = o[col] + sd * x
        lo, hi = -OBS_BOUND, OBS_BOUND
        # np.clip, then NaN -> 0 (a value equal to a bound is kept, as np.clip keeps it)
        return np.array([0.0 if x != x else lo if x < lo else hi if x > hi else x for x in o], dtype=np.float32)

    def _step_info_one(self, iv: IntervalOne, sp: tuple[float, float], terms: dict[str, float], ret: float,
                       truncated: bool) -> dict[str, Any]:
        """``DrillBatch._step_info`` on Python scalars (docs/env.md "Info")."""
        s, tint, y, e = iv.s, iv.tint, iv.y, self.ep
        reason = ("simulation_error" if iv.err else "twist_off" if iv.twist_off else "time_limit" if truncated else "")
        metrics = self._episode_metrics_one()
        info: dict[str, Any] = dict(metrics)
        info["t_s"] = float(iv.t_end)
        info["interval"] = {
            "rop_m_h": fmax(0.0, rop_m_h(s[K.ST.SURF_END] - s[K.ST.SURF_START], tint)),
            "stuck_fraction": s[K.ST.STUCK_TIME] / tint,
            "stick_onsets": as_int64(s[K.ST.ONSETS]),
            "bounce_area_m_s": s[K.ST.BOUNCE_AREA],
            "surface_torque_peak_n_m": s[K.ST.TS_MAX],
            "surface_power_w": fmax(0.0, s[K.ST.SURF_ENERGY] / tint),
            "hook_load_wob_n": s[K.ST.FS_INT] / tint,
            "table_speed_setpoint_rad_s": sp[0],
            "wob_setpoint_n": sp[1],
        }
        info["reward_terms"] = terms
        costs = constraint_costs(s[K.ST.TS_MAX], y, s[K.ST.STUCK_TIME], self.cfg.torque_margin)
        info["cost"] = sum(costs.values())
        info["cost_terms"] = costs
        info["termination_reason"] = reason
        summary = dict(metrics)
        summary.update({"steps": iv.steps, "duration_s": e["time"].item(), "return": ret,
                        "max_surface_torque_n_m": e["ts_max"].item(), "torsional_yield_n_m": y,
                        "min_x_m": e["x_min"].item()})
        info["episode_summary"] = summary
        return info

    def _episode_metrics_one(self) -> dict[str, Any]:
        """``DrillBatch.episode_metrics`` of a batch of one, as Python scalars."""
        e = self.ep
        time = e["time"].item()
        t = fmax(time, 1e-12)
        n_on = e["onsets"].item()
        span = e["t_last_onset"].item() - e["t_first_onset"].item()
        try:
            freq = (n_on - 1) / span if (n_on >= 2 and span > 0) else 0.0
            om_mean = e["om_int"].item() / t
            ssi = (e["om_max"].item() - e["om_min"].item()) / (2 * om_mean) if om_mean > 0 else 0.0
            ssi = ssi if math.isfinite(ssi) else 0.0
            drilled = nan_to_num(e["surf_end"].item() - e["surf_start"].item())
            area = self.bit_area.item()
            mse = interval_mse(e["f_int"].item(), e["bit_energy"].item(), drilled, t, area)
        except (ZeroDivisionError, OverflowError, ValueError):
            return {k: v.tolist()[0] for k, v in self.episode_metrics().items()}
        has = time > 0
        return {
            "stick_slip_frequency_hz": freq if has else 0.0,
            "ssi": ssi if has else 0.0,
            "stuck_fraction": e["stuck"].item() / t if has else 0.0,
            "stick_onsets": as_int64(n_on),
            "bounce_area_m_s": e["bounce"].item(),
            "rop_m_h": rop_m_h(drilled, t) if has else 0.0,
            "mse_pa": mse if has else math.inf,
            "mean_bit_speed_rad_s": om_mean if has else 0.0,
            "drilled_m": drilled,
        }
