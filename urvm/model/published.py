"""Published figures of the reference vehicles, typed once.

Tests and benchmarks that check urvm against these figures take them from here, so the
numbers are written in one place; each still builds its own independent model from them.

Source: the SF 30k work-class ROV (Berg 2012), as published in UUV Simulator's RexROV
description and quoted in the project's DESIGN.md. Figures are in the ROS body convention
(x forward, y left, z up); the added-mass table is the published one, not yet symmetrized
(it is off by 1e-3 in one pair).
"""

from __future__ import annotations

import numpy as np

SF30K_MASS = 1862.87  # kg
SF30K_INERTIA = {"ixx": 525.39, "ixy": 1.44, "ixz": 33.41, "iyy": 794.20, "iyz": 2.6, "izz": 691.23}  # kg m^2, ROS axes
SF30K_VOLUME = 1.83826  # m^3, displaced
SF30K_RHO = 1028.0  # kg/m^3
SF30K_COB_ABOVE_COM = 0.3  # m
SF30K_ADDED_MASS = np.array(
    [
        [779.79, -6.8773, -103.32, 8.5426, -165.54, -7.8033],
        [-6.8773, 1222, 51.29, 409.44, -5.8488, 62.726],
        [-103.32, 51.29, 3659.9, 6.1112, -386.42, 10.774],
        [8.5426, 409.44, 6.1112, 534.9, -10.027, 21.019],
        [-165.54, -5.8488, -386.42, -10.027, 842.69, -1.1162],
        [-7.8033, 62.726, 10.775, 21.019, -1.1162, 224.32],
    ]
)  # kg, kg m, kg m^2, as published
SF30K_LINEAR_DAMPING = np.array([74.82, 69.48, 728.4, 268.8, 309.77, 105.0])  # N s/m, N m s/rad
SF30K_QUADRATIC_DAMPING = np.array([748.22, 992.53, 1821.01, 672.0, 774.44, 523.27])  # N s^2/m^2, N m s^2/rad^2


def sf30k_inertia_matrix() -> np.ndarray:
    """The rigid-body rotational inertia, ROS axes, as a 3x3 matrix (kg m^2)."""
    i = SF30K_INERTIA
    return np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]])
