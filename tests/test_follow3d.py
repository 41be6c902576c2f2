"""3-D following with the pose servo: the oracle's truth on known geometry, convergence on a tilted flat from a
tilted start, the follow job on the dome (COMPLETED, MLflow metrics and plot), the arm on the dome within the
issue's targets, the refusals of mismatched parts, and touchlab/SurfaceFollow-v0 against Gymnasium's checker."""
from __future__ import annotations

import math

import mlflow
import numpy as np
import pytest
from omegaconf import open_dict

from touchlab.config import compose
from touchlab.errors import TouchlabError
from touchlab.follow3d import Follow3DSettings, follow3d
from touchlab.follow_plugins import build_motion, build_pose_perception
from touchlab.jobs import follow as follow_job
from touchlab.object.surface import Route3D
from touchlab.perception.pose_oracle import edge_contact, surface_contact
from touchlab.plugins import build_kind
from touchlab.policy.base import Observation
from touchlab.perception.base import EdgeEstimate
from touchlab.pose import Pose
from touchlab.pose3d import frame_with_axis, pose_from_matrix, rot_x, rot_y
from touchlab.rig import build_rig

MM = 1e-3


def job_config(overrides: list[str]):  # noqa: ANN201
    cfg = compose("follow", overrides)
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg


def run_3d(overrides: list[str], **settings):  # noqa: ANN003, ANN201
    """A 3-D follow of the composed follow config's parts, through the loop alone."""
    cfg = job_config(overrides)
    with build_rig(cfg) as rig:
        policy = build_kind("policy", cfg.policy)
        result = follow3d(rig.robot, rig.sensor, rig.object, build_motion(cfg), build_pose_perception(cfg, rig.object),
                          policy, Follow3DSettings(**settings))
        return result, result.metrics(policy.setpoint_depth)


def test_oracle_reads_a_known_depth_and_tilt_on_the_incline():
    obj = build_kind("object", compose("follow", ["object=incline"]).object)
    x, y = 0.01, -0.005
    normal = obj.surface_normal(np.asarray(x), np.asarray(y)).reshape(3)
    point = np.array([x, y, float(obj.surface_height(np.asarray(x), np.asarray(y)))])
    frame = frame_with_axis(normal, [1.0, 0.3, 0.0]) @ rot_y(math.radians(-7)) @ rot_x(math.radians(5))
    pose = pose_from_matrix(point - 2.5 * MM * frame[:, 2], frame)
    truth = surface_contact(obj, pose)
    assert truth.depth == pytest.approx(2.5 * MM * math.cos(math.radians(5)) * math.cos(math.radians(7)), abs=1e-7)
    assert math.degrees(truth.roll) == pytest.approx(5.0, abs=1e-6)
    assert math.degrees(truth.pitch) == pytest.approx(-7.0, abs=1e-6)
    labels = truth.estimate().values  # touchlab.convention: pose_Rx = -roll, pose_Ry = +pitch
    assert math.degrees(labels["pose_Rx"]) == pytest.approx(-5.0, abs=1e-6)
    assert math.degrees(labels["pose_Ry"]) == pytest.approx(-7.0, abs=1e-6)


def test_oracle_reads_offset_and_yaw_on_a_straight_edge_like_the_planar_oracle():
    ys = np.linspace(-0.02, 0.02, 41)  # an edge along +y at x = 0, height 10 mm, the object on the -x side
    points = np.column_stack([0 * ys, ys, np.full_like(ys, 0.01)])
    route = Route3D.from_points(points, np.tile([0.0, 0.0, 1.0], (41, 1)),
                                edge_normals=np.tile([1.0, 0.0, 0.0], (41, 1)))
    pose = Pose(2 * MM, 0.003, 0.01 - 1.5 * MM, 0.0, 0.0, math.radians(12))
    _, truth = edge_contact(route, pose)
    assert truth.offset == pytest.approx(2 * MM)
    assert math.degrees(truth.yaw) == pytest.approx(12.0)
    assert truth.depth == pytest.approx(1.5 * MM)


def test_pose_servo_converges_on_a_tilted_flat_from_a_tilted_start():
    result, _ = run_3d(["object=incline", "policy=pose_servo", "motion=tap3d", "perception=pose_oracle"],
                       start_tilt=(math.radians(10), math.radians(-8)), start_depth=3.5 * MM, max_steps=10)
    first, last = result.records[0].truth, result.records[-1].truth
    assert math.degrees(first.tilt) == pytest.approx(math.degrees(math.acos(math.cos(math.radians(10))
                                                                            * math.cos(math.radians(8)))), abs=0.05)
    assert first.depth == pytest.approx(3.5 * MM * math.cos(math.radians(10)) * math.cos(math.radians(8)), abs=1e-5)
    assert abs(last.depth - 2 * MM) < 0.02 * MM
    assert math.degrees(last.tilt) < 0.05
    assert result.records[-1].progress > 20 * MM  # it stepped along the route meanwhile


def test_follow_job_follows_the_dome_and_logs_the_3d_numbers(outputs, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # outside a Hydra app the job writes steps.csv and the plot into the current folder
    cfg = job_config(["+experiment=surface_dome", "object.route_tilt_deg=10"])
    metrics = follow_job.run(cfg)
    printed = capsys.readouterr().out
    assert "surface_dome: COMPLETED" in printed and "mean |depth error|" in printed
    assert metrics["completed"] == 1.0
    assert metrics["mae_depth_mm"] < 0.05 and metrics["mae_tilt_deg"] < 1.0
    assert metrics["route_length_mm"] == pytest.approx(2 * 80 * math.sin(math.radians(10)), rel=0.02)
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    [run] = mlflow.search_runs(experiment_names=["follow"], output_format="list")
    assert run.data.tags["touchlab.follow"] == "3d-surface"
    assert run.data.metrics["mae_tilt_deg"] == pytest.approx(metrics["mae_tilt_deg"])
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id)}
    assert {"trajectory.png", "steps.csv"} <= artifacts
    assert (tmp_path / "steps.csv").read_text().splitlines()[0].startswith("step,x_mm,y_mm,z_mm,roll_deg")


def test_mismatched_parts_are_refused_with_the_fix():
    with pytest.raises(TouchlabError, match="policy=pose_servo"):
        follow_job.run(job_config(["object=dome", "perception=oracle", "tracking.enabled=false"]))
    with pytest.raises(TouchlabError, match="policy=servo"):
        follow_job.run(job_config(["policy=pose_servo", "perception=oracle", "tracking.enabled=false"]))
    with pytest.raises(TouchlabError, match="motion=tap3d"):
        run_3d(["object=dome", "policy=pose_servo", "perception=pose_oracle"], max_steps=2)
    with pytest.raises(TouchlabError, match="perception=pose_oracle"):
        run_3d(["object=dome", "policy=pose_servo", "motion=tap3d", "perception=oracle"], max_steps=2)
    policy = build_kind("policy", compose("follow", ["policy=pose_servo"]).policy)
    with pytest.raises(TouchlabError, match="3-D object"):
        policy.decide(Observation(EdgeEstimate(0.0, 0.0), Pose()))


@pytest.mark.slow
def test_arm_follows_the_dome_with_oracle_perception_within_the_targets():
    result, metrics = run_3d(["+experiment=surface_dome", "robot=arm"])
    assert result.completed, result.reason
    assert metrics["mae_depth_mm"] <= 0.3
    assert metrics["mae_tilt_deg"] <= 2.0


def test_surface_follow_env_passes_the_gymnasium_checker():
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    import touchlab.envs  # noqa: F401  (registers the ids)

    env = gymnasium.make("touchlab/SurfaceFollow-v0", overrides=["object.route_tilt_deg=10"], observe_pose=True)
    try:
        check_env(env.unwrapped, skip_render_check=True)
        _, info = env.reset(seed=3)
        assert info["depth_error_mm"] == pytest.approx(0.0, abs=1e-6) and info["tilt_error_deg"] < 1e-3
        assert env.action_space.shape == (3,)
    finally:
        env.close()


def test_table3d_lays_out_the_errors_and_a_failure():
    from touchlab.report import RunRow, is_3d_row, table3d

    surface = RunRow("a", "surface_dome-arm", {"row.experiment": "dome (surface)", "row.mode": "tapping",
                                               "robot.name": "arm", "perception.name": "pose_oracle"},
                     {"completed": 1.0, "steps": 28.0, "distance_mm": 92.4, "route_length_mm": 97.7,
                      "mae_depth_mm": 0.1912, "mae_tilt_deg": 0.457}, {"touchlab.follow": "3d-surface"})
    edge = RunRow("b", "edge3d_ring-sim", {"row.experiment": "ring (edge)", "row.mode": "sliding", "robot.name": "sim",
                                           "perception.name": "pose_oracle"},
                  {"completed": 0.0, "steps": 9.0, "progress_mm": 21.0, "route_length_mm": 283.0, "mae_depth_mm": 0.5,
                   "mae_tilt_deg": 1.0, "mae_offset_mm": 4.25, "mae_yaw_deg": 12.5},
                  {"touchlab.follow": "3d-edge", "failure_reason": "lost the edge at step 8: offset"})
    planar = RunRow("c", "table1_tap_rinit_0", {}, {"completed": 1.0}, {})
    assert [is_3d_row(r) for r in (surface, edge, planar)] == [True, True, False]
    header, body = table3d([surface, edge])
    assert dict(zip(header, body[0])) == dict(zip(header, [
        "dome (surface)", "tapping", "arm", "pose_oracle", "yes", "28", "92", "98", "0.191", "0.46", "–", "–"]))
    assert body[1][4] == "no (21 of 283 mm: lost the edge at step 8)"
    assert body[1][10:] == ["4.250", "12.50"]


def test_the_surface_preset_follows_every_3d_experiment_on_both_robots():
    from touchlab.config_dirs import experiments_matching
    from touchlab.schema import check_config

    cfg = compose("reproduce", ["preset=surface"])
    check_config("reproduce", cfg)
    assert cfg.preset.perception == "pose_oracle" and list(cfg.preset.robots) == ["sim", "arm"]
    names = experiments_matching(list(cfg.preset.follow))
    assert {"surface_dome", "surface_dome_slide", "edge3d_ring", "edge3d_turning_prism_slide"} <= set(names)
    assert not any(name.startswith("table1_") for name in names)
    with pytest.raises(TouchlabError, match="preset.perception"):
        check_config("reproduce", compose("reproduce", ["preset=surface", "preset.perception=nothing"]))


def test_an_agent_on_the_true_pose_completes_the_dome_in_the_env():
    import gymnasium

    import touchlab.envs  # noqa: F401  (registers the ids)
    from touchlab.pose3d import normal_in_sensor, rotation_vector

    env = gymnasium.make("touchlab/SurfaceFollow-v0", max_depth_mm=2.0, max_tilt_deg=10.0)
    try:
        _, info = env.reset(seed=0)
        tilts, done = [], False
        while not done:  # press back to the set-point, tilt the sensor's axis onto the true normal
            normal = normal_in_sensor(math.radians(info["true_roll_deg"]), math.radians(info["true_pitch_deg"]))
            tilt = rotation_vector(np.array([0.0, 0.0, 1.0]), normal)
            action = np.clip([-info["depth_error_mm"] / 2.0, *(tilt[:2] / math.radians(10.0))], -1, 1)
            _, _, terminated, truncated, info = env.step(action.astype(np.float32))
            done = terminated or truncated
            tilts.append(info.get("tilt_error_deg", math.nan))
        assert info["is_success"], info["reason"]
        assert np.mean(tilts) < 3.0  # one step's turn of the dome (2.1°) behind, no more
    finally:
        env.close()
