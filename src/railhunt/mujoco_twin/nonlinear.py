"""The twin's nonlinear critical speed by the steps method (the reference's :func:`railhunt.analysis.steps_method`).

The same procedure and criterion as the reference model's steps method, run
on MuJoCo: start hunting at the highest speed from a lateral disturbance of
the first wheelset, lower the speed in steps, each run starting from the end
state of the last hunting one (MuJoCo's whole state: the axles' spin rates
scaled to the new speed), and call a step "hunting" when the peak ``|Y|`` of
the first wheelset over its last window is above the threshold and at least
``sustain`` times the peak of the window before; bisect between the last
hunting and the first quiet step. So the two engines' nonlinear critical
speeds compare like with like, on the cone or on profiles (where the twin's
own contact search decides where hunting survives).
"""

from __future__ import annotations

import math
import time
from typing import Any

import mujoco
import numpy as np

from ..errors import RailhuntError
from ..parameters import ParameterSet
from ..vehicles import Vehicle, load_vehicle
from ..wheel_rail import LINEAR_KALKER, CreepLaw
from .callback import WheelRailCallback, spin_joint_addresses, write_block
from .model import build_model, model_parameters
from .simulate import _check_derailment, reference_addresses, state_to_data

__all__ = ["steps_method_mujoco", "first_jump_shift"]


class _Runner:
    """One twin model and data stepped at changing speeds (the callback's speed in the model's block)."""

    def __init__(self, p, veh: Vehicle, law: CreepLaw, dt: float, axle_spin: str | None = None):
        self.veh = veh
        self.m = build_model(p, dt=dt, vehicle=veh, axle_spin=axle_spin)
        self.d = mujoco.MjData(self.m)
        self.law = law
        self.dt = dt
        qa, va = reference_addresses(self.m, veh)
        self.iy = int(qa[veh.dof_names.index(f"Y_{veh.wheelsets[0].name}")])
        self.spin = spin_joint_addresses(self.m)[1]
        self.V = 0.0  # [m/s], set by start()

    def start(self, x0, V: float) -> None:
        state_to_data(self.m, self.d, x0, V, self.veh)
        self.V = V

    def set_speed(self, V: float) -> None:
        """A new speed: the axles' spin rates scaled with it (the rolling state at the new speed)."""
        self.d.qvel[self.spin] *= V / self.V
        self.V = V

    def run(self, T: float, window: float) -> tuple[float, float]:
        """``T`` [s] at the current speed: ``(peak |Y| in the last window, its ratio to the window before)``."""
        m, d = self.m, self.d
        n_w = int(math.ceil(window / self.dt))
        n = max(int(math.ceil(T / self.dt)) - 2 * n_w, 0)
        cb = WheelRailCallback(m, self.V, law=self.law)
        peaks = []
        with cb.installed():
            write_block(m, self.V)
            if n:
                self._steps(n)
            for _ in range(2):
                peak = 0.0
                for _k in range(n_w):
                    self._steps(1)
                    peak = max(peak, abs(float(d.qpos[self.iy])))
                peaks.append(peak)
        if not np.all(np.isfinite(d.qpos)) or not np.all(np.isfinite(d.qvel)):
            raise RailhuntError(f"the twin's run at {self.V * 3.6:.1f} km/h diverged; lower dt")
        return peaks[1], peaks[1] / max(peaks[0], 1e-300)

    def _steps(self, n: int) -> None:
        mujoco.mj_step(self.m, self.d, nstep=n)
        if self.m.nuserdata and self.d.userdata[0] != 0.0:
            _check_derailment(self.m, self.d, self.veh)

    def _snapshot(self) -> tuple[np.ndarray, float]:
        spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        buf = np.empty(mujoco.mj_stateSize(self.m, spec))
        mujoco.mj_getState(self.m, self.d, buf, spec)
        return buf, float(self.V)

    def restore(self, snap: tuple[np.ndarray, float]) -> None:
        buf, V = snap
        mujoco.mj_setState(self.m, self.d, buf, int(mujoco.mjtState.mjSTATE_FULLPHYSICS))
        self.V = V


def _settled_run(r: "_Runner", run_s: float, window_s: float, threshold: float, sustain: float):
    """``r.run`` at its speed under the reference's rule for a step
    (:func:`railhunt.analysis.bifurcation.run_until_settled`): ``(peak, ratio)``."""
    from ..analysis.bifurcation import run_until_settled

    return run_until_settled(lambda: r.run(run_s, window_s), threshold, sustain)


def first_jump_shift(params, vehicle) -> float | None:
    """The smallest shift [m] at which the main contact of the twin's own rigid sweep jumps (its position on the
    right wheel moves by more than the split rule's :data:`~railhunt.mujoco_twin.profile_setup.JUMP_MIN` between
    neighbouring shifts); None on the cone or without a jump."""
    from .model import profile_info
    from .profile_setup import JUMP_MIN

    info = profile_info(params, vehicle)
    if info is None:
        return None
    Y, u = np.asarray(info.sweep["Y"]), np.asarray(info.sweep["u"])
    big = np.flatnonzero(np.abs(np.diff(u)) > JUMP_MIN)
    if big.size == 0:
        return None
    return float(np.min(np.minimum(np.abs(Y[big]), np.abs(Y[big + 1]))))


def steps_method_mujoco(
    params: ParameterSet | None,
    speed_range_m_s: tuple[float, float],
    vehicle: "Vehicle | str | None" = None,
    law: CreepLaw = LINEAR_KALKER,
    step_m_s: float = 0.5,
    run_s: float = 12.0,
    window_s: float = 4.0,
    threshold_m: float | None = None,
    disturbance_m: float = 8e-3,
    dt: float = 1e-3,
    refine: int = 3,
    sustain: float = 0.998,
    axle_spin: str | None = None,
):
    """The twin's nonlinear critical speed by the steps method (module docstring).

    Parameters
    ----------
    params : ParameterSet or None
        Parameters (None: the vehicle's set).
    speed_range_m_s : (float, float)
        Lowest and highest speed [m/s]; hunting must be found at the highest.
    vehicle, law
        The vehicle (its contact: the cone or profiles) and the creep law.
    step_m_s, run_s, window_s, threshold_m, disturbance_m, refine, sustain
        As for :func:`railhunt.analysis.steps_method` [m/s, s, s, m, m, -, -].
    dt : float
        MuJoCo's RK4 step [s].
    threshold_m : float, optional
        [m]; None: the reference's rule (:func:`railhunt.analysis.bifurcation.default_threshold`) on the twin's own
        rigid sweep (:func:`first_jump_shift`).
    axle_spin : {"held", "free"}, optional
        The twin's axle spin model (:data:`railhunt.mujoco_twin.model.AXLE_SPINS`; default: held on profiles, free
        on the cone).

    Returns
    -------
    railhunt.analysis.bifurcation.MethodResult
        ``"steps"``, its ``critical_speed_m_s`` [m/s] (None on failure), settings and the visited speeds and amplitudes.
    """
    from ..analysis.bifurcation import (MethodResult, _is_hunting, _steps_settings, run_until_settled,
                                        threshold_for_jump)

    t0 = time.perf_counter()
    veh = load_vehicle(vehicle)
    p = model_parameters(params, veh)
    lo, hi = (float(v) for v in speed_range_m_s)
    if threshold_m is None:
        threshold_m = threshold_for_jump(first_jump_shift(p, veh))
    settings = {**_steps_settings(step_m_s, run_s, window_s, threshold_m, disturbance_m, sustain), "engine": "mujoco",
                "dt_s": dt}
    r = _Runner(p, veh, law, dt, axle_spin)
    x0 = np.zeros(len(veh.state_names))
    x0[veh.state_names.index(f"Y_{veh.wheelsets[0].name}")] = disturbance_m
    V = hi
    r.start(x0, V)
    # the top speed: a run twice as long, then the reference's rule of every step
    amp, ratio = run_until_settled(lambda: r.run(run_s, window_s), threshold_m, sustain,
                                   first=r.run(2 * run_s, window_s))
    if not _is_hunting(amp, ratio, threshold_m, sustain):
        return MethodResult("steps", None, settings, time.perf_counter() - t0,
                            {"failure": f"no hunting at the highest speed {hi * 3.6:g} km/h"})
    speeds, amps = [V], [amp]
    last = (V, r._snapshot())
    quiet_at = None
    while V - step_m_s >= lo:
        V -= step_m_s
        r.restore(last[1])
        r.set_speed(V)
        amp, ratio = _settled_run(r, run_s, window_s, threshold_m, sustain)
        speeds.append(V)
        amps.append(amp)
        if not _is_hunting(amp, ratio, threshold_m, sustain):
            quiet_at = V
            break
        last = (V, r._snapshot())
    extra: dict[str, Any] = {"speed_km_h": [s * 3.6 for s in speeds], "amplitude_m": amps}
    if quiet_at is None:
        return MethodResult("steps", None, settings, time.perf_counter() - t0,
                            {"failure": f"still hunting at the lowest speed {lo * 3.6:g} km/h", **extra})
    a, b = quiet_at, last[0]
    snap = last[1]
    for _ in range(refine):
        mid = 0.5 * (a + b)
        r.restore(snap)
        r.set_speed(mid)
        amp, ratio = _settled_run(r, run_s, window_s, threshold_m, sustain)
        if not _is_hunting(amp, ratio, threshold_m, sustain):
            a = mid
        else:
            b, snap = mid, r._snapshot()
    return MethodResult("steps", b, settings, time.perf_counter() - t0, {**extra, "resolution_km_h": (b - a) * 3.6})
