"""MLflow run names carry the command line's overrides; a sweep's parent is named after what it sweeps;
experiments open on their runs table in the MLflow 3 UI."""
from __future__ import annotations

import mlflow

from touchlab.sweep import sweep_name
from touchlab.tracking import EXPERIMENT_KIND, EXPERIMENT_KIND_TAG, ensure_experiment, name_with_overrides


def test_two_variants_of_one_object_get_different_names():
    base = "follow-star5-tap-oracle"
    assert name_with_overrides(base, ["object=star5", "step_mm=6"]) == "follow-star5-tap-oracle-step_mm=6"
    assert name_with_overrides(base, ["object=star5", "step_mm=9"]) == "follow-star5-tap-oracle-step_mm=9"
    assert name_with_overrides(base, ["object=star5"]) == base  # what the base names is not repeated
    assert name_with_overrides(base, ["tracking.uri=http://x", "hydra.verbose=true"]) == base
    assert name_with_overrides("evaluate-cnn_a-model", ["model_path=/runs/a/model.pt"]) == \
        "evaluate-cnn_a-model-model_path=model.pt"
    assert name_with_overrides(base, ["+experiment=table1_tap_step_6"]) == base + "-experiment=table1_tap_step_6"
    assert len(name_with_overrides(base, [f"k{i}=v" for i in range(100)])) == 250  # MLflow's limit


def test_a_sweeps_parent_is_named_after_what_it_sweeps():
    assert sweep_name("follow", ["object=disk,brick", "max_steps=8"]) == "follow-multirun: object=disk,brick"
    assert sweep_name("train", ["seed=range(3)", "lr=1e-3"]) == "train-multirun: seed=range(3)"
    assert sweep_name("follow", ["max_steps=8"]) == "follow-multirun"


def test_experiments_are_tagged_to_open_on_the_runs_table(tmp_path):
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = mlflow.MlflowClient(uri)
    created = ensure_experiment("follow", uri)
    assert client.get_experiment(created).tags[EXPERIMENT_KIND_TAG] == "custom_model_development" == EXPERIMENT_KIND
    older = client.create_experiment("train")  # made before touchlab tagged experiments
    assert ensure_experiment("train", uri) == older
    assert client.get_experiment(older).tags[EXPERIMENT_KIND_TAG] == EXPERIMENT_KIND


def test_printed_links_open_the_ui_on_its_model_training_view():
    from touchlab.tracking import ui_hint

    assert ui_hint("http://mlflow.lab:5000/", "3", "abc") == \
        "open http://mlflow.lab:5000/#/experiments/3/runs/abc?workflowType=machine_learning"
    local = ui_hint("sqlite:////data/mlflow.db", "3")
    assert local == ("view with `mlflow ui --backend-store-uri sqlite:////data/mlflow.db`, then "
                     "http://127.0.0.1:5000/#/experiments/3?workflowType=machine_learning")
