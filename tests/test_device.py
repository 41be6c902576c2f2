"""Where models predict: ``device`` (auto | cpu | cuda) and ``precision`` for evaluate, follow and train."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from touchlab.config import compose
from touchlab.device import check_precision, place_model, resolve_device, trainer_precision
from touchlab.errors import TouchlabError
from touchlab.schema import check_config
from touchlab.model.cnn import CnnA
from touchlab.model.ensemble import EnsembleModel


@pytest.fixture
def no_cuda(monkeypatch: pytest.MonkeyPatch) -> None:
    """A machine where torch sees no GPU (also on one that has one)."""
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)


def test_auto_is_cuda_when_torch_sees_a_gpu_else_cpu(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == torch.device("cpu") == resolve_device(None) == resolve_device("CPU")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("auto") == torch.device("cuda")


@pytest.mark.parametrize("value", ["cuda", "cuda:0"])
def test_cuda_without_a_gpu_is_one_clear_error_naming_the_value_and_the_fix(no_cuda, value):
    with pytest.raises(TouchlabError, match=rf"device='{value}' but torch sees no CUDA GPU.*use device=auto or device=cpu"):
        resolve_device(value)


@pytest.mark.parametrize("value", ["tpu", "cpu:1", "cuda:x", ""])
def test_an_unknown_device_names_the_choices(value):
    with pytest.raises(TouchlabError, match="must be one of auto, cpu, cuda or cuda:N"):
        resolve_device(value)


def test_precision_names_and_lightnings():
    assert check_precision(32) == "32" and check_precision("BF16-mixed") == "bf16-mixed"
    assert [trainer_precision(p) for p in (32, "bf16", "16-mixed")] == ["32-true", "bf16-mixed", "16-mixed"]
    with pytest.raises(TouchlabError, match=r"precision='64'.*32, 32-true, bf16, bf16-mixed, 16-mixed"):
        check_precision("64")


@pytest.mark.parametrize("job, extra", [("evaluate", ["model_path=m.pt"]), ("follow", ["model_path=m.pt"]),
                                        ("train", []), ("reproduce", [])])
def test_jobs_check_device_and_precision_before_any_work(no_cuda, job, extra):
    if job != "train":
        with pytest.raises(TouchlabError, match="device='cuda'"):
            check_config(job, compose(job, [*extra, "device=cuda"]))
    with pytest.raises(TouchlabError, match="precision=8: must be one of"):
        check_config(job, compose(job, [*extra, "precision=8"]))
    check_config(job, compose(job, [*extra, "precision=bf16-mixed"] + (["device=auto"] if job != "train" else [])))


def small_cnn(seed: int) -> CnnA:
    torch.manual_seed(seed)
    return CnnA(conv_channels=[4, 4], dense=8, image_size=(32, 32)).eval()


def test_placed_on_auto_here_predictions_are_identical_and_bf16_close(no_cuda):
    images = np.random.default_rng(0).integers(0, 256, (6, 32, 32), dtype=np.uint8)
    model = small_cnn(1)
    before = model.predict(images)
    assert place_model(model, "auto", 32) is model and model.target_mean.device.type == "cpu"
    np.testing.assert_array_equal(model.predict(images), before)
    place_model(model, "cpu", "bf16-mixed")
    assert model.inference_precision == "bf16-mixed"
    half = model.predict(images)
    assert half.dtype == np.float64 and not np.array_equal(half, before)  # bf16 rounding: changed, but close
    np.testing.assert_allclose(half, before, atol=0.05 * np.abs(before).max())


def test_an_ensemble_places_every_member(no_cuda):
    ensemble = place_model(EnsembleModel([small_cnn(1), small_cnn(2)]), "cpu", "bf16")
    assert [m.inference_precision for m in ensemble.members] == ["bf16", "bf16"]
