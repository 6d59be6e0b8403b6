"""Choose the OpenGL backend for offscreen rendering, before ``mujoco`` is imported.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, and a
backend whose library is missing makes ``import mujoco`` itself fail (with
``MUJOCO_GL=osmesa`` and no libOSMesa, for instance). So the choice is made
here, by trying each candidate in a *subprocess* (import mujoco, create a
tiny offscreen context, render one frame, close it), and only then set in
this process:

1. ``MUJOCO_GL`` set by the user: honoured as it is (not probed).
2. ``mujoco`` already imported with ``MUJOCO_GL`` unset (its default, GLFW,
   needs a display): if there is no display, the candidates are probed as
   below and the working one is bound into mujoco's renderer
   (``mujoco.rendering.classic.gl_context.GLContext``), provided PyOpenGL
   has not been imported yet; otherwise nothing is changed and rendering
   errors are reported later with a hint. Never an error here.
3. Otherwise, on Linux: EGL first (GPU or Mesa llvmpipe, no display needed),
   then OSMesa (pure software). The first that renders is written into
   ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) of this process.
4. None works: :class:`~railhunt.errors.RailhuntError` with one line saying
   what to install.

On macOS and Windows MuJoCo's own default (CGL, WGL/GLFW) is kept.

``RAILHUNT_GL_BACKENDS`` (comma-separated, default ``egl,osmesa``) replaces
the list of candidates; the tests use it to force the no-backend path.

This module does not import mujoco.
"""

from __future__ import annotations

import os
import subprocess
import sys

from ..errors import RailhuntError

__all__ = ["ensure_gl_backend", "probe_backend", "DEFAULT_CANDIDATES", "INSTALL_HINT"]

DEFAULT_CANDIDATES = ("egl", "osmesa")
INSTALL_HINT = (
    "install EGL (Debian/Ubuntu: apt install libegl1 libgl1-mesa-dri) or OSMesa (apt install libosmesa6), "
    "or set MUJOCO_GL to a backend that works here"
)

_PROBE = r"""
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><light pos="0 0 2"/><geom size=".1"/></worldbody></mujoco>')
d = mujoco.MjData(m)
r = mujoco.Renderer(m, 16, 16)
try:
    mujoco.mj_forward(m, d)
    r.update_scene(d)
    img = r.render()
    assert img.shape == (16, 16, 3) and img.any(), "blank frame"
finally:
    r.close()
print("ok")
"""

_chosen: str | None = None


def probe_backend(name: str, timeout: float = 60.0) -> tuple[bool, str]:
    """Try backend ``name`` in a subprocess; return ``(works, reason)``."""
    env = dict(os.environ, MUJOCO_GL=name, PYOPENGL_PLATFORM=name)
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return False, f"timed out after {timeout:g} s"
    except OSError as exc:  # pragma: no cover - no interpreter?
        return False, str(exc)
    if proc.returncode == 0 and proc.stdout.strip().endswith("ok"):
        return True, "ok"
    lines = [ln.strip() for ln in (proc.stderr or proc.stdout).splitlines() if ln.strip()]
    return False, (lines[-1] if lines else f"exit status {proc.returncode}")[:160]


def _candidates() -> tuple[str, ...]:
    raw = os.environ.get("RAILHUNT_GL_BACKENDS")
    if raw is None:
        return DEFAULT_CANDIDATES
    return tuple(c.strip().lower() for c in raw.split(",") if c.strip())


def ensure_gl_backend() -> str | None:
    """Make sure MuJoCo will render offscreen; return the backend name.

    Call it before anything imports ``mujoco`` (``railhunt render`` does so
    first). Idempotent: the probe runs once per process.

    Returns
    -------
    str or None
        The value of ``MUJOCO_GL`` now in effect, or None where MuJoCo's
        platform default is used (macOS, Windows, or mujoco imported before
        with ``MUJOCO_GL`` unset).

    Raises
    ------
    RailhuntError
        No candidate backend renders here (the message says what to install).
    """
    global _chosen
    user = os.environ.get("MUJOCO_GL")
    if user:
        return user.strip().lower()
    if _chosen is not None:
        return _chosen
    if not sys.platform.startswith("linux"):
        return None
    if "mujoco" in sys.modules:
        return _rebind_imported_mujoco()
    failures = []
    for name in _candidates():
        ok, reason = probe_backend(name)
        if ok:
            os.environ["MUJOCO_GL"] = name
            os.environ["PYOPENGL_PLATFORM"] = name
            _chosen = name
            return name
        failures.append(f"{name}: {reason}")
    tried = "; ".join(failures) if failures else "no candidates (RAILHUNT_GL_BACKENDS is empty)"
    raise RailhuntError(f"no OpenGL backend for offscreen rendering ({tried}); {INSTALL_HINT}")


def _rebind_imported_mujoco() -> str | None:
    """mujoco was imported with MUJOCO_GL unset: switch its renderer to a headless backend if safe."""
    global _chosen
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "OpenGL" in sys.modules:
        return None
    for name in _candidates():
        if name not in DEFAULT_CANDIDATES or not probe_backend(name)[0]:
            continue
        try:
            import importlib

            os.environ["PYOPENGL_PLATFORM"] = name
            cls = importlib.import_module(f"mujoco.{name}").GLContext
            from mujoco.rendering.classic import gl_context

            gl_context.GLContext = cls
        except Exception:  # mujoco internals moved: leave it as it is
            return None
        os.environ["MUJOCO_GL"] = name
        _chosen = name
        return name
    return None


def import_mujoco():
    """``import mujoco`` after :func:`ensure_gl_backend`, as a one-line error if it fails."""
    backend = ensure_gl_backend()
    try:
        import mujoco
    except Exception as exc:  # a bad MUJOCO_GL makes the import itself fail
        msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise RailhuntError(
            f"import mujoco failed with MUJOCO_GL={backend!r} ({type(exc).__name__}: {msg}); {INSTALL_HINT}"
        ) from None
    return mujoco
