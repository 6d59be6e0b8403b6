"""Physical consistency checks of a parameter set (why Table B-1 was corrected).

Two printed values fail checks that need no tuning:

* ``m_t = 365 kg`` with ``I_tz = I_tx = 3371 kg m^2``: a body's moment of
  inertia about an axis cannot exceed its mass times the largest squared
  distance of its material from that axis. A frame within the truck's
  footprint is too small to give these inertias with 365 kg.
* ``W = 5.6e6 N`` (571 t per axle): Kalker's coefficients scale with the
  contact area, ``f_33 = G c^2 C_11``, and Hertz theory ties the area to the
  wheel load. The printed ``f_11, f_33`` imply a wheel load near 80 kN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

__all__ = ["InertiaCheck", "inertia_check", "HertzCheck", "hertz_axle_load", "KALKER_C11", "KALKER_C22"]

#: Kalker's creepage coefficients for a circular contact (a/b = 1), Poisson ratio 0.25
#: (Kalker, "Three-dimensional elastic bodies in rolling contact", 1990, table E3).
KALKER_C11 = 4.12
KALKER_C22 = 3.67
STEEL_G = 8.0e10  # shear modulus of wheel and rail steel [Pa]
STEEL_NU = 0.25  # Poisson ratio, matching the tabulated C_11, C_22
RAIL_CROWN_RADIUS = 0.30  # transverse radius of a UIC 60 rail head [m]
GRAVITY = 9.81  # [m/s^2]


@dataclass(frozen=True)
class InertiaCheck:
    """Smallest truck-frame mass compatible with the inertias and the frame's extent."""

    half_length_m: float
    half_width_m: float
    half_height_m: float
    min_mass_for_I_tz_kg: float
    min_mass_for_I_tx_kg: float
    mass_kg: float

    @property
    def passes(self) -> bool:
        return self.mass_kg >= max(self.min_mass_for_I_tz_kg, self.min_mass_for_I_tx_kg)

    @property
    def radius_of_gyration_z_m(self) -> float:
        return float(np.sqrt(self.min_mass_for_I_tz_kg * (self.half_length_m**2 + self.half_width_m**2) / self.mass_kg))


def inertia_check(p: Mapping[str, float]) -> InertiaCheck:
    """Bound the truck-frame mass from below by its inertias.

    The frame's material is taken to lie within ``|x| <= L_b + r_0`` (the
    wheels' outer edges), ``|y| <= b_2`` (the secondary springs it carries)
    and ``|z| <= r_0``. Then ``I_z <= m (Lx^2 + Ly^2)`` and
    ``I_x <= m (Ly^2 + Lz^2)``, so ``m >= I / (...)``.
    """
    Lx = p["L_b"] + p["r_0"]
    Ly = p["b_2"]
    Lz = p["r_0"]
    return InertiaCheck(
        Lx, Ly, Lz, p["I_tz"] / (Lx**2 + Ly**2), p["I_tx"] / (Ly**2 + Lz**2), p["m_t"]
    )


@dataclass(frozen=True)
class HertzCheck:
    """Axle load implied by the Kalker coefficients, through Hertz contact theory."""

    contact_radius_from_f33_m: float
    contact_radius_from_f11_m: float
    axle_load_from_f33_N: float
    axle_load_from_f11_N: float
    printed_axle_load_N: float
    min_axle_load_N: float

    @property
    def axle_load_N(self) -> float:
        """Mean of the two estimates [N]."""
        return 0.5 * (self.axle_load_from_f33_N + self.axle_load_from_f11_N)

    @property
    def ratio_printed(self) -> float:
        return self.printed_axle_load_N / self.axle_load_N


def hertz_axle_load(p: Mapping[str, float]) -> HertzCheck:
    """Axle load consistent with ``f_11`` and ``f_33``.

    Kalker: ``f_33 = G c^2 C_11``, ``f_11 = G c^2 C_22`` with ``c`` the
    radius of the (near-circular) contact. Hertz, for a wheel of rolling
    radius ``r_0`` on a rail head of crown radius 0.30 m (the curvature
    sums give an ellipse of axis ratio about 1.1, hence the circular
    coefficients): ``c^3 = 3 N R / (4 E*)`` with ``1/R = (1/r_0 + 1/R_rail)/2``
    and ``E* = E / (2 (1 - nu^2))``. Returns ``W = 2 N``.
    Also returns the least axle load that gravity alone demands,
    ``(m_w + m_t / 2) g``, which excludes the car body.
    """
    E = 2.0 * STEEL_G * (1.0 + STEEL_NU)
    E_star = E / (2.0 * (1.0 - STEEL_NU**2))
    R = 1.0 / (0.5 * (1.0 / p["r_0"] + 1.0 / RAIL_CROWN_RADIUS))

    def load_from(f, C):
        c = np.sqrt(f / (STEEL_G * C))
        return c, 2.0 * 4.0 * E_star * c**3 / (3.0 * R)

    c33, W33 = load_from(p["f_33"], KALKER_C11)
    c11, W11 = load_from(p["f_11"], KALKER_C22)
    return HertzCheck(float(c33), float(c11), float(W33), float(W11), p["W"], (p["m_w"] + 0.5 * p["m_t"]) * GRAVITY)
