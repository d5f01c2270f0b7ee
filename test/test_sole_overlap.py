"""Overlapping soles (kinematics/sole_outline.py): the rectangles NAO's feet stand on."""
from __future__ import annotations

import math

import pytest

from nao_com_ik_ros.kinematics.sole_outline import SOLE_BELOW_ANKLE, sole_in_plane, sole_separation, soles_overlap


def test_side_by_side_soles_overlap_below_their_combined_width():
    # left sole y in [-0.0406, 0.0474], right sole (ankle at -d) y in [-d - 0.0474, -d + 0.0406]
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.1, 0), 0.0) is None
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.0813, 0), 0.0) is None
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.02, 0), 0.0) == pytest.approx(0.0612)
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.08, 0), 0.0) == pytest.approx(0.0012)


def test_a_foot_far_ahead_or_lifted_over_the_other_does_not_overlap():
    assert soles_overlap((0, 0, 0), 0.0, (0.17, -0.02, 0), 0.0) is None
    assert soles_overlap((0, 0, 0), 0.0, (0.0, -0.02, SOLE_BELOW_ANKLE), 0.0) is None
    assert soles_overlap((0, 0, 0), 0.0, (0.0, -0.02, 0.5 * SOLE_BELOW_ANKLE), 0.0) is not None


def test_a_turned_foot_overlaps_where_a_straight_one_does_not():
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.1, 0), 0.0) is None
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.1, 0), 0.6) is not None


def test_separation_is_the_gap_between_parallel_soles():
    a = sole_in_plane("L", (0.0, 0.0), 0.0)
    b = sole_in_plane("R", (0.0, -0.15), 0.0)
    assert sole_separation(a, b) == pytest.approx(0.15 - 0.0406 - 0.0406)  # both inner edges 40.6 mm from their ankles
    turned = sole_in_plane("R", (0.0, -0.15), math.pi / 2)
    assert sole_separation(a, turned) < sole_separation(a, b)
