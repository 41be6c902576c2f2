"""``touchlab reproduce``'s follows through the Hydra launcher, and its reuse of trained models on a re-run."""
from __future__ import annotations

import json
from hashlib import sha256
from pathlib import Path

import pytest
from hydra import initialize_config_dir
from omegaconf import open_dict

from touchlab import step_cache
from touchlab.config import CONF_DIR, compose
from touchlab.errors import TouchlabError
from touchlab.jobs import collect as collect_job
from touchlab.jobs import follow, reproduce
from touchlab.jobs import train as train_job
from touchlab.jobs.steps import training_inputs
from touchlab.launch import launch_runs
from touchlab.parallel import resolve_jobs
from touchlab.tracking import run_dir


def follow_runs(outputs: Path, uri: str) -> list[tuple[str, list[str]]]:
    common = [f"tracking.uri={uri}", "tracking.experiment=reproduce", f"paths.outputs={outputs}",
              "perception=oracle", "max_steps=4"]
    return [("disk", [*common, "label=disk"]), ("clover", [*common, "label=clover", "object=clover"]),
            ("bad", [*common, "label=bad", "r_init_mm=99"])]


@pytest.mark.slow
@pytest.mark.parametrize("n_jobs", [1, 2])
def test_launched_follows_are_children_of_the_parent_and_a_failure_keeps_the_others(outputs, n_jobs):
    import mlflow

    uri = f"sqlite:///{outputs}/mlflow.db"
    outputs.mkdir(parents=True)
    mlflow.set_tracking_uri(uri)
    mlflow.set_experiment("reproduce")
    with mlflow.start_run(run_name="reproduce-parent") as parent:  # as reproduce's own run, active here
        outcomes = launch_runs("follow", follow.run, follow_runs(outputs, uri), outputs / "steps", n_jobs,
                               parent.info.run_id)
    assert [o.label for o in outcomes] == ["disk", "clover", "bad"]
    good, bad = outcomes[:2], outcomes[2]
    assert all(o.error is None and o.result["steps"] == 4 and o.seconds > 0 for o in good)
    assert good[0].result["contour_length_mm"] != good[1].result["contour_length_mm"]  # each its own object
    assert bad.result is None and "r_init_mm=99" in bad.error
    children = mlflow.search_runs(experiment_names=["reproduce"], output_format="list",
                                  filter_string=f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    assert sorted((c.info.run_name, c.info.status) for c in children) == [("clover", "FINISHED"), ("disk", "FINISHED")]
    assert all((outputs / "steps" / label / "steps.csv").is_file() for label in ("disk", "clover"))


def enter_hydra(request) -> None:
    """Hydra initialised on touchlab's configs until the test ends, as inside `touchlab reproduce` (after
    any ``compose``, which initialises Hydra itself)."""
    hydra = initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3")
    hydra.__enter__()
    request.addfinalizer(lambda: hydra.__exit__(None, None, None))


def test_follow_jobs_auto_is_the_cores_at_most_the_runs():
    assert resolve_jobs("auto", 1) == 1 and 1 <= resolve_jobs("auto", 64) <= 64 and resolve_jobs(3, 30) == 3
    for bad in (0, -1, "two", 1.5, True):
        with pytest.raises(TouchlabError, match="follow_jobs=.*auto"):
            resolve_jobs(bad, 5)


def test_a_trained_model_is_reused_only_while_its_config_and_dataset_are_unchanged(outputs, tmp_path, capsys,
                                                                                  monkeypatch, request):
    cfg = compose("reproduce", ["preset=quick", f"workdir={tmp_path / 'work'}"])
    retrain = compose("reproduce", ["preset=quick", f"workdir={tmp_path / 'work'}", "retrain=true"])
    datasets = tmp_path / "work" / "datasets"
    datasets.mkdir(parents=True)
    (datasets / "train.h5").write_bytes(b"taps")
    steps = reproduce.Steps(cfg, total=1)
    overrides = ["model=cnn_a", f"datasets_dir={datasets}", "dataset=train", "max_epochs=2"]
    trained: list[str] = []

    def fake_train(sub_cfg):  # stands in for the training (what is tested is the decision to train)
        trained.append(str(sub_cfg.max_epochs))
        path = run_dir() / "model.pt"
        path.write_bytes(b"weights")
        return path

    monkeypatch.setattr(train_job, "run", fake_train)
    enter_hydra(request)
    model = steps.train("train-cnn_a", overrides)
    assert steps.train("train-cnn_a", overrides) == model and trained == ["2"]
    assert "reusing" in capsys.readouterr().out
    stored = json.loads((model.parent / "model.fingerprint.json").read_text())
    assert stored["complete"]
    assert stored["request"]["inputs"] == {str(datasets / "train.h5"): sha256(b"taps").hexdigest()}
    steps.train("train-cnn_a", [*overrides[:-1], "max_epochs=3"])  # another config
    (datasets / "train.h5").write_bytes(b"other taps")             # another dataset
    steps.train("train-cnn_a", [*overrides[:-1], "max_epochs=3"])
    assert trained == ["2", "3", "3"]
    reproduce.Steps(retrain, total=1).train("train-cnn_a", [*overrides[:-1], "max_epochs=3"])
    assert trained == ["2", "3", "3", "3"]


def test_a_collection_is_reused_only_for_the_request_it_was_made_from(outputs, tmp_path, capsys, monkeypatch,
                                                                      request):
    steps = reproduce.Steps(compose("reproduce", ["preset=quick", f"workdir={tmp_path / 'work'}"]), total=9)
    enter_hydra(request)
    datasets = tmp_path / "work" / "datasets"
    collected: list[tuple[int, int, bool]] = []
    interrupt = []

    def fake_collect(sub_cfg):  # stands in for the collection (what is tested is the decision to collect)
        collected.append((int(sub_cfg.taps), int(sub_cfg.seed), bool(sub_cfg.overwrite)))
        path = collect_job.dataset_path(sub_cfg)
        path.write_bytes(b"tap" * int(sub_cfg.taps))
        if interrupt:
            raise KeyboardInterrupt
        return path

    monkeypatch.setattr(collect_job, "run", fake_collect)
    datasets.mkdir(parents=True)

    def collect(*changes: str) -> str:
        steps.collect("collect-train", ["dataset=train", "taps=3", "seed=0", f"datasets_dir={datasets}", *changes])
        return capsys.readouterr().out

    assert "reusing" not in collect() and collected == [(3, 0, False)]
    assert "collect-train: reusing" in collect() and collected == [(3, 0, False)]
    printed = collect("taps=2")  # fewer taps than the dataset has: not the dataset asked for
    assert collected[-1] == (2, 0, True)
    assert "train.h5 was made from another request (config differs in taps): collecting it again" in printed
    assert "config differs in seed" in collect("taps=2", "seed=5") and collected[-1] == (2, 5, True)
    reproduce.step_cache.record_path(datasets / "train.h5").unlink()
    assert "has no record of the request" in collect("taps=2", "seed=5") and collected[-1] == (2, 5, True)
    interrupt.append(True)
    with pytest.raises(KeyboardInterrupt):
        collect("taps=4", "seed=5")
    interrupt.clear()
    assert "left incomplete by a run with the same request: continuing it" in collect("taps=4", "seed=5")
    assert collected[-1] == (4, 5, False)  # resumed, not overwritten
    assert "reusing" in collect("taps=4", "seed=5") and len(collected) == 6


def test_the_ranges_union_is_written_again_when_a_source_changed(tmp_path, capsys):
    import numpy as np

    from touchlab.dataset import DatasetWriter, open_dataset

    def write(name, taps):
        path = tmp_path / f"{name}.h5"
        path.unlink(missing_ok=True)
        with DatasetWriter(path, (8, 8), 1, planned_taps=taps, attrs={"seed": 0, "object": "disk"}) as writer:
            for k in range(taps):
                writer.write_tap(np.full((1, 8, 8), k, np.uint8),
                                 dict(r_mm=float(k), theta_deg=0.0, roll_deg=0.0, pitch_deg=0.0, depth_mm=1.5,
                                      contour_index=k, object="disk"))

    write("range0", 2)
    write("range1", 3)
    assert reproduce.ranges_training_set(tmp_path, 2, with_train=False) == "ranges"
    assert "writing" in capsys.readouterr().out
    assert reproduce.ranges_training_set(tmp_path, 2, with_train=False) == "ranges"
    assert "reusing" in capsys.readouterr().out
    write("range1", 1)
    reproduce.ranges_training_set(tmp_path, 2, with_train=False)
    assert "input range1.h5 changed" in capsys.readouterr().out
    with open_dataset(tmp_path / "ranges.h5") as data:
        assert len(data) == 3


def test_reproduces_evaluations_read_a_test_file_once_and_again_once_it_changed(tmp_path):
    import numpy as np

    from touchlab.dataset import DatasetWriter
    from touchlab.jobs import evaluate

    def write(path, r_mm):
        with DatasetWriter(path, (8, 8), 2, planned_taps=2, attrs={"seed": 0, "object": "disk"}) as writer:
            for k in range(2):
                writer.write_tap(np.full((2, 8, 8), k, np.uint8),
                                 dict(r_mm=r_mm + k, theta_deg=5.0, roll_deg=0.0, pitch_deg=0.0, depth_mm=1.5,
                                      contour_index=k, object="disk"))
        return path

    path = write(tmp_path / "test.h5", 1.0)
    with evaluate.sharing_test_sets():
        first = evaluate.load_test_set(path)
        assert evaluate.load_test_set(path) is first  # the second model's evaluation: no second read
        path.unlink()
        write(path, 4.0)
        changed = evaluate.load_test_set(path)
    np.testing.assert_array_equal(changed[0][:, 0], [4.0, 5.0])
    assert evaluate.load_test_set(path) is not evaluate.load_test_set(path)  # outside reproduce: read each time


@pytest.mark.slow
def test_reproduce_launches_its_follows_and_a_rerun_reuses_the_model_and_gives_the_same_table(outputs, tmp_path):
    import subprocess

    import mlflow

    from conftest import TOUCHLAB, cli_env

    tiny = ["preset=quick", "preset.train_taps=10", "preset.test_taps=10", "preset.models=[pin_bayes]",
            "preset.tap_model=pin_bayes", "preset.slide_model=pin_bayes",
            "preset.follow=[table1_tap_rinit_0,object_tap_clover]", f"workdir={tmp_path / 'work'}"]

    def reproduce_run(*extra: str) -> tuple[str, str]:
        done = subprocess.run([TOUCHLAB, "reproduce", *tiny, *extra], env=cli_env(outputs), cwd=tmp_path,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-3000:]
        summary = (tmp_path / "work" / "summary.md").read_text()
        return done.stdout, summary[summary.index("# Contour following"):]

    first, table = reproduce_run("follow_jobs=2")
    assert "2 follow runs, 2 at a time" in first and "reusing" not in first
    assert "| tapping contact (Fig. 7a) |" in table and "| clover (Fig. 8d) |" in table
    import json

    results = json.loads((tmp_path / "work" / "results.json").read_text())
    assert results["preset"] == "quick" and results["failed"] == [] and results["seconds"]["train-pin_bayes"] > 0
    assert 0 < results["models"]["pin_bayes"]["central_mae_r_mm"] < 20 and results["seconds_total"] > 0
    again, table_again = reproduce_run("follow_jobs=1")  # the same follows one after another, in-process
    assert "train-pin_bayes: reusing" in again and "2 follow runs, 1 at a time" in again
    assert json.loads((tmp_path / "work" / "results.json").read_text())["seconds"]["train-pin_bayes"] == 0.0
    assert table_again == table
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    parents = mlflow.search_runs(experiment_names=["reproduce"], output_format="list",
                                 filter_string="tags.`touchlab.job` = 'reproduce'")
    assert len(parents) == 2 and all(p.info.status == "FINISHED" for p in parents)
    for parent in parents:
        follows = mlflow.search_runs(experiment_names=["reproduce"], output_format="list",
                                     filter_string=f"tags.mlflow.parentRunId = '{parent.info.run_id}' "
                                                   "and tags.`touchlab.job` = 'follow'")
        assert sorted(f.info.run_name for f in follows) == ["object_tap_clover", "table1_tap_rinit_0"]


@pytest.mark.slow
def test_preset_beyond_trains_depth_reading_range_models_and_its_stack_holds_the_depth(outputs, tmp_path):
    """A tiny preset=beyond: the range collection spans depths, its models predict z (range_task), the
    stack's follow gets stack_follow's overrides and presses the shallow row back towards 3.5 mm."""
    import csv
    import subprocess

    from conftest import TOUCHLAB, cli_env
    from touchlab.dataset import open_dataset

    tiny = ["preset=beyond", "preset.train_taps=12", "preset.test_taps=2", "preset.models=[cnn_a]",
            "preset.tap_model=cnn_a", "preset.slide_model=cnn_a", "preset.ensemble=1", "preset.range_taps=12",
            "preset.follow=[table1_tap_depth_m1p5]", "+preset.train.max_epochs=1",
            "preset.stack_follow=['policy.hold_depth=true','max_steps=6']",
            "preset.range_collections=['task.ranges.pose_z=[0.5,6.0] tilt_jitter_deg=3 frames_kept=1 keep=read',"
            "'task.ranges.pose_z=[0.5,6.0] frames_kept=1 keep=read +object.compliance=0.5 taps=8']",
            f"workdir={tmp_path / 'work'}"]
    done = subprocess.run([TOUCHLAB, "reproduce", *tiny], env=cli_env(outputs), cwd=tmp_path,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode in (0, 1), done.stderr[-3000:]  # 1: a follow of the 1-epoch models may fail
    work = tmp_path / "work"
    with open_dataset(work / "datasets" / "range0.h5") as data:
        depths = data.column("pose_z")
        assert data.frames == 1 and depths.min() < 2.0 and depths.max() > 4.5  # 0.5-6 mm, one frame a tap
    with open_dataset(work / "datasets" / "range1.h5") as soft, open_dataset(work / "datasets" / "ranges.h5") as both:
        assert len(soft) == 8 and "compliance: 0.5" in str(soft.attrs["config"]) and len(both) == 12 + 8
    results = json.loads((work / "results.json").read_text())
    assert {"train-cnn_a", "train-cnn_a-ranges0", "table1_tap_depth_m1p5-filtered"} <= set(results["seconds"])
    from touchlab.model.store import load_model

    assert load_model(work / "steps" / "train-cnn_a-ranges0" / "model.pt").task.keys == ["r_mm", "z_mm", "theta_deg"]
    with (work / "steps" / "table1_tap_depth_m1p5-filtered" / "steps.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert float(rows[0]["depth_mm"]) == pytest.approx(2.0)  # Δ = -1.5 mm from the trained 3.5 mm
    assert all(row["pred_z_mm"] not in ("", "nan") for row in rows) and len(rows) <= 6


def test_the_stacks_sliding_follows_get_the_presets_slide_overrides_and_the_servo_none():
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):  # as inside `touchlab reproduce`
        motions = {name: reproduce.experiment_motion(name) for name in ("table1_slide_rinit_0", "object_tap_brick")}
    beyond = compose("reproduce", ["preset=beyond"]).preset
    assert motions == {"table1_slide_rinit_0": "slide", "object_tap_brick": "tap"}
    assert list(beyond.stack_slide) == ["motion.drop_mm=4.0"]
    follow, slide = ["policy.hold_depth=true"], ["motion.drop_mm=4.0"]
    assert reproduce.stack_overrides("filtered", True, follow, slide) == follow + slide
    assert reproduce.stack_overrides("filtered", False, follow, slide) == follow
    assert reproduce.stack_overrides("servo", True, follow, slide) == []


def test_every_steps_seed_comes_from_the_one_seed_and_training_is_deterministic_by_default(tmp_path):
    seeds = {step: reproduce.step_seed(0, step) for step in ("collect-train", "collect-test", "collect-range0",
                                                              "train-cnn_a", "train-cnn_a-ranges0",
                                                              "train-cnn_a-ranges1", "follow-table1_tap_rinit_0")}
    assert len(set(seeds.values())) == len(seeds) and all(0 <= s < 2**31 for s in seeds.values())
    assert reproduce.step_seed(0, "collect-train") == seeds["collect-train"]  # the same seed, the same draw
    assert len({reproduce.step_seed(s, step) for s in range(3) for step in seeds}) == 3 * len(seeds)
    train = reproduce.Steps(compose("reproduce", [f"workdir={tmp_path}"]), total=1).overrides("train", [])
    assert "deterministic=true" in train
    free = compose("reproduce", [f"workdir={tmp_path}", "deterministic=false"])
    assert "deterministic=false" in reproduce.Steps(free, total=1).overrides("train", [])


def test_the_job_wide_overrides_reach_every_step_but_the_report(tmp_path):
    steps = reproduce.Steps(compose("reproduce", [f"workdir={tmp_path}", 'overrides=["model_path=M.pt","threads=1"]']),
                            total=1)
    for job in ("collect", "train", "evaluate", "follow"):
        assert steps.overrides(job, ["x=1"])[-3:] == ["model_path=M.pt", "threads=1", "x=1"]
    report = steps.overrides("report", ["out=R"])
    assert "model_path=M.pt" not in report and report[-1] == "out=R"
    compose("report", report)  # a report composes: it has no model_path key


def test_failed_follow_runs_fail_the_reproduction_naming_each():
    reproduce.raise_if_follows_failed({}, 3)  # none failed: nothing raised
    with pytest.raises(TouchlabError, match=r"^2 of 5 follow runs failed .*: a: lost; b: refused$"):
        reproduce.raise_if_follows_failed({"a": "lost", "b": "refused"}, 5)


def test_a_fine_tuning_is_a_new_request_once_the_model_it_starts_from_was_trained_again(tmp_path):
    data, start = tmp_path / "labelled.h5", tmp_path / "start.pt"
    data.write_bytes(b"taps")
    start.write_bytes(b"first model")
    cfg = compose("train", [f"path={data}", f"init_from={start}"])
    with open_dict(cfg):
        del cfg["hydra"]
    first = step_cache.request(cfg, inputs=training_inputs(cfg))
    assert training_inputs(cfg) == [data, start]
    start.write_bytes(b"the model trained again")  # same path, other weights
    assert step_cache.request(cfg, inputs=training_inputs(cfg)) != first
    plain = compose("train", [f"path={data}"])
    assert training_inputs(plain) == [data]
