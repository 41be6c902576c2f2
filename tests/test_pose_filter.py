"""PoseFilter: Kalman fusion of successive PoseEstimates weighs each by its inverse variance, carries the known
move with a process noise, and converges on a constant truth from noisy estimates."""
from __future__ import annotations

import math

import numpy as np
import pytest

from touchlab.errors import TouchlabError
from touchlab.filters import PoseFilter, PoseNoise, is_angle
from touchlab.perception.base import PoseEstimate

MM, DEG = 1e-3, math.radians(1.0)


def test_two_estimates_fuse_by_inverse_variance():
    still = PoseFilter(PoseNoise(process_m=0.0, process_rad=0.0, move_fraction=0.0))
    still.update(PoseEstimate({"pose_z": 2 * MM, "pose_Rx": 4 * DEG}, {"pose_z": 1 * MM, "pose_Rx": 2 * DEG}))
    fused = still.update(PoseEstimate({"pose_z": 4 * MM, "pose_Rx": 1 * DEG}, {"pose_z": 0.5 * MM, "pose_Rx": 2 * DEG}))
    # z: (2/1² + 4/0.5²) / (1/1² + 1/0.5²) = 18/5 = 3.6 mm, σ = 1/√5 mm; Rx: equal σ, the midpoint, σ/√2
    assert fused.get("pose_z") == pytest.approx(3.6 * MM) and fused.sigma("pose_z") == pytest.approx(MM / math.sqrt(5))
    assert fused.get("pose_Rx") == pytest.approx(2.5 * DEG)
    assert fused.sigma("pose_Rx") == pytest.approx(math.sqrt(2) * DEG)


def test_the_move_shifts_the_prediction_and_the_process_noise_widens_it():
    noise = PoseNoise(process_m=0.2 * MM, move_fraction=0.1)
    moving = PoseFilter(noise)
    moving.update(PoseEstimate({"pose_z": 2 * MM}, {"pose_z": 1 * MM}))
    fused = moving.update(PoseEstimate({"pose_z": 4 * MM}, {"pose_z": 1 * MM}), moved_by={"pose_z": 1 * MM,
                                                                                          "pose_x": 3 * MM})
    prior_var = 1.0 + 0.2 ** 2 + (0.1 * 1.0) ** 2  # mm²: the first σ², the process noise, 10 % of the 1 mm move
    expected = (3.0 / prior_var + 4.0 / 1.0) / (1 / prior_var + 1 / 1.0)  # the prediction is 2 + 1 = 3 mm
    assert fused.get("pose_z") == pytest.approx(expected * MM)
    assert fused.sigma("pose_z") == pytest.approx(math.sqrt(1 / (1 / prior_var + 1)) * MM)
    assert set(fused.values) == {"pose_z"}  # a move of a component it does not hold changes nothing


def test_an_estimate_without_sigma_takes_the_default_and_angles_fuse_across_the_wrap():
    noise = PoseNoise(process_m=0.0, process_rad=0.0, move_fraction=0.0, measure_rad=math.radians(3.0))
    yaw = PoseFilter(noise)
    yaw.update(PoseEstimate({"pose_Rz": math.radians(179.0)}))
    fused = yaw.update(PoseEstimate({"pose_Rz": math.radians(-179.0)}))
    assert abs(abs(math.degrees(fused.get("pose_Rz"))) - 180.0) < 1e-9  # not 0°
    assert fused.sigma("pose_Rz") == pytest.approx(math.radians(3.0) / math.sqrt(2))
    assert is_angle("shear_Rz") and is_angle("pose_Rx") and not is_angle("pose_z") and not is_angle("shear_x")
    with pytest.raises(TouchlabError, match="measure_m=0"):
        PoseNoise(measure_m=0.0)


def test_a_constant_truth_with_noisy_estimates_converges():
    rng = np.random.default_rng(0)
    truth = {"pose_z": 3.0 * MM, "pose_Rx": 5.0 * DEG, "pose_Ry": -2.0 * DEG}
    sigma = {"pose_z": 0.5 * MM, "pose_Rx": 2.0 * DEG, "pose_Ry": 2.0 * DEG}
    flt = PoseFilter(PoseNoise(process_m=0.01 * MM, process_rad=0.05 * DEG))
    raw, fused = [], []
    for step in range(200):
        noisy = {c: v + sigma[c] * rng.standard_normal() for c, v in truth.items()}
        estimate = flt.update(PoseEstimate(noisy, sigma), moved_by={})
        if step >= 100:
            raw.append([noisy[c] - truth[c] for c in truth])
            fused.append([estimate.get(c) - truth[c] for c in truth])
    raw_rms, fused_rms = (np.sqrt(np.mean(np.square(e), axis=0)) for e in (raw, fused))
    print(f"rms error of the estimates {raw_rms}, of the filter {fused_rms}")
    assert np.all(fused_rms < 0.3 * raw_rms)
    for column in truth:  # its σ has shrunk well below an estimate's and its error is within it
        assert estimate.sigma(column) < 0.3 * sigma[column]
        assert abs(estimate.get(column) - truth[column]) < 3 * estimate.sigma(column)
