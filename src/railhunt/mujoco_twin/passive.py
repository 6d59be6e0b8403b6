"""The process-wide ``mjcb_passive`` pointer, shared by every railhunt twin run.

MuJoCo has one passive-force callback for the whole process. railhunt's
compiled (numba) callback keeps no state of its own: it acts only on models
whose ``railhunt_twin`` block is switched on (its first field holds
:data:`~railhunt.mujoco_twin.mjcf.MAGIC`), and reads speed, ids and
parameters from that block. So one install serves any number of models and
threads at once:

- :func:`numba_installed` counts its users: the first puts the compiled
  callback in, the last puts back what was there before;
- :func:`held_off` is for compiling a model: a foreign callback is taken out
  for the moment, but the compiled one may stay (the model being compiled has
  its block switched off, so the callback leaves it alone), and runs on other
  threads keep their forces;
- :func:`python_installed` installs the pure-Python callback, which belongs
  to one model and cannot be shared: it is refused while compiled runs go on.

Every change of the pointer is made under one lock.
"""

from __future__ import annotations

import contextlib
import threading
from typing import Any, Callable, Iterator

import mujoco

from ..errors import RailhuntError

_LOCK = threading.Lock()
_NUMBA_USERS = 0
_PREVIOUS: Any = None


def numba_users() -> int:
    """How many runs (threads or nested blocks) hold the compiled callback installed now."""
    return _NUMBA_USERS


@contextlib.contextmanager
def numba_installed() -> Iterator[None]:
    """The compiled wheel-rail callback as ``mjcb_passive`` for a ``with`` block (blocks on several threads
    may overlap or nest: the first installs it, the last puts back what was there)."""
    global _NUMBA_USERS, _PREVIOUS
    from .fast import passive_pointer

    with _LOCK:
        if _NUMBA_USERS == 0:
            _PREVIOUS = mujoco.get_mjcb_passive()
            mujoco.set_mjcb_passive(passive_pointer().ctypes)
        _NUMBA_USERS += 1
    try:
        yield
    finally:
        with _LOCK:
            _NUMBA_USERS -= 1
            if _NUMBA_USERS == 0:
                mujoco.set_mjcb_passive(_PREVIOUS)
                _PREVIOUS = None


@contextlib.contextmanager
def python_installed(fn: Callable) -> Iterator[Any]:
    """A Python ``mjcb_passive`` for a ``with`` block, which gets the previous callback (``fn`` may pass other
    models on to it); that is put back on exit.

    Raises
    ------
    RailhuntError
        While the compiled callback is installed (a Python callback would act on every model of the runs
        that use it, on every thread).
    """
    with _LOCK:
        if _NUMBA_USERS:
            raise RailhuntError("the Python wheel-rail callback cannot be installed while compiled twin runs "
                                f"use mjcb_passive ({_NUMBA_USERS} now): use backend='numba' or run it after them")
        previous = mujoco.get_mjcb_passive()
        mujoco.set_mjcb_passive(fn)
    try:
        yield previous
    finally:
        with _LOCK:
            mujoco.set_mjcb_passive(previous)


@contextlib.contextmanager
def held_off() -> Iterator[None]:
    """No foreign ``mjcb_passive`` for a ``with`` block (for compiling a model: the compiler evaluates the
    dynamics once).

    The compiled callback, if installed, stays: it leaves alone every model whose block is off, as a model
    being compiled has it, and runs on other threads go on with it. The lock is held throughout, so the
    pointer cannot change under the compiler.
    """
    with _LOCK:
        if _NUMBA_USERS:
            yield
            return
        previous = mujoco.get_mjcb_passive()
        mujoco.set_mjcb_passive(None)
        try:
            yield
        finally:
            mujoco.set_mjcb_passive(previous)
