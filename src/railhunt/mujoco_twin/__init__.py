"""MuJoCo twin of the truck, cross-validated against the reference model.

``models/truck/truck.xml`` holds the bodies (``truck``, ``wheelset1``,
``wheelset2``; flat topology), the 12 joints named like the reference DOFs
(qpos order = :data:`railhunt.model.DOF_NAMES`), a site at each end of every
suspension spring-damper and one spatial tendon per element.
:func:`build_model` writes a parameter set into it through ``mujoco.MjSpec``;
the wheel-rail forces come from :func:`railhunt.wheel_rail.wheelset_forces`
in an ``mjcb_passive`` callback (:class:`WheelRailCallback`).

Importing :mod:`railhunt` does not import this package (nor mujoco).
"""

from .callback import BACKENDS, WheelRailCallback, compiled_available
from .crossval import CrossvalResult, crossval, spring_nonlinearity
from .mjcf import TENDON_SEPARATION, truck_mjcf
from .model import INTEGRATORS, MODEL_DIR, SCENE_XML, TRUCK_XML, build_model, build_spec, params_from_model
from .simulate import (
    benchmark,
    critical_speed_mujoco,
    eigenvalues_mujoco,
    linearise_mujoco,
    simulate_mujoco,
    warnings_of,
)

__all__ = [
    "BACKENDS",
    "INTEGRATORS",
    "MODEL_DIR",
    "SCENE_XML",
    "TENDON_SEPARATION",
    "TRUCK_XML",
    "CrossvalResult",
    "WheelRailCallback",
    "benchmark",
    "build_model",
    "build_spec",
    "compiled_available",
    "critical_speed_mujoco",
    "crossval",
    "eigenvalues_mujoco",
    "linearise_mujoco",
    "params_from_model",
    "simulate_mujoco",
    "spring_nonlinearity",
    "truck_mjcf",
    "warnings_of",
]
