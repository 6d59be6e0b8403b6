"""Bodies, degrees of freedom and the suspension elements of the truck.

This module is the single description of the truck's topology. The reference
model builds its stiffness and damping matrices from :func:`spring_elements`
(``K = sum k g g^T``, hence symmetric: action equals reaction), and the MuJoCo
twin puts a site at each attachment point and a spatial tendon between them.

Frame: x forward, y left, z up, origin at the truck centre at the height of the
wheelset centres (axle height), moving with the vehicle at speed V. Wheelset 1
(leading) at x = +L_b, wheelset 2 at x = -L_b.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

__all__ = [
    "BODIES",
    "DOFS_PER_BODY",
    "DOF_NAMES",
    "STATE_NAMES",
    "N_DOF",
    "SpringElement",
    "body_origin",
    "spring_elements",
    "point_jacobian",
    "elongation_jacobian",
    "dof_index",
]

#: Moving bodies, in state order.
BODIES = ("t", "w1", "w2")
#: Generalised coordinates of each body, in state order.
DOFS_PER_BODY = ("Y", "psi", "Z", "phi")
#: The 12 generalised coordinates: ``Y_t, psi_t, Z_t, phi_t, Y_w1, ...``.
DOF_NAMES = tuple(f"{d}_{b}" for b in BODIES for d in DOFS_PER_BODY)
N_DOF = len(DOF_NAMES)
#: The 24 states: the coordinates, then their rates (``Yd_t`` ...).
STATE_NAMES = DOF_NAMES + tuple(f"{d}d_{b}" for b in BODIES for d in DOFS_PER_BODY)


def dof_index(name: str) -> int:
    """Index of a coordinate name such as ``"Y_w1"`` in the state vector."""
    return DOF_NAMES.index(name)


def body_origin(body: str, p: Mapping[str, float]) -> np.ndarray:
    """Position [m] of a body's centre of mass in the truck frame at rest.

    ``"ground"`` is the (fixed) car body / track reference at the origin.
    """
    if body == "t":
        return np.array([0.0, 0.0, p["h_t"]])
    if body == "w1":
        return np.array([p["L_b"], 0.0, 0.0])
    if body == "w2":
        return np.array([-p["L_b"], 0.0, 0.0])
    if body == "ground":
        return np.zeros(3)
    raise KeyError(body)


@dataclass(frozen=True)
class SpringElement:
    """A linear spring and viscous damper in parallel, acting along one axis.

    Parameters
    ----------
    name : str
        Unique name, e.g. ``"primary_lateral_w1_left"``; used for MuJoCo
        sites and tendons too.
    stiffness_key, damping_key : str
        Parameter keys of its stiffness [N/m] and damping [N s/m].
    body_a, body_b : str
        The two bodies (``"ground"`` is the fixed car body).
    point : tuple of 3
        Attachment point [m] in the truck frame at rest (both ends coincide:
        the element is a zero-length bushing along ``axis``).
    axis : int
        0, 1 or 2 for x, y, z: the direction of action.
    """

    name: str
    stiffness_key: str
    damping_key: str
    body_a: str
    body_b: str
    point: tuple[float, float, float]
    axis: int


def spring_elements(p: Mapping[str, float]) -> list[SpringElement]:
    """The suspension of the truck (the springs and dampers of eqs. (9)-(14)).

    Primary suspension, between the truck frame and each wheelset, at the axle
    boxes ``(+-L_b, +-d_p, 0)``: one longitudinal (``K_px, C_px``), one
    lateral (``K_py, C_py``) and one vertical (``K_pz, C_pz``) element per
    axle box, so that a wheelset sees ``2 K_py`` laterally,
    ``2 K_px d_p^2`` in yaw and ``2 K_pz d_p^2`` in roll.

    Secondary suspension, between the truck frame and the fixed car body, at
    ``(0, +-b_2, h_T)``: one longitudinal (``K_sx, C_sx``) and one lateral
    (``K_sy, C_sy``) element per side (yaw stiffness ``2 K_sx b_2^2``).
    """
    elems: list[SpringElement] = []
    side_names = {1.0: "left", -1.0: "right"}
    axis_names = ("longitudinal", "lateral", "vertical")
    for w, xw in (("w1", p["L_b"]), ("w2", -p["L_b"])):
        for s in (1.0, -1.0):
            pt = (xw, s * p["d_p"], 0.0)
            for axis, (k, c) in enumerate((("K_px", "C_px"), ("K_py", "C_py"), ("K_pz", "C_pz"))):
                elems.append(
                    SpringElement(f"primary_{axis_names[axis]}_{w}_{side_names[s]}", k, c, "t", w, pt, axis)
                )
    for s in (1.0, -1.0):
        pt = (0.0, s * p["b_2"], p["h_T"])
        for axis, (k, c) in ((0, ("K_sx", "C_sx")), (1, ("K_sy", "C_sy"))):
            elems.append(
                SpringElement(f"secondary_{axis_names[axis]}_{side_names[s]}", k, c, "ground", "t", pt, axis)
            )
    return elems


def point_jacobian(body: str, point, axis: int, p: Mapping[str, float]) -> np.ndarray:
    """Row ``g`` with ``u = g . q``: small displacement of a body point along an axis.

    For a body with coordinates ``(Y, psi, Z, phi)`` and a point at ``r``
    from its centre of mass, the small displacement is
    ``(-psi r_y, Y + psi r_x - phi r_z, Z + phi r_y)``.
    """
    g = np.zeros(N_DOF)
    if body == "ground":
        return g
    r = np.asarray(point, float) - body_origin(body, p)
    i = BODIES.index(body) * 4
    iY, ipsi, iZ, iphi = i, i + 1, i + 2, i + 3
    if axis == 0:
        g[ipsi] = -r[1]
    elif axis == 1:
        g[iY] = 1.0
        g[ipsi] = r[0]
        g[iphi] = -r[2]
    else:
        g[iZ] = 1.0
        g[iphi] = r[1]
    return g


def elongation_jacobian(e: SpringElement, p: Mapping[str, float]) -> np.ndarray:
    """Row ``g`` with elongation ``g . q`` of a spring element (its lever arms at q = 0).

    ``g = g_b - g_a``, the relative displacement of its two ends along its axis.
    """
    return point_jacobian(e.body_b, e.point, e.axis, p) - point_jacobian(e.body_a, e.point, e.axis, p)
