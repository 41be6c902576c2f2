"""Holding the contact depth (policy.hold_depth): the correction on constructed readings, the motions
pressing at the depth set, a model's z reaching the estimate, and the follow loop converging a shallow
slide to the depth the motion was configured with."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from omegaconf import OmegaConf

from touchlab.config import compose
from touchlab.errors import TouchlabError
from touchlab.follow import FollowSettings, follow, start_pose
from touchlab.jobs import follow as follow_job
from touchlab.jobs.follow import STEP_COLUMNS, step_rows
from touchlab.model.base import EdgePoseModel
from touchlab.motion.slide import Slide
from touchlab.motion.tap import Tap
from touchlab.perception.base import EdgeEstimate
from touchlab.perception.model import ModelPerception
from touchlab.perception.oracle import OraclePerception
from touchlab.plugins import build_kind
from touchlab.policy.base import Observation
from touchlab.pose import Pose
from touchlab.rig import build_rig
from touchlab.task import task_of

MM = 1e-3
POSE = Pose(0.0, 0.064, 0.0, 0.0, 0.0, math.pi / 2)


def holding(**overrides):  # noqa: ANN003, ANN201
    settings = {"hold_depth": True, **overrides}
    return build_kind("policy", OmegaConf.merge(compose("follow", ["policy=filtered"]).policy, settings))


def seen(z_mm: float, depth_mm: float = 1.0, setpoint_mm: float = 1.5, r_mm: float = 0.0) -> Observation:
    return Observation(EdgeEstimate(r_mm * MM, 0.0, z=z_mm * MM), POSE, POSE, 0, (), depth_mm * MM, setpoint_mm * MM)


def test_the_next_depth_corrects_the_perceived_error_within_the_step_and_the_limits():
    policy = holding(depth_gain=0.5, depth_step_mm=1.0, depth_min_mm=0.5, depth_max_mm=5.5)
    assert policy.decide(seen(z_mm=0.5)).depth == pytest.approx(1.5 * MM)   # half of the 1 mm it reads too shallow
    assert policy.decide(seen(z_mm=1.5)).depth == pytest.approx(1.0 * MM)   # reads the set-point: stays
    assert policy.decide(seen(z_mm=2.5)).depth == pytest.approx(0.5 * MM)   # too deep: up by half the error
    assert policy.decide(seen(z_mm=-3.0)).depth == pytest.approx(2.0 * MM)  # at most depth_step_mm a contact
    assert policy.decide(seen(z_mm=0.0, depth_mm=5.3)).depth == pytest.approx(5.5 * MM)  # within depth_max_mm
    assert policy.decide(seen(z_mm=4.0, depth_mm=0.6)).depth == pytest.approx(0.5 * MM)  # within depth_min_mm
    assert policy.decide(seen(z_mm=0.0, r_mm=6.0)).depth is None   # read mostly off the object: kept


def test_holding_the_depth_is_off_by_default_and_needs_a_depth_reading_and_a_motion_depth():
    assert build_kind("policy", compose("follow", ["policy=filtered"]).policy).decide(seen(0.0)).depth is None
    with pytest.raises(TouchlabError, match="task=edge_3d"):
        holding().decide(Observation(EdgeEstimate(0.0, 0.0), POSE, POSE, 0, (), 1 * MM, 1.5 * MM))
    with pytest.raises(TouchlabError, match="motion with a contact depth"):
        holding().decide(Observation(EdgeEstimate(0.0, 0.0, z=1 * MM), POSE))
    with pytest.raises(TouchlabError, match="depth_min_mm"):
        holding(depth_min_mm=3.0, depth_max_mm=2.0)


def test_tap_and_slide_press_at_the_depth_set():
    tap, slide = Tap(start_above_mm=1.5, depth_mm=5.0), Slide(start_above_mm=1.5, drop_mm=3.0)
    assert tap.contact_depth == pytest.approx(3.5 * MM) and slide.contact_depth == pytest.approx(1.5 * MM)
    assert tap.deeper(-1.5 * MM).contact_depth == pytest.approx(2.0 * MM)
    cfg = compose("follow", ["perception=oracle"])
    with build_rig(cfg) as rig:
        start, top = start_pose(rig.object.contour, 0.0), rig.robot.surface_z
        tap.begin(rig.robot, rig.sensor, 0)
        tap.set_contact_depth(2.0 * MM)
        tapped = tap.contact(rig.robot, rig.sensor, start, 0).pose
        slide.begin(rig.robot, rig.sensor, 0)
        slide.contact(rig.robot, rig.sensor, start, 0)
        slide.set_contact_depth(2.5 * MM)
        slid = slide.contact(rig.robot, rig.sensor, start.moved(x=start.x - 3 * MM), 1).pose
        slide.end(rig.robot, rig.sensor)
    assert top - tapped.z == pytest.approx(2.0 * MM, abs=0.2 * MM)  # the peak frame, at the bottom of the tap
    assert top - slid.z == pytest.approx(2.5 * MM, abs=1e-6)
    with pytest.raises(TouchlabError, match="contact depth"):
        slide.set_contact_depth(0.0)


class _Depth3(EdgePoseModel):
    """An edge_3d model predicting fixed (r mm, z mm, θ deg) for every frame."""

    @property
    def task(self):  # noqa: ANN201
        return task_of(compose("train", ["task=edge_3d"]).task)

    def predict(self, images: np.ndarray) -> np.ndarray:
        return np.tile([1.0, 2.5, 10.0], (len(images), 1))


def test_a_model_with_a_z_target_reports_the_contact_depth_and_an_edge_2d_one_none():
    estimate = ModelPerception(_Depth3())(np.zeros((2, 8, 8), dtype=np.uint8), POSE)
    assert (estimate.r, estimate.z, math.degrees(estimate.theta)) == pytest.approx((1 * MM, 2.5 * MM, 10.0))


class _TrueDepth(OraclePerception):
    """The oracle's r, θ and the pad's true depth below the disk's top at the contact."""

    def __init__(self, contour, top: float) -> None:  # noqa: ANN001
        super().__init__(contour)
        self.top = top

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        return replace(super().__call__(frames, pose), z=self.top - pose.z)


@pytest.mark.parametrize("hold", [True, False])
def test_a_shallow_slide_is_pressed_back_to_its_configured_depth(hold):
    cfg = compose("follow", ["motion=slide", "depth_offset_mm=-1.0", "policy=filtered",
                             f"policy.hold_depth={str(hold).lower()}"])
    with build_rig(cfg) as rig:
        contour, motion = rig.object.contour, follow_job.build_motion(cfg)
        settings = FollowSettings(step=3 * MM, max_steps=12, depth_setpoint=motion.contact_depth + 1.0 * MM)
        result = follow(rig.robot, rig.sensor, contour, motion, _TrueDepth(contour, rig.robot.surface_z),
                        build_kind("policy", cfg.policy), settings)
    rows = step_rows(result)
    depth = rows[:, STEP_COLUMNS.index("depth_mm")]
    assert depth[0] == pytest.approx(0.5)              # the row's Δ = -1 mm: 0.5 mm into the disk
    assert depth[-1] == pytest.approx(1.5 if hold else 0.5, abs=0.05)
    if hold:
        assert np.all(np.diff(depth) >= -1e-9) and depth[1] > depth[0]  # pressed deeper step by step
