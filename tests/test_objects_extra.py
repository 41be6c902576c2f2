"""The outside plugin package plugins/touchlab-objects-extra: its objects load by name and are closed, simple,
counter-clockwise contours of the size their configs say; the star keeps its concave corners."""
from __future__ import annotations

import math

import numpy as np
import pytest

from touchlab.config import compose
from touchlab.errors import TouchlabError
from touchlab.plugins import available_options, build_kind, load_plugins

load_plugins()
EXTRA = ["star_concave", "notched_rectangle", "ellipse"]
pytestmark = pytest.mark.skipif(not set(EXTRA) <= set(available_options("object")),
                                reason="plugins/touchlab-objects-extra is not installed (pip install -e it)")


def build(name: str, **overrides):  # noqa: ANN003, ANN201
    cfg = compose("show", [f"object={name}", *[f"object.{k}={v}" for k, v in overrides.items()]])
    return build_kind("object", cfg.object)


@pytest.mark.parametrize("name", EXTRA)
def test_extra_objects_are_closed_counter_clockwise_contours(name):
    contour = build(name).contour
    assert contour.closed
    points = contour.points
    gaps = np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1)
    assert gaps.max() < 1e-3  # sampled densely all the way round, including the closing segment
    x, y = points.T
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # counter-clockwise
    # outward normals: a step along the normal leaves the object
    obj = build(name)
    out = points + 1e-3 * contour.normals
    assert not obj.contains(out[:, 0], out[:, 1]).any()


def test_extra_objects_have_the_configured_sizes():
    ellipse = build("ellipse").contour
    assert np.abs(ellipse.points[:, 0]).max() == pytest.approx(0.060, abs=2e-4)
    assert np.abs(ellipse.points[:, 1]).max() == pytest.approx(0.035, abs=2e-4)
    # Ramanujan's perimeter of a 60 x 35 mm ellipse
    a, b = 60.0, 35.0
    perimeter = math.pi * (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b)))
    assert ellipse.length * 1e3 == pytest.approx(perimeter, rel=2e-3)
    star = build("star_concave").contour
    radii = np.linalg.norm(star.points, axis=1)
    assert radii.min() == pytest.approx(0.025, abs=3e-4) and radii.max() < 0.045
    notched = build("notched_rectangle").contour
    assert notched.points[:, 0].max() == pytest.approx(0.045, abs=2e-4)
    on_right = notched.points[np.abs(notched.points[:, 1]) < 0.005]
    assert on_right[:, 0].max() == pytest.approx(0.035, abs=2e-4)  # the notch bottom, 10 mm in


def test_star_turns_back_at_its_concave_corners():
    contour = build("star_concave").contour
    angles = np.unwrap([contour.normal_angle(i) for i in range(len(contour.points))])
    turns = np.diff(angles)
    assert (turns < -math.radians(20)).sum() >= 5  # five sharp concave corners turn the normal clockwise
    assert angles[-1] - angles[0] == pytest.approx(2 * math.pi, abs=0.2)


def test_bad_extra_object_sizes_say_which_key():
    with pytest.raises(TouchlabError, match="inner_radius_mm"):
        build("star_concave", inner_radius_mm=50.0)
    with pytest.raises(TouchlabError, match="notch"):
        build("notched_rectangle", notch_depth_mm=60.0)
