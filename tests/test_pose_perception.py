"""A Gaussian head's σ reaches perception: the ``model`` perception's EdgeEstimate spreads and the ``pose_model``
perception's PoseEstimate (SI, keyed by label column), built from a model file by its config."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from touchlab.config import compose
from touchlab.model.cnn import CnnA
from touchlab.model.ensemble import EnsembleModel
from touchlab.model.store import save_model
from touchlab.perception.model import ModelPerception
from touchlab.perception.pose_model import ModelPosePerception
from touchlab.plugins import build
from touchlab.perception.base import PosePerception
from touchlab.pose import Pose
from touchlab.task import builtin_task

SIZE = 8
POSE = Pose(0, 0, 0, 0, 0, 0)
FRAMES = np.zeros((3, SIZE, SIZE), np.uint8)


def gaussian_constant(task_name: str, means: list[float], stds: list[float], head: str = "gaussian") -> CnnA:
    """A Gaussian CnnA whose every image gives ``means`` with σ ``stds`` (task units): zero last-layer
    weights, the means and log-variances in its bias, unit target normalisation."""
    task = builtin_task(task_name)
    model = CnnA(conv_channels=[2], dense=4, image_size=(SIZE, SIZE), task=task, head=head).eval()
    bias = list(means) + ([2 * math.log(s) for s in stds] if head == "gaussian" else [])
    with torch.no_grad():
        model.head[-1].weight.zero_()
        model.head[-1].bias.copy_(torch.tensor(bias))
    return model


def test_the_model_perception_reports_a_gaussian_heads_sigma_as_its_spread():
    estimate = ModelPerception(gaussian_constant("edge_3d", [2.0, 3.0, 10.0], [0.4, 0.1, 3.0]))(FRAMES, POSE)
    assert (estimate.r, estimate.z, math.degrees(estimate.theta)) == pytest.approx((2e-3, 3e-3, 10.0))
    assert estimate.r_spread == pytest.approx(0.4e-3, rel=1e-5)
    assert math.degrees(estimate.theta_spread) == pytest.approx(3.0, rel=1e-5)
    plain = ModelPerception(gaussian_constant("edge_3d", [2.0, 3.0, 10.0], [], head="mse"))(FRAMES, POSE)
    assert plain.r == pytest.approx(2e-3) and plain.r_spread == 0.0 and plain.theta_spread == 0.0


def test_an_ensemble_of_gaussian_heads_spreads_by_their_sigma_and_their_disagreement():
    pair = EnsembleModel([gaussian_constant("edge_2d", [1.0, 10.0], [0.3, 2.0]),
                          gaussian_constant("edge_2d", [3.0, 20.0], [0.3, 2.0])])
    estimate = ModelPerception(pair)(FRAMES, POSE)
    assert estimate.r == pytest.approx(2e-3) and math.degrees(estimate.theta) == pytest.approx(15.0)
    assert estimate.r_spread == pytest.approx(math.sqrt(0.3 ** 2 + 1.0 ** 2) * 1e-3, rel=1e-5)
    assert math.degrees(estimate.theta_spread) == pytest.approx(math.sqrt(2.0 ** 2 + 5.0 ** 2), rel=1e-5)


def test_the_pose_model_perception_gives_every_target_in_si_with_its_sigma_and_builds_from_a_model_file(tmp_path):
    model = gaussian_constant("surface_3d", [3.0, 5.0, -10.0], [0.1, 0.5, 2.0])
    estimate = ModelPosePerception(model)(FRAMES, POSE)
    assert set(estimate.values) == set(estimate.spread) == {"pose_z", "pose_Rx", "pose_Ry"}
    assert [estimate.get(c) for c in ("pose_z", "pose_Rx", "pose_Ry")] == pytest.approx(
        [3e-3, math.radians(5.0), math.radians(-10.0)], rel=1e-6)
    assert [estimate.sigma(c) for c in ("pose_z", "pose_Rx", "pose_Ry")] == pytest.approx(
        [0.1e-3, math.radians(0.5), math.radians(2.0)], rel=1e-5)
    config = {"_target_": "touchlab.model.cnn.CnnA", "name": "tiny", "conv_channels": [2], "dense": 4,
              "image_size": [SIZE, SIZE], "head": "gaussian", "task": model.task.to_config()}
    path = save_model(model, config, tmp_path / "model.pt")
    cfg = compose("follow", ["perception=pose_model", f"model_path={path}", "threads=1", "device=cpu"])
    built = build(cfg.perception, PosePerception, "perception", surface=None)
    again = built(FRAMES, POSE)
    assert again.values == pytest.approx(estimate.values) and again.spread == pytest.approx(estimate.spread)
    five = ModelPosePerception(gaussian_constant("edge_5d", [1.0, 2.0, 3.0, 4.0, 30.0], [], head="mse"))
    plain = five(FRAMES, POSE)
    assert plain.get("pose_x") == pytest.approx(1e-3) and plain.get("pose_Rz") == pytest.approx(math.radians(30))
    assert plain.spread == {} and plain.sigma("pose_x") == 0.0


def test_an_edge_5d_models_labels_are_the_edge_pose_the_oracle_reports_and_the_servo_reads():
    """A tap the edge_5d collection labels (r, z, Rx, Ry, θ) on the disk's edge is, to the 3-D oracle on a route
    along that edge, offset r, depth z, tilt (Rx, Ry) and yaw θ: an edge_5d model's reading, through the
    pose_model perception, is the pose_x / pose_Rz offset and yaw the pose servo needs on a 3-D edge."""
    from touchlab.convention import sim_tilt
    from touchlab.object.disk import Disk
    from touchlab.object.surface import Route3D
    from touchlab.perception.pose_oracle import edge_contact

    contour = Disk().contour
    n = len(contour.points)
    route = Route3D.from_points(np.column_stack([contour.points, np.zeros(n)]), np.tile([0.0, 0.0, 1.0], (n, 1)),
                                closed=True, edge_normals=np.column_stack([contour.normals, np.zeros(n)]))
    index = contour.index_facing(math.pi / 2)  # the collection's 12 o'clock
    rng = np.random.default_rng(0)
    for _ in range(20):
        r, z = rng.uniform(-6.0, 9.0), rng.uniform(1.5, 5.0)       # mm: the task's ranges
        rx, ry, theta = rng.uniform(-15.0, 15.0), rng.uniform(-15.0, 15.0), rng.uniform(-45.0, 45.0)  # deg
        # the pose the collection taps for these labels (touchlab.jobs.collect.tap_poses, disk: tap_inset 0)
        pose = contour.edge_pose(index, r * 1e-3, math.radians(theta), -z * 1e-3,
                                 *sim_tilt(math.radians(rx), math.radians(ry)))
        truth = edge_contact(route, pose)[1].estimate()
        read = ModelPosePerception(gaussian_constant("edge_5d", [r, z, rx, ry, theta], [], head="mse"))(FRAMES, pose)
        for column, tolerance in (("pose_x", 2e-5), ("pose_z", 2e-5), ("pose_Rx", 1e-6), ("pose_Ry", 1e-6),
                                  ("pose_Rz", 1e-3)):  # m, rad: the yaw within the contour polyline's 0.06°
            assert read.get(column) == pytest.approx(truth.get(column), abs=tolerance), column
