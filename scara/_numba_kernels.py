"""Compiled row loops of the closed forms (numba, ``cache=True``): the ``fast`` backend.

Private: call them through :mod:`scara.batch`, which checks shapes and finiteness.
Each kernel restates, row by row, a formula whose reference is a numpy function (named
in its docstring); ``tests/test_batch.py`` checks every kernel against its reference
and against Pinocchio. Importing this module needs numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True)
def _wrap(angle: float) -> float:
    """Into (-pi, pi], as :func:`scara.kinematics.wrap_angle`."""
    wrapped = math.pi - ((math.pi - angle) % _TWO_PI)
    return math.pi if wrapped <= -math.pi else wrapped  # a rounding can give -pi


@njit(cache=True, nogil=True)
def fk(q: np.ndarray, c: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """T_base_tool of each row, as :func:`scara.kinematics.forward_kinematics`.

    c = (a1, a2, h, theta1 offset, theta2 offset, theta3 offset, theta4, d4 offset).
    """
    a1, a2, h, o1, o2, o3, t4, d4off = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    for i in range(q.shape[0]):
        t1 = q[i, 0] + o1
        t12 = t1 + q[i, 1] + o2
        psi = t12 + q[i, 2] + o3 - t4
        cp, sp = math.cos(psi), math.sin(psi)
        T = out[i]
        T[0, 0], T[0, 1], T[0, 2] = cp, sp, 0.0
        T[0, 3] = a1 * math.cos(t1) + a2 * math.cos(t12)
        T[1, 0], T[1, 1], T[1, 2] = sp, -cp, 0.0
        T[1, 3] = a1 * math.sin(t1) + a2 * math.sin(t12)
        T[2, 0], T[2, 1], T[2, 2], T[2, 3] = 0.0, 0.0, -1.0, h - (q[i, 3] + d4off)
        T[3, 0], T[3, 1], T[3, 2], T[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True, nogil=True)
def ik(pose: np.ndarray, c: np.ndarray, lower: np.ndarray, upper: np.ndarray, q: np.ndarray,
       reachable: np.ndarray, singular: np.ndarray, within: np.ndarray
       ) -> None:  # pragma: no cover - compiled
    """Both branches of each row, as :func:`scara.kinematics.inverse_kinematics_batch`.

    c = (a1, a2, h, theta offsets 1-3, theta4, d4 offset, d4 lower, d4 upper, reach
    tolerance, merge tolerance).
    """
    a1, a2, h, o1, o2, o3, t4, d4off = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    d4lo, d4hi, reach_tol, merge_tol = c[8], c[9], c[10], c[11]
    r_min, r_max = abs(a1 - a2), a1 + a2
    offsets = (o1, o2, o3)
    for i in range(pose.shape[0]):
        x, y, z, yaw = pose[i, 0], pose[i, 1], pose[i, 2], pose[i, 3]
        r = math.hypot(x, y)
        d4 = h - z - d4off
        ok = r >= r_min - reach_tol and r <= r_max + reach_tol and d4 >= d4lo and d4 <= d4hi
        c2 = min(1.0, max(-1.0, (r * r - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)))
        t2 = math.acos(c2)
        near_zero, near_pi = t2 < merge_tol, math.pi - t2 < merge_tol
        if near_zero:
            t2 = 0.0
        elif near_pi:
            t2 = math.pi
        edge = near_zero or near_pi
        phi = math.atan2(y, x)
        for k in range(2):
            t2k = t2 if (edge or k == 0) else -t2
            t1 = phi - math.atan2(a2 * math.sin(t2k), a1 + a2 * math.cos(t2k))
            t3 = yaw + t4 - t1 - t2k
            angles = (t1, t2k, t3)
            for j in range(3):
                a = _wrap(angles[j] - offsets[j])
                if not (lower[j] <= a <= upper[j]):
                    if lower[j] <= a + _TWO_PI <= upper[j]:
                        a += _TWO_PI
                    elif lower[j] <= a - _TWO_PI <= upper[j]:
                        a -= _TWO_PI
                q[i, k, j] = a if ok else math.nan
            q[i, k, 3] = d4 if ok else math.nan
            for j in range(4):
                v = q[i, k, j]
                within[i, k, j] = lower[j] <= v <= upper[j]
        reachable[i] = ok
        singular[i] = edge and ok
