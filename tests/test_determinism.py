"""``touchlab train deterministic=true``: the same data, seed and machine give bit-identical weights."""
from __future__ import annotations

import pytest
import torch

from test_follow import job_config
from touchlab.jobs import collect, train

pytestmark = pytest.mark.integration


def test_two_deterministic_trainings_give_identical_weights(tmp_path, outputs, monkeypatch):
    data = tmp_path / "train.h5"
    monkeypatch.chdir(tmp_path)
    collect.run(job_config("collect", ["taps=24", f"path={data}", "tracking.enabled=false"]))
    weights = []
    for folder in ("first", "second"):
        (tmp_path / folder).mkdir()
        monkeypatch.chdir(tmp_path / folder)
        model_path = train.run(job_config("train", [f"path={data}", "max_epochs=1", "batch_size=16",
                                                    "deterministic=true", "tracking.enabled=false"]))
        weights.append(torch.load(model_path, weights_only=True)["state_dict"])
    assert torch.get_num_threads() == 1  # threads=null under deterministic=true: one thread
    first, second = weights
    assert first.keys() == second.keys() and len(first) > 4
    assert all(torch.equal(first[key], second[key]) for key in first)
    assert any(not torch.equal(v, torch.zeros_like(v)) for v in first.values())
