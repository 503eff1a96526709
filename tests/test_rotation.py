"""rotation.py against scipy.spatial.transform (a test-only reference) and its own promises."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from pyglm import glm
from scipy.spatial.transform import Rotation, Slerp

from orbitview.camera.rotation import SquadPath, quat_slerp_plain, slerp, squad
from quaternions import quat_conj, quat_exp, quat_log, quat_mul

# --- helpers ----------------------------------------------------------------------------
_unit = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4).filter(
    lambda c: math.sqrt(sum(v * v for v in c)) > 0.2
)
quats = _unit.map(lambda c: glm.normalize(glm.dquat(*c)))
ts = st.floats(0.0, 1.0, allow_nan=False)


def arr(q) -> np.ndarray:
    if isinstance(q, np.ndarray):
        return q.astype(np.float64)
    return np.array([q.w, q.x, q.y, q.z], dtype=np.float64)


def to_scipy(q) -> Rotation:
    w, x, y, z = np.atleast_2d(arr(q)).T
    return Rotation.from_quat(np.stack([x, y, z, w], axis=-1))


def rot_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle between w-first quaternions (sign-insensitive)."""
    d = np.abs(np.sum(np.asarray(a) * np.asarray(b), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def same_rotation(a, b, tol: float = 1e-6) -> bool:
    return abs(abs(float(np.dot(arr(a), arr(b)))) - 1.0) < tol


def random_keys(rng: np.random.Generator, n: int, max_step: float = 2.0) -> list[glm.dquat]:
    """Keys with consecutive turns of 0.1..max_step radians about random axes."""
    q = glm.normalize(glm.dquat(*rng.normal(size=4)))
    keys = [q]
    for _ in range(n - 1):
        axis = glm.normalize(glm.dvec3(*rng.normal(size=3)))
        q = glm.normalize(glm.angleAxis(float(rng.uniform(0.1, max_step)), axis) * q)
        keys.append(q if rng.random() < 0.5 else -q)  # random signs: the path must cope
    return keys


def angular_velocity(path_q: np.ndarray, h: float) -> np.ndarray:
    """omega between consecutive samples h apart: 2 log(q1 q0^-1) / h, as 3-vectors."""
    rel = quat_mul(path_q[1:], quat_conj(path_q[:-1]))
    rel *= np.where(rel[:, :1] < 0.0, -1.0, 1.0)
    return 2.0 * quat_log(rel)[:, 1:] / h


def knot_jump(sampler, knot: float, h: float = 1e-6) -> tuple[float, float]:
    """|omega after - omega before| at a knot, and |omega| there (finite differences)."""
    q = sampler(np.array([knot - h, knot, knot + h]))
    w = angular_velocity(q, h)
    return float(np.linalg.norm(w[1] - w[0])), float(np.linalg.norm(w[0]))


# --- slerp ------------------------------------------------------------------------------
@given(quats, quats, ts)
def test_slerp_is_unit_and_matches_scipy(q1, q2, t):
    q = slerp(q1, q2, t)
    assert abs(glm.length(q) - 1.0) < 1e-12
    # A half turn apart (dot 0), both ways round are shortest, and scipy may take the other
    # one: CI once drew the identity and a half turn about z at t = 1.6e-7.
    assume(abs(glm.dot(q1, q2)) > 1e-6)
    ref = Slerp([0.0, 1.0], Rotation.concatenate([to_scipy(q1), to_scipy(q2)]))([t])
    assert (ref.inv() * to_scipy(q)).magnitude()[0] < 1e-6


@given(quats, quats)
def test_slerp_endpoints(q1, q2):
    assert same_rotation(slerp(q1, q2, 0.0), q1)
    assert same_rotation(slerp(q1, q2, 1.0), q2)
    assert np.allclose(arr(slerp(q1, q2, 0.0)), arr(q1), atol=1e-9)  # starts at q1 itself


@given(quats, quats, ts)
def test_slerp_takes_the_short_way(q1, q2, t):
    # Keys a half turn apart (dot 0) have two shortest arcs of the same length: either is
    # right, and the two need not agree.
    assume(abs(glm.dot(q1, q2)) > 1e-6)
    assert same_rotation(slerp(q1, q2, t), slerp(q1, -q2, t), 1e-9)
    assert glm.dot(slerp(q1, q2, t), q1) >= -1e-12  # never leaves q1's hemisphere


@given(quats, quats)
def test_slerp_constant_angular_speed(q1, q2):
    samples = np.array([arr(slerp(q1, q2, t)) for t in np.linspace(0.0, 1.0, 11)])
    steps = rot_angle(samples[1:], samples[:-1])
    total = rot_angle(arr(q1), arr(q2))
    assert np.allclose(steps, total / 10.0, atol=1e-6)


def test_slerp_tiny_angle_lerps_and_normalises():
    q1 = glm.quat()
    q2 = glm.normalize(glm.quat(1.0, 1e-5, 0.0, 0.0))
    q = slerp(q1, q2, 0.5)
    assert abs(glm.length(q) - 1.0) < 1e-6
    assert all(math.isfinite(v) for v in (q.w, q.x, q.y, q.z))
    assert q.x == pytest.approx(5e-6, rel=1e-3)
    assert slerp(q1, q1, 0.3) == q1


@given(quats, quats, ts)
def test_numpy_slerp_equals_scalar(q1, q2, t):
    """The batch form a two-key path samples is the scalar shortest-arc slerp."""
    assert np.allclose(SquadPath([q1, q2]).sample([t])[0], arr(slerp(q1, q2, t)), atol=1e-9)


# --- numpy helpers ------------------------------------------------------------------------
@given(quats, quats)
def test_numpy_mul_log_exp_agree_with_glm(q1, q2):
    assert np.allclose(quat_mul(arr(q1), arr(q2)), arr(q1 * q2), atol=1e-12)
    if q1.w < 0:
        q1 = -q1
    assert np.allclose(quat_log(arr(q1)), arr(glm.log(q1)), atol=1e-9)
    assert np.allclose(quat_exp(quat_log(arr(q1))), arr(q1), atol=1e-12)


# --- squad ------------------------------------------------------------------------------
@given(quats, quats, quats, quats)
def test_squad_endpoints_and_norm(q1, q2, s1, s2):
    assert same_rotation(squad(q1, q2, s1, s2, 0.0), q1)
    assert same_rotation(squad(q1, q2, s1, s2, 1.0), q2)
    assert abs(glm.length(squad(q1, q2, s1, s2, 0.4)) - 1.0) < 1e-12


def test_squad_with_keys_as_controls_is_plain_slerp():
    q1 = glm.angleAxis(0.2, glm.dvec3(0, 1, 0))
    q2 = glm.angleAxis(1.3, glm.normalize(glm.dvec3(1, 1, 0)))
    for t in (0.1, 0.5, 0.77):
        assert np.allclose(arr(squad(q1, q2, q1, q2, t)), arr(slerp(q1, q2, t)), atol=1e-12)


def intermediate(q_prev, q, q_next):
    """Shoemake's SQUAD helper quaternion s = exp(-(log(q_next q^-1) + log(q_prev q^-1)) / 4) q,
    written out here: what a uniform path's control points must be."""
    inv = glm.inverse(q)
    return glm.normalize(glm.exp((glm.log(q_next * inv) + glm.log(q_prev * inv)) / -4.0) * q)


def test_intermediate_is_the_formula():
    rng = np.random.default_rng(1)
    path = SquadPath(random_keys(rng, 3))
    a, b, c = path.keys  # hemisphere-aligned keys
    inv = glm.inverse(b)
    expected = glm.exp(-(glm.log(c * inv) + glm.log(a * inv)) / 4.0) * b
    assert np.allclose(arr(path.controls[1]), arr(glm.normalize(expected)), atol=1e-12)
    # a key between two equal neighbours: its control point turns half way back to them
    controls = SquadPath([a, b, a]).controls
    assert same_rotation(controls[1], glm.exp(-glm.log(a * inv) / 2.0) * b)


def test_uniform_path_controls_are_intermediate():
    rng = np.random.default_rng(2)
    path = SquadPath(random_keys(rng, 5))
    k = path.keys
    for i in range(1, 4):
        assert np.allclose(arr(path.controls[i]), arr(intermediate(k[i - 1], k[i], k[i + 1])))
    assert np.allclose(arr(path.controls[0]), arr(intermediate(k[0], k[0], k[1])))
    assert np.allclose(arr(path.controls[-1]), arr(intermediate(k[-2], k[-1], k[-1])))


# --- SquadPath ----------------------------------------------------------------------------
path_cases = st.tuples(st.integers(0, 2**32 - 1), st.integers(3, 7), st.booleans())


def make_path(seed: int, n: int, uneven: bool) -> SquadPath:
    rng = np.random.default_rng(seed)
    keys = random_keys(rng, n)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.3, 3.0, n - 1)]) if uneven else None
    return SquadPath(keys, times)


@given(path_cases)
def test_path_passes_through_every_key(case):
    path = make_path(*case)
    for key, t in zip(path.keys, path.times, strict=False):
        assert same_rotation(path(float(t)), key, 1e-6)
        assert same_rotation(path.sample([t])[0], key, 1e-12)


@given(path_cases)
@settings(max_examples=60)
def test_path_angular_velocity_is_continuous_at_interior_keys(case):
    path = make_path(*case)
    for t in path.times[1:-1]:
        jump, speed = knot_jump(path.sample, float(t))
        assert jump < 1e-3 * (1.0 + speed)


def test_piecewise_slerp_jumps_where_squad_is_smooth():
    path = make_path(7, 5, True)
    keys = np.array([arr(k) for k in path.keys])
    knots = path.times

    def piecewise(tq: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(knots, tq, side="right") - 1, 0, len(knots) - 2)
        u = (tq - knots[i]) / (knots[i + 1] - knots[i])
        return quat_slerp_plain(keys[i], keys[i + 1], u)  # the keys share a hemisphere

    for t in knots[1:-1]:
        slerp_jump, _ = knot_jump(piecewise, float(t))
        squad_jump, _ = knot_jump(path.sample, float(t))
        assert slerp_jump > 0.1
        assert squad_jump < 1e-3 * slerp_jump


@given(path_cases, st.lists(st.floats(-0.5, 25.0, allow_nan=False), min_size=1, max_size=20))
def test_sample_equals_scalar_path(case, times):
    path = make_path(*case)
    batch = path.sample(times)
    assert batch.shape == (len(times), 4)
    for t, row in zip(times, batch, strict=False):
        assert np.allclose(arr(path(t)), row, atol=2e-6)  # path(t) is float32 glm.quat
    assert np.allclose(np.linalg.norm(batch, axis=1), 1.0, atol=1e-12)


def test_sample_is_vectorised_and_fast():
    path = make_path(3, 6, True)
    many = np.linspace(path.times[0], path.times[-1], 200_000)
    out = path.sample(many)
    assert out.shape == (200_000, 4) and np.all(np.isfinite(out))


def test_one_key_is_constant_and_two_keys_are_slerp():
    q = glm.angleAxis(0.7, glm.vec3(0, 0, 1))
    one = SquadPath([q])
    assert one(0.0) == q and one(5.0) == q
    assert np.allclose(one.sample([0.0, 1.0]), arr(q), atol=1e-7)
    q2 = glm.angleAxis(2.0, glm.normalize(glm.vec3(1, 0, 1)))
    two = SquadPath([q, -q2])  # sign of a key does not matter
    ref = Slerp([0.0, 1.0], Rotation.concatenate([to_scipy(q), to_scipy(q2)]))
    tq = np.linspace(0.0, 1.0, 9)
    got = to_scipy(two.sample(tq))
    assert np.all((ref(tq).inv() * got).magnitude() < 1e-6)


def test_times_outside_the_knots_clamp_to_the_end_keys():
    path = make_path(5, 4, False)
    assert same_rotation(path(-3.0), path.keys[0])
    assert same_rotation(path(9.0), path.keys[-1])


@pytest.mark.parametrize(
    ("keys", "times"),
    [
        ([], None),
        ([(1, 0, 0, 0), (0, 1, 0, 0)], [0.0, 0.0]),
        ([(1, 0, 0, 0), (0, 1, 0, 0)], [0.0]),
        ([(1, 0, 0, 0), (0, 1, 0, 0)], [0.0, math.nan]),
        ([(0, 0, 0, 0)], None),
    ],
)
def test_path_rejects_bad_input(keys, times):
    with pytest.raises(ValueError):
        SquadPath(keys, times)


def test_path_accepts_wxyz_sequences():
    path = SquadPath([(1, 0, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)], [0.0, 1.0, 3.0])
    assert same_rotation(path(1.0), glm.quat(0, 0, 1, 0))
    assert len(path) == 3


def test_keys_alternating_with_their_half_turn_give_a_finite_path_through_the_keys():
    """Their control points come out exactly opposite, where glm.mix divides by zero."""
    from orbitview.camera.rotation import SquadPath

    a = glm.quat(0.18111594, -0.67587173, -0.46561652, 0.54184473)
    b = glm.quat(0.46561652, 0.54184473, 0.18111596, 0.67587173)  # a turned half round
    path = SquadPath([a, b, a, b])
    called = np.array([arr(path(t)) for t in np.linspace(0.0, 1.0, 301)])
    assert np.isfinite(called).all()
    assert np.allclose(np.linalg.norm(called, axis=1), 1.0, atol=1e-6)
    assert np.allclose(called, path.sample(np.linspace(0.0, 1.0, 301)), atol=1e-6)
    for t, key in zip((0.0, 1 / 3, 2 / 3, 1.0), (a, b, a, b), strict=False):
        assert same_rotation(path(t), key, tol=1e-5)


def test_squad_and_plain_slerp_of_exact_opposites_stay_finite():
    q = glm.dquat(1.0, 0.0, 0.0, 0.0)
    for t in (0.0, 0.25, 0.5, 1.0):
        result = squad(q, -q, q, -q, t)
        assert np.isfinite(arr(result)).all() and abs(glm.length(result) - 1.0) < 1e-12
    ends = quat_slerp_plain(arr(q), -arr(q), np.array([0.0, 0.5, 1.0]))
    assert np.allclose(ends[0], arr(q)) and np.allclose(ends[2], -arr(q))
    assert abs(np.dot(ends[1], arr(q))) < 1e-12  # half way: a quarter turn off both
