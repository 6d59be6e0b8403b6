"""Wheel-rail forces inside MuJoCo: an ``mjcb_passive`` callback.

MuJoCo calls ``mjcb_passive`` at every evaluation of the dynamics, so under
RK4 the wheel-rail forces are re-evaluated at each of the four stages (setting
``qfrc_applied`` once per step would hold them constant over the step and
cost the integrator its order). The callback reads the wheelset states from
``MjData``, calls :func:`railhunt.wheel_rail.wheelset_forces` and adds the
generalised forces to ``qfrc_passive``.

Two backends give the same numbers:

``"python"``
    calls :func:`~railhunt.wheel_rail.wheelset_forces` on Python floats (its
    scalar path) at every stage; works for any creep law.
``"compiled"``
    a small C function (compiled once with the system C compiler against
    MuJoCo's headers, cached). With a creep law that is linear in the state
    (Kalker's linear theory), ``wheelset_forces`` without flange is exactly
    ``G(V) [q; qd]``; the 4 x 8 matrix ``G`` is read off ``wheelset_forces``
    itself at install time (as the reference model reads its matrices), and
    the C code adds ``G [q; qd]`` and the flange force of eq. (15). Used by
    ``"auto"`` when the law passes a linearity check and a compiler exists;
    tests check it against the Python backend.

Callbacks are global to the process. :meth:`WheelRailCallback.installed` sets
the callback only for the duration of a ``with`` block and restores the
previous one afterwards, also when an exception is raised. A callback acts
only on the model it was built for: the Python backend passes any other model
on to the callback that was installed before it, the compiled one leaves it
untouched and counts it (:attr:`WheelRailCallback.foreign_calls`).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Iterator

import mujoco
import numpy as np

from ..errors import RailhuntError
from ..wheel_rail import LINEAR_KALKER, CreepLaw, flange_force, wheelset_forces
from .model import params_from_model

__all__ = ["WheelRailCallback", "BACKENDS", "compiled_available"]

BACKENDS = ("auto", "python", "compiled")
WHEELSETS = ("w1", "w2")

_C_SOURCE = r"""
/* railhunt wheel-rail passive callback: Q = G [q; qd] - flange(Y), per wheelset. */
#include <math.h>
#include <mujoco/mujoco.h>

static const mjModel* g_model = 0;
static double g_G[32];
static double g_delta = 0.0, g_krail = 0.0;
static int g_qadr[2], g_vadr[2];
static long g_calls = 0, g_foreign = 0;

void rh_set(const mjModel* m, const double* G, double delta, double krail,
            int q1, int q2, int v1, int v2) {
  for (int i = 0; i < 32; i++) g_G[i] = G[i];
  g_delta = delta; g_krail = krail;
  g_qadr[0] = q1; g_qadr[1] = q2; g_vadr[0] = v1; g_vadr[1] = v2;
  g_calls = 0; g_foreign = 0;
  g_model = m;
}

void rh_clear(void) { g_model = 0; }
long rh_calls(void) { return g_calls; }
long rh_foreign(void) { return g_foreign; }

void rh_passive(const mjModel* m, mjData* d) {
  if (m != g_model || g_model == 0) { g_foreign++; return; }
  g_calls++;
  for (int w = 0; w < 2; w++) {
    const mjtNum* q = d->qpos + g_qadr[w];
    const mjtNum* v = d->qvel + g_vadr[w];
    mjtNum* f = d->qfrc_passive + g_vadr[w];
    for (int i = 0; i < 4; i++) {
      const double* r = g_G + 8 * i;
      f[i] += r[0] * q[0] + r[1] * q[1] + r[2] * q[2] + r[3] * q[3]
            + r[4] * v[0] + r[5] * v[1] + r[6] * v[2] + r[7] * v[3];
    }
    /* flange force of eq. (15), the rail's reaction on the wheelset */
    double over = q[0] - g_delta, under = q[0] + g_delta;
    f[0] -= g_krail * (0.5 * (over + fabs(over)) + 0.5 * (under - fabs(under)));
  }
}
"""

_LIB = None
_LIB_ERROR: str | None = None


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    d = Path(base) / "railhunt"
    try:
        d.mkdir(parents=True, exist_ok=True)
        if os.access(d, os.W_OK):
            return d
    except OSError:
        pass
    return Path(tempfile.gettempdir())


def _load_library():
    """Compile (once, cached by source and MuJoCo version) and load the C callback; None if impossible."""
    global _LIB, _LIB_ERROR
    if _LIB is not None or _LIB_ERROR is not None:
        return _LIB
    if os.environ.get("RAILHUNT_NO_COMPILED"):
        _LIB_ERROR = "disabled by RAILHUNT_NO_COMPILED"
        return None
    include = Path(mujoco.__file__).parent / "include"
    tag = hashlib.sha256((_C_SOURCE + mujoco.__version__).encode()).hexdigest()[:16]
    so = _cache_dir() / f"railhunt_wheelrail_{tag}.so"
    try:
        if not so.exists():
            with tempfile.TemporaryDirectory() as tmp:
                src = Path(tmp) / "wheelrail.c"
                src.write_text(_C_SOURCE)
                out = Path(tmp) / "wheelrail.so"
                cc = os.environ.get("CC", "cc")
                subprocess.run(
                    [cc, "-O2", "-shared", "-fPIC", f"-I{include}", str(src), "-o", str(out), "-lm"],
                    check=True, capture_output=True, timeout=60,
                )
                fd, part = tempfile.mkstemp(dir=so.parent, suffix=".so.part")
                os.close(fd)
                Path(part).write_bytes(out.read_bytes())  # then an atomic rename into the cache
                os.replace(part, so)
        lib = ctypes.CDLL(str(so))
    except (OSError, subprocess.SubprocessError) as exc:
        _LIB_ERROR = f"compiled callback unavailable: {exc}"
        return None
    lib.rh_set.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_double, ctypes.c_double] + [ctypes.c_int] * 4
    lib.rh_set.restype = None
    lib.rh_clear.argtypes = []
    lib.rh_clear.restype = None
    lib.rh_calls.restype = ctypes.c_long
    lib.rh_foreign.restype = ctypes.c_long
    _LIB = lib
    return lib


def compiled_available() -> bool:
    """True if the compiled callback can be built and loaded here."""
    return _load_library() is not None


def _linear_coefficients(p, V: float, law: CreepLaw):
    """``G`` (4 x 8) with ``wheelset_forces(q, qd, V, flange=False) = G [q; qd]``, or None if not linear."""
    G = np.zeros((4, 8))
    for j in range(8):
        x = [0.0] * 8
        x[j] = 1.0
        G[:, j] = wheelset_forces(x[:4], x[4:], V, p, law, flange=False)
    rng = np.random.default_rng(0)
    for _ in range(3):  # linearity check at random states of realistic size
        x = rng.normal(size=8) * np.array([1e-2, 1e-2, 1e-3, 1e-2, 1e-1, 1e-1, 1e-2, 1e-1])
        exact = np.array(wheelset_forces(list(x[:4]), list(x[4:]), V, p, law, flange=False), float)
        if not np.allclose(G @ x, exact, rtol=1e-9, atol=1e-9 * np.abs(G).max() * np.abs(x).max()):
            return None
    return G


class WheelRailCallback:
    """The wheel-rail forces of both wheelsets as an ``mjcb_passive`` callback for one model.

    Parameters
    ----------
    model : mujoco.MjModel
        Model built by :func:`railhunt.mujoco_twin.build_model`; the
        parameters are read from its ``<numeric>`` fields.
    speed_m_s : float
        Forward speed [m/s].
    law : CreepLaw
        Creep law (default Kalker's linear theory).
    backend : {"auto", "python", "compiled"}
        See the module docstring.
    flange : bool
        Include the flange force of eq. (15).
    """

    def __init__(self, model: mujoco.MjModel, speed_m_s: float, law: CreepLaw = LINEAR_KALKER,
                 backend: str = "auto", flange: bool = True):
        if backend not in BACKENDS:
            raise RailhuntError(f"callback backend {backend!r}: allowed {', '.join(BACKENDS)}")
        V = float(speed_m_s)
        if not (np.isfinite(V) and V > 0):
            raise RailhuntError(f"speed = {speed_m_s!r} m/s: must be finite and > 0")
        self.model = model
        self.speed_m_s = V
        self.law = law
        self.flange = flange
        self.params = params_from_model(model)  # plain dict of floats: fast lookups in the hot path
        try:
            self._qadr = [int(model.joint(f"Y_{w}").qposadr[0]) for w in WHEELSETS]
            self._vadr = [int(model.joint(f"Y_{w}").dofadr[0]) for w in WHEELSETS]
        except KeyError:
            raise RailhuntError("model has no joints Y_w1, Y_w2: not a railhunt truck model") from None
        self._previous = None
        self._active = False
        self.foreign_calls = 0
        self.backend = self._resolve(backend)
        self._fn = self._make_python() if self.backend == "python" else None

    # ------------------------------------------------------------------ setup
    def _resolve(self, backend: str) -> str:
        if backend == "python":
            return "python"
        G = _linear_coefficients(self.params, self.speed_m_s, self.law)
        lib = _load_library()
        if G is None or lib is None:
            if backend == "compiled":
                why = "the creep law is not linear in the state" if G is None else _LIB_ERROR
                raise RailhuntError(f"compiled wheel-rail callback not possible: {why}")
            return "python"
        self._G = np.ascontiguousarray(G)
        self._lib = lib
        return "compiled"

    def _make_python(self):
        model = self.model
        p = self.params
        V = self.speed_m_s
        law = self.law
        flange = self.flange
        (q1, q2), (v1, v2) = self._qadr, self._vadr
        me = self

        def passive(m, d):
            if m is not model:
                me.foreign_calls += 1
                prev = me._previous
                if callable(prev):
                    prev(m, d)
                return
            qp = d.qpos.tolist()
            qv = d.qvel.tolist()
            f = d.qfrc_passive
            for qa, va in ((q1, v1), (q2, v2)):
                QY, Qpsi, QZ, Qphi = wheelset_forces(qp[qa:qa + 4], qv[va:va + 4], V, p, law, flange)
                f[va] += QY
                f[va + 1] += Qpsi
                f[va + 2] += QZ
                f[va + 3] += Qphi

        return passive

    # ---------------------------------------------------------------- install
    @contextlib.contextmanager
    def installed(self) -> Iterator["WheelRailCallback"]:
        """Install as ``mjcb_passive`` for a ``with`` block; restore the previous callback on exit."""
        if self._active:
            raise RailhuntError("this wheel-rail callback is already installed")
        self._previous = mujoco.get_mjcb_passive()
        self._active = True
        try:
            if self.backend == "compiled":
                lib = self._lib
                lib.rh_set(
                    ctypes.c_void_p(self.model._address),
                    self._G.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                    self.params["delta"], self.params["K_rail"] if self.flange else 0.0,
                    self._qadr[0], self._qadr[1], self._vadr[0], self._vadr[1],
                )
                mujoco.set_mjcb_passive(lib.rh_passive)
            else:
                mujoco.set_mjcb_passive(self._fn)
            yield self
        finally:
            if self.backend == "compiled":
                self.foreign_calls += int(self._lib.rh_foreign())
                self._lib.rh_clear()
            mujoco.set_mjcb_passive(self._previous)
            self._previous = None
            self._active = False

    def forces(self, qpos, qvel) -> np.ndarray:
        """Generalised wheel-rail forces (nv,) at a state, computed as the active backend does."""
        nv = self.model.nv
        out = np.zeros(nv)
        qpos = np.asarray(qpos, float)
        qvel = np.asarray(qvel, float)
        for qa, va in zip(self._qadr, self._vadr):
            if self.backend == "compiled":
                x = np.concatenate([qpos[qa:qa + 4], qvel[va:va + 4]])
                Q = self._G @ x
                Q[0] -= flange_force(qpos[qa], self.params) if self.flange else 0.0
            else:
                Q = wheelset_forces(qpos[qa:qa + 4].tolist(), qvel[va:va + 4].tolist(), self.speed_m_s,
                                    self.params, self.law, self.flange)
            out[va:va + 4] += Q
        return out
