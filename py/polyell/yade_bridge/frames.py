# SPDX-License-Identifier: MIT
"""Quaternion arithmetic on NumPy arrays, and the one place minieigen types are converted.

Quaternions are (w, x, y, z) rows; ``q`` rotates vectors of frame A into frame B when it is
"A -> B". minieigen's ``Quaternion(w, x, y, z)`` constructor takes w first, but iterating a
Quaternion yields (x, y, z, w): both conventions are handled here and nowhere else.
"""
from __future__ import annotations

import numpy as np

from polyell.io import quat_to_matrix

__all__ = ["matrix_to_quat", "quat_conj", "quat_mul", "quat_to_matrix", "to_quaternion",
           "to_vector3", "from_quaternions", "from_vectors"]


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product a (x) b of (..., 4) arrays: rotate by b, then by a."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape == b.shape == (4,):  # one pair (a body's pose): plain floats, 20x faster
        aw, ax, ay, az = a.tolist()
        bw, bx, by, bz = b.tolist()
        return np.array([aw * bw - ax * bx - ay * by - az * bz,
                         aw * bx + ax * bw + ay * bz - az * by,
                         aw * by - ax * bz + ay * bw + az * bx,
                         aw * bz + ax * by - ay * bx + az * bw])
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conj(q) -> np.ndarray:
    q = np.array(q, float)
    q[..., 1:] *= -1.0
    return q


def matrix_to_quat(m) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a proper rotation matrix (3, 3) (Shepperd's method)."""
    m = np.asarray(m, float)
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


# --- minieigen (imported lazily: this module also loads outside YADE for tests) -------------

def to_vector3(v):
    from yade.minieigenHP import Vector3  # noqa: PLC0415  (YADE linear-algebra types)

    return Vector3(float(v[0]), float(v[1]), float(v[2]))


def to_quaternion(q):
    from yade.minieigenHP import Quaternion  # noqa: PLC0415

    return Quaternion(float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def from_vectors(vs) -> np.ndarray:
    """(n, 3) array of an iterable of Vector3."""
    return np.array([[v[0], v[1], v[2]] for v in vs], dtype=float).reshape(-1, 3)


def from_quaternions(qs) -> np.ndarray:
    """(n, 4) (w, x, y, z) array of an iterable of minieigen Quaternions."""
    return np.array([[q[3], q[0], q[1], q[2]] for q in qs], dtype=float).reshape(-1, 4)
