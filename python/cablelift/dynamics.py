"""Equations of motion: the paper's reduced taut model (2)–(5)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from cablelift import _native
from cablelift._native import Config

Array = npt.NDArray[np.float64]


def taut_accelerations(
    config: Config,
    R_L: npt.ArrayLike,
    Omega_L: npt.ArrayLike,
    xi: npt.ArrayLike,
    omega: npt.ArrayLike,
    thrusts: npt.ArrayLike,
) -> tuple[Array, Array, Array]:
    """Accelerations of (2)–(5) with every cable taut.

    ``R_L`` (3, 3) payload attitude (payload to world), ``Omega_L`` (3,) its angular velocity (rad/s, payload frame),
    ``xi`` (n, 3) unit cable directions from each robot to its attach point, ``omega`` (n, 3)
    their rates ``ξ × ξ̇`` (rad/s), ``thrusts`` (n, 3) each robot's thrust vector ``f R e3`` in
    the world frame (N). Returns ``(x_L_ddot (3,), Omega_L_dot (3,), omega_dot (n, 3))``.
    """
    return _native.taut_accelerations(config, R_L, Omega_L, xi, omega, thrusts)
