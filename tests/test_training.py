"""Training: the Keras decay schedule, shift augmentation, tap-wise splits and a tiny real Lightning fit."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from touchlab.dataset import FrameDataset
from touchlab.errors import TouchlabError
from touchlab.model.cnn import CnnA, CnnB
from touchlab.plugins import build_kind
from touchlab.training import (
    EdgePoseRegressor, keras_decay, load_checkpoint, make_loader, make_trainer, random_shift, split_taps,
)


def test_keras_decay_schedule_after_k_steps():
    model = CnnA(conv_channels=[2], dense=4, image_size=(8, 8))
    optimizer = EdgePoseRegressor(model, lr=1e-4, decay=1e-2).configure_optimizers()
    opt, schedule = optimizer["optimizer"], optimizer["lr_scheduler"]["scheduler"]
    assert optimizer["lr_scheduler"]["interval"] == "step"
    for _ in range(7):
        opt.step()
        schedule.step()
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-4 / (1 + 1e-2 * 7))
    assert keras_decay(1e-6)(1000) == pytest.approx(1 / 1.001)


def test_random_shift_moves_images_by_whole_pixels():
    images = torch.arange(2 * 10 * 10, dtype=torch.float32).reshape(2, 1, 10, 10)
    shifted = random_shift(images, 2, torch.Generator().manual_seed(0))
    assert shifted.shape == images.shape
    for i in range(2):
        inner = shifted[i, 0, 2:-2, 2:-2]
        matches = [(dy, dx) for dy in range(-2, 3) for dx in range(-2, 3)
                   if torch.equal(inner, images[i, 0, 2 + dy:8 + dy, 2 + dx:8 + dx])]
        assert len(matches) == 1
    assert random_shift(images, 0) is images
    assert EdgePoseRegressor(CnnB()).max_shift == 3 and EdgePoseRegressor(CnnA()).max_shift == 0


def test_split_taps_keeps_frames_of_a_tap_together():
    train, val = split_taps(2000, 0.2, seed=1)
    assert len(train) == 1600 and len(val) == 400
    assert set(train).isdisjoint(val) and set(train) | set(val) == set(range(2000))
    frames = 7
    frame_taps = np.repeat(np.arange(2000), frames)
    train_frames = set(np.flatnonzero(np.isin(frame_taps, train)) // frames)
    assert train_frames == set(train)
    np.testing.assert_array_equal(split_taps(2000, 0.2, seed=1)[1], val)
    with pytest.raises(TouchlabError):
        split_taps(1)


def bar_frames(n: int, seed: int, size: int = 32) -> FrameDataset:
    """A learnable problem: a bright vertical bar whose column encodes r and row of a dot encodes θ."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(-6, 9, n)
    theta = rng.uniform(-45, 45, n)
    images = rng.integers(0, 30, (n, size, size)).astype(np.uint8)
    cols = np.round(4 + (r + 6) / 15 * (size - 9)).astype(int)
    rows = np.round(4 + (theta + 45) / 90 * (size - 9)).astype(int)
    for i in range(n):
        images[i, :, cols[i]:cols[i] + 2] = 230
        images[i, rows[i]:rows[i] + 2, :4] = 230
    return FrameDataset(images, np.stack([r, theta], 1), np.arange(n))


def test_tiny_fit_beats_constant_predictor(tmp_path):
    torch.manual_seed(0)
    train, val = bar_frames(384, 0), bar_frames(128, 1)
    config = OmegaConf.create({"_target_": "touchlab.model.cnn.CnnA", "name": "tiny", "conv_channels": [8, 8, 8],
                               "dense": 16, "dropout": 0.0, "image_size": [32, 32]})
    model = build_kind("model", config)
    regressor = EdgePoseRegressor(model, lr=3e-3, model_config=config)
    regressor.fit_normalisation(train.targets)
    trainer = make_trainer(max_epochs=12, patience=5, checkpoint_dir=tmp_path / "ckpt", accelerator="cpu")
    trainer.fit(regressor, make_loader(train, 32, shuffle=True), make_loader(val, 128))
    constant = torch.mean(model.normalise(val.targets) ** 2).item()  # the mean predictor's MSE ≈ 1
    val_loss = trainer.callback_metrics["val_loss"].item()
    print(f"val_loss {val_loss:.3f} vs constant {constant:.3f}")
    assert val_loss < 0.25 * constant, (val_loss, constant)
    assert {"train_loss", "val_mae_r_mm", "val_mae_theta_deg"} <= set(trainer.callback_metrics)
    assert (tmp_path / "ckpt" / "last.ckpt").exists()
    targets = val.targets.numpy()
    r_error = np.abs(model.predict(val.images.numpy())[:, 0] - targets[:, 0]).mean()
    assert r_error < 0.5 * np.abs(targets[:, 0] - train.targets[:, 0].mean().item()).mean()  # real units (mm)
    best = load_checkpoint(trainer.checkpoint_callback.best_model_path)
    assert isinstance(best, CnnA) and not best.training
    assert np.abs(best.predict(val.images.numpy())[:, 0] - targets[:, 0]).mean() < 2 * r_error + 0.5


def test_load_model_errors(tmp_path):
    with pytest.raises(TouchlabError, match="does not exist"):
        load_checkpoint(tmp_path / "none.ckpt")
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(TouchlabError, match="junk.ckpt"):
        load_checkpoint(junk)


def test_empty_training_set_is_an_error():
    with pytest.raises(TouchlabError, match="empty"):
        FrameDataset(np.zeros((0, 8, 8), np.uint8), np.zeros((0, 2)), np.zeros(0, np.int64))
    with pytest.raises(TouchlabError, match="torch models"):
        EdgePoseRegressor(object())


def test_ema_decay_keeps_the_averaged_weights_not_the_last_steps(tmp_path):
    # a decay this close to 1 keeps the average where the first step put it (each of Adam's steps moves a
    # weight by about lr), while the same training without it moves on for all its steps
    config = OmegaConf.create({"_target_": "touchlab.model.cnn.CnnA", "name": "tiny", "conv_channels": [4, 4],
                               "dense": 8, "dropout": 0.0, "image_size": [32, 32]})
    train, val = bar_frames(128, 0), bar_frames(64, 1)

    def weights_moved(ema_decay: float | None, folder: str) -> float:
        torch.manual_seed(0)
        model = build_kind("model", config)
        initial = {k: v.clone() for k, v in model.state_dict().items() if k.endswith("weight")}
        regressor = EdgePoseRegressor(model, lr=3e-3, model_config=config)
        regressor.fit_normalisation(train.targets)
        trainer = make_trainer(max_epochs=3, patience=5, checkpoint_dir=tmp_path / folder, accelerator="cpu",
                               ema_decay=ema_decay)
        trainer.fit(regressor, make_loader(train, 16, shuffle=True, seed=0), make_loader(val, 64))
        kept = load_checkpoint(trainer.checkpoint_callback.best_model_path).state_dict()
        return sum(float((kept[k] - v).abs().mean()) for k, v in initial.items()) / len(initial)

    one_step = weights_moved(1 - 1e-9, "ema")
    assert one_step == pytest.approx(3e-3, rel=0.5)  # one Adam step of lr 3e-3
    assert weights_moved(None, "plain") > 4 * one_step  # 24 steps
