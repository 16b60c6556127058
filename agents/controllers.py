"""Classical, rule-based drilling controllers as policies.

* :class:`StickSlipMitigation`: the field practice for stick-slip seen at surface (raise the
  rotary speed, ease the WOB while the torque swings; otherwise creep the WOB back up for ROP),
  using only what a rig measures (``"surface"`` observations suffice).
* :class:`StartupRule`: spin up on a light bit until it cuts steadily, then load it.
* :class:`SoftTorque`: soft-torque top-drive control (Runia et al. 2013; Kyllingstad and
  Nessjoen 2009, SPE 119660): the measured surface torque's deviation from its running mean
  is fed back into the speed command, so that the top drive gives way to torque fluctuations;
  a setpoint policy on the env's (stiff) top drive, at the 1 s control interval.
* Soft-speed (impedance-matched PI) top-drive control is a property of the surface boundary,
  not a setpoint policy: evaluate it with the env keyword ``top_drive_mode="pi"``
  (docs/model.md Eq. M14) and any setpoint policy, e.g. ``nominal``.
"""

from __future__ import annotations

import math

import numpy as np

from drill_env.envs.config import EnvConfig
from drill_env.envs.observations import observation_rows, resolve_scale

from .base import SetpointMap, obs_index

__all__ = ["StickSlipMitigation", "StartupRule", "SoftTorque"]


class StickSlipMitigation:
    """Surface-torque rule: a driller's stick-slip mitigation procedure.

    Each control interval it reads the surface-torque swing
    ``(peak - min) / (2 mean)`` (the surface analogue of the stick-slip severity). Above
    ``threshold`` it raises the table-speed setpoint by ``speed_step_rad_s`` and lowers the WOB
    by ``wob_step_n``; below it, after ``calm_steps`` calm intervals it adds ``wob_step_n``
    back (chasing ROP) up to ``wob_max_n``. Setpoints start at ``start_*``.

    Args are in physical units (rad/s, N); see the attributes of the same names.
    """

    name = "stick_slip_mitigation"
    description = ("raises the table speed and eases the WOB while the surface torque swings, "
                   "creeps the WOB back up when calm (surface measurements only).")

    def __init__(
        self,
        start_table_speed_rad_s: float = math.pi,
        start_wob_n: float = 40e3,
        threshold: float = 0.3,
        speed_step_rad_s: float = 0.5,
        wob_step_n: float = 5e3,
        calm_steps: int = 10,
        wob_max_n: float = 60e3,
    ) -> None:
        self.start = (float(start_table_speed_rad_s), float(start_wob_n))
        self.threshold = float(threshold)
        self.speed_step = float(speed_step_rad_s)
        self.wob_step = float(wob_step_n)
        self.calm_steps = int(calm_steps)
        self.wob_max = float(wob_max_n)
        self._map: SetpointMap | None = None

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        self._map = SetpointMap.from_config(config)
        mode = config.observation_mode
        self._i_mean = obs_index(mode, "surface_torque_mean")
        self._i_peak = obs_index(mode, "surface_torque_peak")
        self._i_min = obs_index(mode, "surface_torque_min")
        self._i_time = obs_index(mode, "time_fraction")
        self._speed = np.full(n_envs, self.start[0])
        self._wob = np.full(n_envs, self.start[1])
        self._calm = np.zeros(n_envs, dtype=int)
        self._lo = (config.table_speed_range_rad_s[0], config.wob_range_n[0])
        self._hi = (config.table_speed_range_rad_s[1], min(config.wob_range_n[1], self.wob_max))

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self._map is None:
            raise RuntimeError(f"{self.name}: call reset(n_envs, config) before act()")
        obs = np.asarray(obs, dtype=float)
        new_episode = obs[:, self._i_time] <= 0.0
        self._speed[new_episode] = self.start[0]
        self._wob[new_episode] = self.start[1]
        self._calm[new_episode] = 0
        mean = np.maximum(np.abs(obs[:, self._i_mean]), 1e-6)
        swing = (obs[:, self._i_peak] - obs[:, self._i_min]) / (2.0 * mean)
        bad = (swing > self.threshold) & ~new_episode
        self._speed[bad] += self.speed_step
        self._wob[bad] -= self.wob_step
        self._calm[bad] = 0
        self._calm[~bad] += 1
        creep = self._calm >= self.calm_steps
        self._wob[creep] += self.wob_step
        self._calm[creep] = 0
        np.clip(self._speed, self._lo[0], self._hi[0], out=self._speed)
        np.clip(self._wob, self._lo[1], self._hi[1], out=self._wob)
        return self._map.to_action(self._speed, self._wob)


class StartupRule:
    """Closed-loop start-up: establish rotation on a light bit, then load it.

    The driller's sequence against start-up stick-slip: turn at ``spin_table_speed_rad_s`` with
    the light ``spin_wob_n`` until the bit is seen to cut steadily (the ROP reading above
    ``rop_on_fraction`` of the reference ROP and the surface-torque swing below ``threshold``
    for ``settle_steps`` intervals), then go to ``drill_table_speed_rad_s`` and ``drill_wob_n``.
    If the torque swings again while drilling it returns to the light-bit phase. Surface
    measurements only. Physical units (rad/s, N).
    """

    name = "startup_rule"
    description = "spins up on a light bit until it cuts steadily, then applies the drilling setpoints (surface only)."

    def __init__(
        self,
        spin_table_speed_rad_s: float = 4 * math.pi / 3,
        spin_wob_n: float = 15e3,
        drill_table_speed_rad_s: float = 7 * math.pi / 3,
        drill_wob_n: float = 70e3,
        threshold: float = 0.3,
        rop_on_fraction: float = 0.05,
        settle_steps: int = 5,
    ) -> None:
        self.spin = (float(spin_table_speed_rad_s), float(spin_wob_n))
        self.drill = (float(drill_table_speed_rad_s), float(drill_wob_n))
        self.threshold = float(threshold)
        self.rop_on = float(rop_on_fraction)
        self.settle_steps = int(settle_steps)
        self._map: SetpointMap | None = None

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        self._map = SetpointMap.from_config(config)
        mode = config.observation_mode
        self._i = {k: obs_index(mode, k) for k in ("surface_torque_mean", "surface_torque_peak", "surface_torque_min",
                                                   "rop", "time_fraction")}
        self._calm = np.zeros(n_envs, dtype=int)
        self._drilling = np.zeros(n_envs, dtype=bool)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self._map is None:
            raise RuntimeError(f"{self.name}: call reset(n_envs, config) before act()")
        obs = np.asarray(obs, dtype=float)
        i = self._i
        new_episode = obs[:, i["time_fraction"]] <= 0.0
        self._calm[new_episode] = 0
        self._drilling[new_episode] = False
        mean = np.maximum(np.abs(obs[:, i["surface_torque_mean"]]), 1e-6)
        swing = (obs[:, i["surface_torque_peak"]] - obs[:, i["surface_torque_min"]]) / (2.0 * mean)
        calm = (swing < self.threshold) & (obs[:, i["rop"]] > self.rop_on) & ~new_episode
        self._calm = np.where(calm, self._calm + 1, 0)
        self._drilling |= self._calm >= self.settle_steps
        self._drilling &= ~((swing >= self.threshold) & ~new_episode)
        speed = np.where(self._drilling, self.drill[0], self.spin[0])
        wob = np.where(self._drilling, self.drill[1], self.spin[1])
        return self._map.to_action(speed, wob)


class SoftTorque:
    """Soft-torque top-drive control: the speed command gives way to surface-torque fluctuations.

    Field soft-torque systems (Shell's Soft Torque Rotary System, Runia et al. 2013, SPE 163548;
    NOV SoftTorque; Kyllingstad and Nessjoen 2009, "A new stick-slip prevention system", SPE
    119660, set them against the impedance-matched speed loop that is the env's soft-speed mode)
    add a high-pass filtered surface-torque signal to the top drive's speed reference: when the torque rises (the string winds up as
    the bit slows) the top drive slows, when it falls the top drive speeds up, so the string's
    torsional waves are absorbed at the surface instead of reflected.

    Here it is a setpoint policy on the env's own top drive (its stiff PI speed loop, so
    kernel and simulator stay as they are). At every control interval it reads the interval's
    mean surface torque ``T`` (observation ``surface_torque_mean`` times its scale in the
    observation table, N m), its high-pass part ``d = T - m`` against
    the running mean ``m`` of the previous intervals (exponential, time constant
    ``filter_steps`` intervals: ``m <- m + d / filter_steps`` after the command), and commands::

        table speed = table_speed_rad_s - gain_rad_s_per_kn_m x d / 1000   (rad/s, d in N m)
        WOB         = wob_n

    clipped to the action box (and then to the top drive's acceleration limit by the env). At
    the start of an episode (``time_fraction`` 0) ``m`` is set to ``T`` and the command is the
    base speed. ``gain_rad_s_per_kn_m = 0`` is the constant setpoint (``table_speed_rad_s``,
    ``wob_n``) on the stiff top drive.

    Control rate: the env's control interval is 1 s, while field systems act every few
    milliseconds. The stick-slip period of long strings (3000-7000 m) is about 10-15 s, so a
    1 Hz rule that sees the interval's mean torque (up to 1.5 s of lag, 35-55 degrees of phase
    at those periods) can still act against the torsional cycle: a fair, field-like baseline
    for a surface-only policy at this interval, though weaker than a soft-torque loop inside
    the drive. Surface measurements only. Physical units (rad/s, N, rad/s per kN m).
    """

    name = "soft_torque"
    description = ("soft-torque top-drive control at 1 Hz: the speed command drops by gain x the surface torque's "
                   "rise over its running mean (high-pass), around a base speed, at a fixed WOB (surface only).")

    def __init__(
        self,
        table_speed_rad_s: float = math.pi,
        wob_n: float = 40e3,
        gain_rad_s_per_kn_m: float = 0.5,
        filter_steps: float = 10.0,
    ) -> None:
        if not (gain_rad_s_per_kn_m >= 0 and math.isfinite(gain_rad_s_per_kn_m)):
            raise ValueError(f"gain_rad_s_per_kn_m must be finite and >= 0, got {gain_rad_s_per_kn_m!r}")
        if not filter_steps >= 1:
            raise ValueError(f"filter_steps must be >= 1 (control intervals), got {filter_steps!r}")
        self.table_speed_rad_s = float(table_speed_rad_s)
        self.wob_n = float(wob_n)
        self.gain = float(gain_rad_s_per_kn_m)
        self.filter_steps = float(filter_steps)
        self._map: SetpointMap | None = None

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        self._map = SetpointMap.from_config(config)
        mode = config.observation_mode
        self._i_mean = obs_index(mode, "surface_torque_mean")
        self._i_time = obs_index(mode, "time_fraction")
        row = next(o for o in observation_rows(mode) if o.name == "surface_torque_mean")
        self._torque_scale = float(resolve_scale(row, config))
        self._running = np.zeros(n_envs)

    def speed_command(self, torque_n_m: np.ndarray, new_episode: np.ndarray) -> np.ndarray:
        """The table-speed command (rad/s, before clipping) for the intervals' mean surface
        torques (N m), and the running-mean update; ``new_episode`` restarts the mean."""
        torque_n_m = np.asarray(torque_n_m, dtype=float)
        self._running = np.where(new_episode, torque_n_m, self._running)
        dev = torque_n_m - self._running
        self._running = self._running + dev / self.filter_steps
        return self.table_speed_rad_s - self.gain * dev / 1e3

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self._map is None:
            raise RuntimeError(f"{self.name}: call reset(n_envs, config) before act()")
        obs = np.asarray(obs, dtype=float)
        new_episode = obs[:, self._i_time] <= 0.0
        speed = self.speed_command(obs[:, self._i_mean] * self._torque_scale, new_episode)
        return self._map.to_action(speed, np.full(obs.shape[0], self.wob_n))
