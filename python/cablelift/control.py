"""Controllers: the payload's wrench allocation (9)–(10)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from cablelift import _native


def distribute_wrench(
    rho: npt.ArrayLike, R_L: npt.ArrayLike, F: npt.ArrayLike, M: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """(9)–(10): the minimum-norm forces of the cables on the payload that apply the force
    ``F`` (3,) (N, world frame) and the moment ``M`` (3,) (N m, payload frame) at attach points
    ``rho`` (n, 3) (m, payload frame), for payload attitude ``R_L`` (3, 3). Returns
    ``mu_des`` (n, 3) in the world frame. Raises ``InputError`` when rank(P) < 6."""
    return _native.distribute_wrench(rho, R_L, F, M)
