"""The section plane (issue 28): its value, its rendering (the cap), its keys and options."""

from __future__ import annotations

import math

import pytest

from orbitview.gl.frame import Section


@pytest.mark.parametrize(
    ("axis", "value", "point", "normal"),
    [
        ("x", 0.5, (0.5, 0.0, 0.0), (1.0, 0.0, 0.0)),
        ("y", -2.0, (0.0, -2.0, 0.0), (0.0, 1.0, 0.0)),
        ("z", 1e6, (0.0, 0.0, 1e6), (0.0, 0.0, 1.0)),
    ],
)
def test_a_section_along_an_axis(axis, value, point, normal):
    section = Section.along(axis, value)
    assert section.point == point and section.normal == normal
    assert section.axis == axis and section.position == value
    assert section.describe() == f"{axis} = {value:.6g}"


def test_a_section_normal_is_made_unit_and_moves_along_it():
    section = Section((1.0, 2.0, 3.0), (0.0, 3.0, 4.0))
    assert section.normal == pytest.approx((0.0, 0.6, 0.8))
    assert section.axis is None and "normal (0.000, 0.600, 0.800)" in section.describe()
    moved = section.moved(5.0)
    assert moved.point == pytest.approx((1.0, 5.0, 7.0))
    assert moved.position == pytest.approx(section.position + 5.0)


@pytest.mark.parametrize(
    ("point", "normal"),
    [((0, 0, 0), (0, 0, 0)), ((math.nan, 0, 0), (1, 0, 0)), ((0, 0, 0), (math.inf, 0, 0))],
)
def test_a_section_refuses_a_zero_or_non_finite_plane(point, normal):
    with pytest.raises(ValueError, match="finite point and a non-zero normal"):
        Section(point, normal)


def test_the_clip_plane_is_in_the_centred_frame():
    """x = 1e6 + 0.5 on a model centred at x = 1e6: the plane keeps x < 0.5 there."""
    a, b, c, d = Section.along("x", 1e6 + 0.5).clip_plane((1e6, 0.0, 0.0))
    assert (a, b, c) == (-1.0, -0.0, -0.0) and d == pytest.approx(0.5)
    assert a * 0.4 + d > 0 > a * 0.6 + d  # kept below the plane, cut above
