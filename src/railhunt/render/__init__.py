"""Rendered videos of the truck: offscreen MuJoCo rendering of a recorded run.

>>> from railhunt import render, simulate
>>> render.ensure_gl_backend()                      # doctest: +SKIP
'egl'
>>> r = simulate(speed_m_s=25.0, duration=6.0, initial={"Y_w1": 0.003})
>>> render.render_response(r, "hunting.mp4")       # doctest: +SKIP

Layers: :mod:`~railhunt.render.backend` (pick MUJOCO_GL before mujoco is
imported), :mod:`~railhunt.render.scene` (``models/truck/scene.xml``, posing
a frame), :mod:`~railhunt.render.overlay` (text and the ``Y_w1`` trace),
:mod:`~railhunt.render.video` (mp4/GIF through mediapy, progress bar),
:mod:`~railhunt.render.core` (:func:`render_response`,
:func:`render_simulation`, :func:`benchmark`).

Importing this package does not import mujoco: :func:`ensure_gl_backend` must
be able to choose the backend first.
"""

from .backend import ensure_gl_backend, probe_backend
from .core import benchmark, check_render_options, default_exaggeration, render_response, render_simulation
from .scene import CAMERAS, SCENE_PATH
from .video import VIDEO_SUFFIXES

__all__ = [
    "CAMERAS",
    "SCENE_PATH",
    "VIDEO_SUFFIXES",
    "benchmark",
    "check_render_options",
    "default_exaggeration",
    "ensure_gl_backend",
    "probe_backend",
    "render_response",
    "render_simulation",
]
