"""Quaternion arithmetic on numpy arrays (..., 4), w-first, for checking orbitview's
rotations independently (angular velocities of paths, logs and exps)."""

from __future__ import annotations

import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b, broadcasting over leading axes."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate, the inverse of a unit quaternion."""
    return np.asarray(q, dtype=np.float64) * np.array([1.0, -1.0, -1.0, -1.0])


def quat_log(q: np.ndarray) -> np.ndarray:
    """log of unit quaternions: (0, axis * half_angle)."""
    q = np.asarray(q, dtype=np.float64)
    v = q[..., 1:]
    n = np.linalg.norm(v, axis=-1)
    half = np.arctan2(n, q[..., 0])
    scale = np.where(n > 1e-12, half / np.where(n > 1e-12, n, 1.0), 1.0)
    return np.concatenate([np.zeros_like(n)[..., None], v * scale[..., None]], axis=-1)


def quat_exp(p: np.ndarray) -> np.ndarray:
    """exp of pure quaternions (0, v): (cos|v|, sin|v| v/|v|)."""
    v = np.asarray(p, dtype=np.float64)[..., 1:]
    a = np.linalg.norm(v, axis=-1)
    sinc = np.where(a > 1e-12, np.sin(a) / np.where(a > 1e-12, a, 1.0), 1.0)
    return np.concatenate([np.cos(a)[..., None], v * sinc[..., None]], axis=-1)
