"""Evaluation numbers: the paper's summary and the error at each frame position of a tap."""
from __future__ import annotations

import numpy as np
import pytest

from touchlab.jobs.evaluate import Errors, ensemble_metrics


def test_errors_by_frame_are_the_central_taps_bias_and_mae_at_each_frame_position():
    # three taps of three frames: two in the central band (|r| <= 3 mm), one outside it
    true = np.repeat([[1.0, 0.0], [-2.0, 10.0], [6.0, 0.0]], 3, axis=0)
    r_error = np.array([0.5, 0.0, -0.5,   0.3, 0.0, -0.1,   9.0, 9.0, 9.0])
    pred = true + np.column_stack([r_error, np.full(9, 2.0)])
    errors = Errors(true, pred, central_band_mm=3.0, frames_per_tap=3)
    by_frame = errors.by_frame()
    np.testing.assert_allclose(by_frame["bias_r_mm"], [0.4, 0.0, -0.3])
    np.testing.assert_allclose(by_frame["mae_r_mm"], [0.4, 0.0, 0.3])
    summary = errors.summary()
    assert summary["central_mae_r_mm"] == pytest.approx(np.abs(r_error[:6]).mean())
    assert summary["mae_theta_deg"] == pytest.approx(2.0) and summary["central_frames"] == 6


def test_no_central_tap_gives_nan_by_frame():
    true = np.repeat([[8.0, 0.0]], 2, axis=0)
    by_frame = Errors(true, true + 1.0, central_band_mm=3.0, frames_per_tap=2).by_frame()
    assert np.isnan(by_frame["bias_r_mm"]).all() and np.isnan(by_frame["mae_r_mm"]).all()


def test_ensemble_metrics_are_each_members_central_error_and_their_spread():
    true = np.array([[0.0, 0.0], [1.0, 10.0], [5.0, 0.0]])  # the last frame is outside the central band
    members = np.stack([true + [[1.0, 2.0], [1.0, 2.0], [9.0, 9.0]],
                        true + [[-1.0, 0.0], [-3.0, 0.0], [9.0, 9.0]]])
    metrics = ensemble_metrics(true, members, central_band_mm=3.0)
    assert metrics["ensemble_size"] == 2
    assert metrics["member0_central_mae_r_mm"] == pytest.approx(1.0)
    assert metrics["member1_central_mae_r_mm"] == pytest.approx(2.0)
    assert metrics["member0_central_mae_theta_deg"] == pytest.approx(2.0)
    assert metrics["central_member_spread_r_mm"] == pytest.approx((1.0 + 2.0) / 2)  # std of ±1 and of 1, -3
    assert metrics["central_member_spread_theta_deg"] == pytest.approx(1.0)


def test_uncertainty_metrics_are_the_mean_sigma_the_one_sigma_coverage_and_sigmas_correlation_with_the_error():
    from touchlab.jobs.evaluate import uncertainty_metrics
    from touchlab.task import builtin_task

    err = np.array([[0.1, 1.0], [-0.3, -2.0], [0.5, 0.5], [-0.05, 4.0]])
    std = np.array([[0.2, 1.0], [0.2, 1.0], [0.6, 1.0], [0.1, 2.0]])
    metrics = uncertainty_metrics(err, std, builtin_task("edge_2d"))
    assert metrics["mean_std_r_mm"] == pytest.approx(0.275) and metrics["mean_std_theta_deg"] == pytest.approx(1.25)
    assert metrics["coverage_1sigma_r_mm"] == pytest.approx(0.75)  # |−0.3| > 0.2; the rest within σ
    assert metrics["coverage_1sigma_theta_deg"] == pytest.approx(0.5)  # 1.0 ≤ 1.0 and 0.5 ≤ 1.0
    assert metrics["std_error_corr_r_mm"] == pytest.approx(np.corrcoef(std[:, 0], np.abs(err[:, 0]))[0, 1])
    assert metrics["std_error_corr_r_mm"] > 0.5
