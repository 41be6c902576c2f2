"""Calibration of tactip_sim against a reference: the comparison, the fit, and `touchlab calibrate` end to end."""
import csv
import math
import subprocess

import mlflow
import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import TOUCHLAB, cli_env
from touchlab.calibration import (Contact, contact_set, cosine_similarity, fit_constants, measure_fields,
                                  relative_error, run_contact, size_ratios)
from touchlab.config import CONF_DIR, compose
from touchlab.errors import TouchlabError
from touchlab.jobs import calibrate as calibrate_job
from touchlab.motion import Tap
from touchlab.robot.sim import SimRobot
from touchlab.sensor.tactip_sim import TactipSim

MM = 1e-3


def test_cosine_similarity_and_relative_error_of_pin_fields():
    field = np.random.default_rng(0).normal(size=(127, 2))
    assert cosine_similarity(field, 3 * field) == pytest.approx(1.0)
    assert cosine_similarity(field, -field) == pytest.approx(-1.0)
    assert cosine_similarity(field, np.zeros_like(field)) == 0.0
    assert math.isnan(cosine_similarity(np.zeros_like(field), np.zeros_like(field)))  # no contact in either: no say
    assert relative_error([field], [field]) == 0.0 and relative_error([field], [2 * field]) == pytest.approx(1.0)
    assert relative_error([field, field], [2 * field, 1.5 * field], weights=[0.0, 1.0]) == pytest.approx(0.25)
    assert relative_error([field, field], [2 * field, 1.5 * field], weights=[1.0, 3.0]) == pytest.approx(0.4375)
    assert size_ratios([field, np.zeros_like(field)], [0.9 * field, field])[0] == pytest.approx(0.9)
    assert math.isnan(size_ratios([np.zeros_like(field)], [field])[0])  # the reference did not move


def test_contacts_that_touch_nothing_in_either_sensor_are_left_out_of_the_means():
    cos = np.array([0.9, 0.8, np.nan, 0.7])
    kinds = np.array(["tap", "tap", "tap", "slide"])
    m = calibrate_job._metrics(cos, cos, kinds, 0.2, 0.1)
    assert m["untouched_contacts"] == 1
    assert m["cosine_after"] == pytest.approx(0.8) and m["cosine_after_taps"] == pytest.approx(0.85)
    assert m["cosine_after_slides"] == pytest.approx(0.7)


def test_the_contact_set_is_every_press_then_one_slide_per_direction():
    contacts = contact_set([-3, 0], [0, 30], [1.5], [0, 90, 180], 0.0, 1.5, 6.0, 10)
    assert [c.kind for c in contacts] == ["tap"] * 4 + ["slide"] * 3
    assert contacts[3].theta == pytest.approx(math.radians(30)) and contacts[5].slide_direction == pytest.approx(math.pi / 2)


def test_a_lift_is_each_press_short_of_its_depth_read_on_the_way_up():
    contacts = contact_set([-3, 0], [0], [1.5, 3.5], [90], 0.0, 1.5, 6.0, 10, lift_mm=[1.5])
    assert [c.kind for c in contacts] == ["tap"] * 4 + ["lift"] * 2 + ["slide"]  # 1.5 mm presses cannot rise 1.5 mm
    assert all(c.depth == pytest.approx(3.5 * MM) and c.lift == pytest.approx(1.5 * MM) for c in contacts[4:6])
    assert "lifted 1.5 mm" in contacts[4].label


def test_tap_frame_contacts_are_the_kept_frames_of_one_tap_per_pose(world, disk):
    contacts = contact_set([], [0], [1.5], [], 0.0, 1.5, 6.0, 10, tap_r_mm=[-3, 0], tap_theta_deg=[0], frames_kept=5)
    assert [c.kind for c in contacts] == ["frame"] * 10 and [c.frame for c in contacts[:5]] == [0, 1, 2, 3, 4]
    assert contacts[5].r == pytest.approx(0.0) and contacts[0].depth == pytest.approx(3.5 * MM)
    assert "kept frame 3" in contacts[2].label
    sensor = TactipSim(world, noise_std=0.0)
    fields = measure_fields(SimRobot(world), sensor, disk.contour, disk.contour.index_facing(math.pi / 2), contacts,
                            Tap(), frames_kept=5)
    sizes = [float(np.linalg.norm(f)) for f in fields]
    assert np.argmax(sizes[:5]) == 2 and np.argmax(sizes[5:]) == 2  # the window is centred on the tap's peak
    assert sizes[1] < sizes[2] > sizes[3] and min(sizes) > 1.0  # pixels: every kept frame is in contact
    assert sizes[7] < sizes[2]  # at r = 0 less of the pad is on the object than at r = -3 mm
    with pytest.raises(ValueError, match="tap motion"):
        measure_fields(SimRobot(world), sensor, disk.contour, 0, contacts[:1])


def test_hysteresis_contacts_are_each_taps_way_up_minus_its_way_down(world, disk):
    contacts = contact_set([], [0], [1.5], [], 0.0, 1.5, 6.0, 10, tap_r_mm=[0], tap_theta_deg=[0], frames_kept=5,
                           hysteresis=True)
    assert [c.kind for c in contacts] == ["frame"] * 5 + ["hysteresis"] * 2
    assert [c.frame for c in contacts[5:]] == [0, 1]
    assert "way up − way down" in contacts[5].label
    robot, index = SimRobot(world), disk.contour.index_facing(math.pi / 2)
    for shear in (0.0, 0.3):
        sensor = TactipSim(world, noise_std=0.0, press_shear_mm=shear)
        fields = measure_fields(robot, sensor, disk.contour, index, contacts, Tap(), frames_kept=5)
        np.testing.assert_array_equal(fields[5], fields[4] - fields[0])  # kept frames 5 − 1, 4 − 2: the same depths
        np.testing.assert_array_equal(fields[6], fields[3] - fields[1])
        sizes = [float(np.linalg.norm(f)) for f in fields[5:]]
        if shear == 0:
            assert max(sizes) < 1e-3  # no hysteresis term: at one depth down and up are the same frame
        else:
            assert min(sizes) > 1.0  # pixels


def test_the_fit_recovers_press_shear_from_tap_frames(world, disk):
    """Press shear changes a tap's way down against its way up: a fit on tap frames finds its size."""
    robot, tap = SimRobot(world), Tap()
    contour, index = disk.contour, disk.contour.index_facing(math.pi / 2)
    contacts = contact_set([], [0], [1.5], [], 0.0, 1.5, 6.0, 10, tap_r_mm=[-3, 1.5], tap_theta_deg=[0])

    def measure(values):
        return measure_fields(robot, TactipSim(world, noise_std=0.0, **values), contour, index, contacts, tap)

    reference = measure({"press_shear_mm": 0.3})
    fit = fit_constants(measure, reference, {"press_shear_mm": 0.05}, {"press_shear_mm": (0.0, 1.0)}, 60)
    assert relative_error(reference, measure({"press_shear_mm": 0.0})) > 0.01  # without it the frames differ
    assert fit.values["press_shear_mm"] == pytest.approx(0.3, abs=0.01)
    assert fit.error < 1e-4


def test_the_fit_recovers_edge_shear_from_hysteresis_alone(world, disk):
    """Edge shear moves a tap's contact sideways between the way down and up: hysteresis contacts find its size."""
    robot, tap = SimRobot(world), Tap()
    contour, index = disk.contour, disk.contour.index_facing(math.pi / 2)
    contacts = [c for c in contact_set([], [0], [1.5], [], 0.0, 1.5, 6.0, 10, tap_r_mm=[-3, 1.5], tap_theta_deg=[30],
                                       hysteresis=True) if c.kind == "hysteresis"]

    def measure(values):
        return measure_fields(robot, TactipSim(world, noise_std=0.0, press_shear_mm=0.1, **values), contour, index,
                              contacts, tap)

    reference = measure({"edge_shear_mm": 0.2})
    fit = fit_constants(measure, reference, {"edge_shear_mm": 0.05}, {"edge_shear_mm": (0.0, 1.0)}, 60)
    assert relative_error(reference, measure({"edge_shear_mm": 0.0})) > 0.1  # without it the hysteresis differs
    assert fit.values["edge_shear_mm"] == pytest.approx(0.2, abs=0.01)


def test_a_calibration_whose_every_contact_has_weight_zero_stops_before_simulating(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = compose("calibrate", ["weights.tap=0", "weights.slide=0", "weights.frame=0", "tracking.enabled=false"])
    with pytest.raises(TouchlabError, match=r"every contact of this set has weight 0.*frame, slide, tap"):
        calibrate_job.run(cfg)
    assert not list(tmp_path.iterdir())  # nothing was run or written


def test_a_lift_reads_the_unloading_field(world, disk):
    """Without press shear the fast sensor has no hysteresis: 3.5 mm lifted 1.5 mm is the 2 mm press; with it, not."""
    robot = SimRobot(world)
    contour, index = disk.contour, disk.contour.index_facing(math.pi / 2)
    lift, press = Contact(0.0, 0.0, 3.5 * MM, lift=1.5 * MM), Contact(0.0, 0.0, 2.0 * MM)
    fields = {}
    for shear in (0.0, 0.3):
        sensor = TactipSim(world, noise_std=0.0, press_shear_mm=shear)
        fields[shear] = [run_contact(robot, sensor, contour, index, c) for c in (lift, press)]
    np.testing.assert_allclose(fields[0.0][0], fields[0.0][1], atol=1e-9)
    assert np.abs(fields[0.0][0]).max() > 1.0  # pixels: the contact moved the pins
    assert relative_error([fields[0.3][1]], [fields[0.3][0]]) > 0.1


def test_the_fit_recovers_constants_a_reference_was_made_with(world, disk):
    """A tactip_sim with known constants as the reference: the search must find them again."""
    robot = SimRobot(world)
    contour, index = disk.contour, disk.contour.index_facing(math.pi / 2)
    contacts = [Contact(r * MM, 0.0, 2.5 * MM) for r in (-3.0, 0.0, 3.0)]
    contacts.append(Contact(-2 * MM, 0.0, 1.5 * MM, math.pi / 2, 4 * MM, 8))
    truth = {"membrane_sigma_mm": 3.0, "shear_max_mm": 0.5}

    def measure(values):
        sensor = TactipSim(world, noise_std=0.0, **values)
        return [run_contact(robot, sensor, contour, index, c) for c in contacts]

    reference = measure(truth)
    start = {"membrane_sigma_mm": 2.0, "shear_max_mm": 1.0}
    fit = fit_constants(measure, reference, start, {"membrane_sigma_mm": (0.5, 6.0), "shear_max_mm": (0.0, 3.0)}, 120)
    assert relative_error(reference, measure(start)) > 0.05  # the start is measurably wrong
    assert fit.values["membrane_sigma_mm"] == pytest.approx(3.0, rel=0.03)
    assert fit.values["shear_max_mm"] == pytest.approx(0.5, abs=0.03)
    assert fit.error < 1e-3


@pytest.mark.integration
def test_touchlab_calibrate_fits_logs_and_writes_a_new_option_not_the_package(tmp_path, outputs):
    packaged = (CONF_DIR / "sensor" / "tactip_sim.yaml").read_bytes()
    mine = tmp_path / "mine"  # the user's config folder, made by calibrate
    env = cli_env(outputs) | {"TOUCHLAB_CONF": str(mine)}
    proc = subprocess.run([TOUCHLAB, "calibrate", "taps.r_mm=[-3,0]", "taps.theta_deg=[0]", "taps.depth_mm=[2.5]",
                           "taps.lift_mm=[1.0]", "slides.directions_deg=[90]", "tap_frames.r_mm=[0]",
                           "tap_frames.theta_deg=[0]", "tap_frames.hysteresis=true", "match_dot_size=true",
                           "max_evaluations=12", "fit=[membrane_sigma_mm,press_shear_length_mm]"],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    (run,) = mlflow.search_runs(experiment_names=["calibrate"], output_format="list")
    m = run.data.metrics
    assert run.info.status == "FINISHED" and m["evaluations"] >= 1
    assert m["error_after"] <= m["error_before"] and 0 < m["size_ratio_after"] < 3
    assert -1 <= m["cosine_before"] <= 1 and -1 <= m["cosine_after"] <= 1
    assert {"cosine_before_taps", "cosine_after_lifts", "cosine_after_slides", "cosine_after_frames",
            "cosine_after_hysteresis", "error_after_hysteresis"} <= set(m)
    sigma = m["fitted_membrane_sigma_mm"]
    assert m["dot_size_ratio_after"] == pytest.approx(1.0, abs=1e-6) and m["dot_size_ratio_before"] > 1.0  # longer pins
    dots = f"dot_radius_mm: {round(m['fitted_dot_radius_mm'], 4):g}"
    option = mine / "sensor" / "tactip_sim_calibrated.yaml"
    assert dots in option.read_text()
    assert 0.5 <= sigma <= 8.0
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id)}
    assert {"pin_fields.png", "contacts.csv", "tactip_sim_calibrated.yaml"} <= artifacts
    run_folder = next((outputs / "runs" / "calibrate").iterdir())
    with open(run_folder / "contacts.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["kind"] for r in rows] == ["tap", "tap", "lift", "lift", "slide"] + ["frame"] * 7 + ["hysteresis"] * 3
    assert [r["lift_mm"] for r in rows[:5]] == ["0", "0", "1", "1", "0"]
    assert [r["frame"] for r in rows[4:]] == ["", "1", "2", "3", "4", "5", "6", "7", "1", "2", "3"]
    assert all(0 < float(r["size_ratio_after"]) < 3 for r in rows if r["cosine_after"])
    assert OmegaConf.load(run_folder / "tactip_sim_calibrated.yaml").membrane_sigma_mm == pytest.approx(sigma, abs=1e-4)
    installed = option.read_text()
    assert installed == (run_folder / "tactip_sim_calibrated.yaml").read_text()  # the run keeps the same option
    assert f"membrane_sigma_mm: {round(sigma, 4):g}" in installed and "\nname: tactip_sim_calibrated\n" in installed
    assert "# calibration: calibrated to tactip_flex" in installed and run.info.run_id in installed
    assert installed.count("# calibration:") == 1
    installed_cfg = OmegaConf.load(option)
    assert installed_cfg.membrane_sigma_mm == pytest.approx(round(sigma, 4))
    assert installed_cfg.press_shear_length_mm == pytest.approx(round(m["fitted_press_shear_length_mm"], 4))  # a number
    assert (CONF_DIR / "sensor" / "tactip_sim.yaml").read_bytes() == packaged  # the packaged option untouched
    assert f"--config-dir {mine} sensor=tactip_sim_calibrated" in proc.stdout
    with pytest.MonkeyPatch.context() as mp:  # every job now finds the option in the user's folder
        mp.setenv("TOUCHLAB_CONF", str(mine))
        cfg = compose("collect", ["sensor=tactip_sim_calibrated"])
    assert cfg.sensor.name == "tactip_sim_calibrated" and cfg.sensor.membrane_sigma_mm == pytest.approx(round(sigma, 4))


def test_calibrating_a_sensor_without_markers_names_it(tmp_path, monkeypatch, world):
    """Calibration compares marker fields: a sensor that reports none is refused by name (the base contract)."""
    from touchlab.sensor.camera import CameraSensor

    assert TactipSim(world).has_pins() and CameraSensor.reference_pins is None
    monkeypatch.chdir(tmp_path)
    cfg = compose("calibrate", ["sensor=gelsight_sim", "fit=[gel_sigma_mm]", "+bounds.gel_sigma_mm=[0.2,2.0]",
                                "tracking.enabled=false"])
    with pytest.raises(TouchlabError, match=r"sensor=gelsight_sim reports no marker \(pin\) positions"):
        calibrate_job.run(cfg)
