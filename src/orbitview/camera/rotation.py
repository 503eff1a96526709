"""Orientation interpolation: shortest-arc slerp, Shoemake's SQUAD and a smooth key path.

Conventions (the same as `orbitview.camera.camera`):
- quaternions are unit `glm.quat` values, w-first (`glm.quat(w, x, y, z)`); numpy arrays of
  quaternions have shape (..., 4) in the order (w, x, y, z);
- composition is left-multiplication: `q2 * q1` applies q1 first; right-handed, +y up;
- angles are radians; time `t` is a plain float;
- `log` of a unit quaternion is the pure quaternion (0, axis * angle / 2) and `exp` its
  inverse (the pyglm definitions).

The scalar functions use pyglm; `SquadPath.sample` repeats the same arithmetic in numpy,
because pyglm has no batch API and previews/videos evaluate thousands of times at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pyglm import glm

Quat = glm.quat | glm.dquat

#: Below this 1 - |cos(half angle)| the slerp weights are ill-conditioned: lerp instead.
LERP_THRESHOLD = 1e-6


def _as_dquat(value: Any) -> glm.dquat:
    """A normalised double-precision quaternion from a glm quat or a (w, x, y, z) sequence."""
    if isinstance(value, (glm.quat, glm.dquat)):
        w, x, y, z = value.w, value.x, value.y, value.z
    else:
        w, x, y, z = (float(v) for v in value)
    q = glm.dquat(w, x, y, z)
    n = glm.length(q)
    if not (math.isfinite(n) and n > 0.0):
        raise ValueError(f"not a rotation quaternion: {value!r}")
    return q / n


def slerp(q1: Quat, q2: Quat, t: float) -> Quat:
    """Constant-speed interpolation along the shortest arc from q1 (t=0) to q2 (t=1).

    q and -q are the same rotation; GLM's `slerp` negates q2 when the two lie on opposite
    hemispheres, so the turn is never the long way round, and lerps nearly equal keys,
    where the sine weights would divide by almost zero. The result is renormalised.
    """
    return glm.normalize(glm.slerp(q1, q2, t))


def squad(q1: Quat, q2: Quat, s1: Quat, s2: Quat, t: float) -> Quat:
    """Shoemake's spherical quadrangle: slerp(slerp(q1, q2, t), slerp(s1, s2, t), 2t(1-t)).

    The inner slerps do not flip hemispheres (as Shoemake and GLM define it): the keys and
    control points are prepared by `SquadPath`, which puts them on one hemisphere. They
    are the batch form's (`quat_slerp_plain`), which stays finite where GLM's `mix`
    divides by zero: control points that come out exactly opposite (keys alternating
    between a pose and its half turn).
    """
    a, b, c, d = (_to_array(q) for q in (q1, q2, s1, s2))
    w, x, y, z = quat_slerp_plain(
        quat_slerp_plain(a, b, t), quat_slerp_plain(c, d, t), 2.0 * t * (1.0 - t)
    )
    return type(q1)(w, x, y, z)


# --- numpy batch forms (arrays (..., 4), w-first) ---------------------------------------
def quat_slerp_plain(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Batch great-circle interpolation without the hemisphere flip (like `glm.mix`). Exact
    opposites have no one great circle between them: the half turn then goes through a
    quaternion perpendicular to `a`, instead of through zero (NaN)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[..., None]
    cos = np.clip(np.sum(a * b, axis=-1, keepdims=True), -1.0, 1.0)
    theta = np.arccos(cos)
    sin = np.sin(theta)
    arc = sin > 1e-9
    safe = np.where(arc, sin, 1.0)
    wa = np.where(arc, np.sin((1.0 - t) * theta) / safe, 1.0 - t)
    wb = np.where(arc, np.sin(t * theta) / safe, t)
    lerp = cos > 1.0 - LERP_THRESHOLD
    wa = np.where(lerp, 1.0 - t, wa)
    wb = np.where(lerp, t, wb)
    out = wa * a + wb * b
    opposite = ~arc & (cos < 0.0)
    if opposite.any():
        aw, ax, ay, az = np.moveaxis(a, -1, 0)
        perpendicular = np.stack([-ax, aw, -az, ay], axis=-1)  # dot(a, this) = 0
        half_turn = np.cos(np.pi * t) * a + np.sin(np.pi * t) * perpendicular
        out = np.where(opposite, half_turn, out)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


# --- the path ------------------------------------------------------------------------
def _to_array(q: Quat) -> np.ndarray:
    return np.array([q.w, q.x, q.y, q.z], dtype=np.float64)


class SquadPath:
    """A C1-smooth orientation path through `keys`, reaching key i at time `times[i]`.

    `times` defaults to uniform knots 0, 1/(n-1), ..., 1 (a single key sits at 0). Times
    outside [times[0], times[-1]] clamp to the end keys. Consecutive keys are put on one
    hemisphere, and the ends are padded by duplicating the end keys. For uniform knots the
    control points are Shoemake's
    s_i = exp(-(log(q_{i+1} q_i^-1) + log(q_{i-1} q_i^-1)) / 4) q_i; for uneven knots the
    tangent is weighted by the neighbouring segment durations so the angular velocity is
    still continuous in time (it equals the central difference (A_prev + A_next) /
    (dt_prev + dt_next)).
    Two keys give a plain constant-speed slerp; one key a constant path.
    """

    def __init__(self, keys: Sequence[Any], times: Sequence[float] | None = None) -> None:
        qs = [_as_dquat(k) for k in keys]
        if not qs:
            raise ValueError("SquadPath needs at least one key")
        for i in range(1, len(qs)):
            if glm.dot(qs[i - 1], qs[i]) < 0.0:
                qs[i] = -qs[i]
        n = len(qs)
        if times is None:
            knots = np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(1)
        else:
            knots = np.asarray(times, dtype=np.float64).reshape(-1)
            if knots.shape != (n,) or not np.all(np.isfinite(knots)):
                raise ValueError("times must be one finite value per key")
            if n > 1 and not np.all(np.diff(knots) > 0.0):
                raise ValueError("times must be strictly increasing")
        self.times: np.ndarray = knots
        self.keys: list[glm.dquat] = qs
        self.controls: list[glm.dquat] = self._controls(qs, knots)
        self._q = np.array([_to_array(q) for q in qs])
        self._s = np.array([_to_array(s) for s in self.controls])

    @staticmethod
    def _controls(qs: list[glm.dquat], knots: np.ndarray) -> list[glm.dquat]:
        n = len(qs)
        if n <= 2:
            return list(qs)  # squad with s_i = q_i is slerp
        dts = np.diff(knots)
        out = []
        for i, q in enumerate(qs):
            inv = glm.inverse(q)
            a_prev = glm.log(q * glm.inverse(qs[i - 1])) if i > 0 else glm.dquat(0, 0, 0, 0)
            a_next = glm.log(qs[i + 1] * inv) if i < n - 1 else glm.dquat(0, 0, 0, 0)
            d_prev = float(dts[i - 1] if i > 0 else dts[0])
            d_next = float(dts[i] if i < n - 1 else dts[-1])
            tangent = (a_prev * d_next - a_next * d_prev) / (2.0 * (d_prev + d_next))
            tangent.w = 0.0
            out.append(glm.normalize(glm.exp(tangent) * q))
        return out

    def __len__(self) -> int:
        return len(self.keys)

    def _segment(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and local parameter u in [0, 1] for each time."""
        knots = self.times
        idx = np.clip(np.searchsorted(knots, ts, side="right") - 1, 0, len(knots) - 2)
        dt = knots[idx + 1] - knots[idx]
        u = np.clip((ts - knots[idx]) / dt, 0.0, 1.0)
        return idx, u

    def __call__(self, t: float) -> glm.quat:
        """The orientation at time t (float32 glm.quat; computed in double precision)."""
        if len(self.keys) == 1:
            return glm.quat(self.keys[0])
        w, x, y, z = self.sample([float(t)])[0]
        return glm.quat(w, x, y, z)

    def sample(self, ts: Any) -> np.ndarray:
        """Orientations at many times at once: array (len(ts), 4), w-first, float64."""
        ts = np.asarray(ts, dtype=np.float64).reshape(-1)
        if len(self.keys) == 1:
            return np.repeat(self._q, len(ts), axis=0)
        idx, u = self._segment(ts)
        q0, q1 = self._q[idx], self._q[idx + 1]
        s0, s1 = self._s[idx], self._s[idx + 1]
        outer = quat_slerp_plain(q0, q1, u)
        inner = quat_slerp_plain(s0, s1, u)
        return quat_slerp_plain(outer, inner, 2.0 * u * (1.0 - u))
