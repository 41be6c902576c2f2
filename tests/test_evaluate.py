"""Evaluation numbers: the paper's summary and the error at each frame position of a tap."""
from __future__ import annotations

import numpy as np
import pytest

from touchlab.jobs.evaluate import Errors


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
