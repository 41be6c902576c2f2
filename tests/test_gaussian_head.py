"""The Gaussian head (``model.head=gaussian``): trained by Gaussian NLL it beats a constant predictor, its σ grows
with label noise, it round-trips through model.pt, ensembles mix it, and the train job picks it by config (and
evaluate scores its σ)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from omegaconf import OmegaConf, open_dict

from test_follow import job_config, runs
from touchlab.dataset import DatasetWriter
from touchlab.errors import TouchlabError
from touchlab.jobs import evaluate, train
from touchlab.model.cnn import CnnA
from touchlab.model.ensemble import EnsembleModel, mixture
from touchlab.model.store import load_model, save_model
from touchlab.plugins import build_kind
from touchlab.task import builtin_task, task_of
from touchlab.torch_dataset import FrameDataset
from touchlab.training import EdgePoseRegressor, make_loader, make_trainer

SIZE = 24
SURFACE = builtin_task("surface_3d")
SPAN = np.array([5.5, 50.0, 50.0])  # the targets' ranges (z mm, Rx deg, Ry deg) in the blob images


def blob_frames(n: int, seed: int, label_noise: float = 0.0) -> tuple[FrameDataset, np.ndarray]:
    """surface_3d frames where the target is visible: a bright disc whose radius encodes z and whose column
    and row encode Rx and Ry; the labels carry Gaussian noise of ``label_noise`` × a quarter of each range.
    Returns the frames (noisy labels) and the true targets."""
    rng = np.random.default_rng(seed)
    true = np.stack([rng.uniform(0.5, 6.0, n), rng.uniform(-25, 25, n), rng.uniform(-25, 25, n)], 1)
    rows, cols = np.mgrid[:SIZE, :SIZE]
    cx, cy = (4 + (true[:, k] + 25) / 50 * (SIZE - 9) for k in (1, 2))
    radius = 1.5 + true[:, 0] / 2
    disc = (cols[None] - cx[:, None, None]) ** 2 + (rows[None] - cy[:, None, None]) ** 2 <= radius[:, None, None] ** 2
    images = (disc * 220 + rng.integers(0, 30, (n, SIZE, SIZE))).astype(np.uint8)
    labels = true + label_noise * rng.standard_normal(true.shape) * SPAN / 4
    return FrameDataset(images, labels, np.arange(n)), true


def tiny_config(head: str = "gaussian") -> dict:
    return {"_target_": "touchlab.model.cnn.CnnA", "name": "tiny", "conv_channels": [8, 8, 8], "dense": 16,
            "dropout": 0.0, "image_size": [SIZE, SIZE], "head": head, "task": SURFACE.to_config()}


def fit_tiny(train_frames: FrameDataset, val_frames: FrameDataset, folder, epochs: int = 5) -> CnnA:
    """A tiny Gaussian CnnA fitted by Lightning on the CPU, in eval mode."""
    torch.manual_seed(0)
    config = OmegaConf.create(tiny_config())
    model = build_kind("model", config)
    regressor = EdgePoseRegressor(model, lr=3e-3, model_config=config)
    regressor.fit_normalisation(train_frames.targets)
    trainer = make_trainer(max_epochs=epochs, patience=epochs, checkpoint_dir=folder, accelerator="cpu")
    trainer.fit(regressor, make_loader(train_frames, 32, shuffle=True), make_loader(val_frames, 128))
    assert {"val_std_z_mm", "val_std_Rx_deg", "val_std_Ry_deg"} <= set(trainer.callback_metrics)
    return model.eval()


@pytest.fixture(autouse=True)
def one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_gaussian_nll_training_beats_a_constant_predictor_and_its_sigma_grows_with_label_noise(tmp_path):
    val, true = blob_frames(128, 1)
    clean, _ = blob_frames(384, 0)
    noisy, _ = blob_frames(384, 0, label_noise=1.0)
    predicted_std = {}
    for name, frames in (("clean", clean), ("noisy", noisy)):
        model = fit_tiny(frames, val, tmp_path / name)
        mean, std = model.predict_with_std(val.images.numpy())
        np.testing.assert_array_equal(mean, model.predict(val.images.numpy()))  # predict gives the means
        assert np.all(std > 0)
        predicted_std[name] = std.mean(0)
        if name == "clean":
            mae = np.abs(mean - true).mean(0)
            constant = np.abs(true - frames.targets.numpy().mean(0)).mean(0)
            print(f"MAE {mae.round(2)} vs the constant's {constant.round(2)}; σ {std.mean(0).round(2)}")
            assert np.all(mae < constant), (mae, constant)
            assert np.all(mae[1:] < 0.5 * constant[1:]), (mae, constant)  # the disc's position: Rx, Ry
    print(f"mean σ clean {predicted_std['clean'].round(2)}, noisy {predicted_std['noisy'].round(2)}")
    # the noisy labels' noise is a quarter of each range (z 1.4 mm, Rx/Ry 12.5°): σ must grow by much of it
    assert np.all(predicted_std["noisy"] > predicted_std["clean"] + 0.25 * SPAN / 4), predicted_std


def test_a_gaussian_model_round_trips_through_model_pt_with_its_sigma(tmp_path):
    torch.manual_seed(1)
    config = tiny_config()
    model = build_kind("model", OmegaConf.create(config)).eval()
    model.set_target_normalisation([3.0, 0.0, 0.0], [1.5, 12.0, 14.0])
    images = blob_frames(6, 2)[0].images.numpy()
    loaded = load_model(save_model(model, config, tmp_path / "model.pt"))
    assert isinstance(loaded, CnnA) and loaded.has_std and loaded.head_type == "gaussian"
    for before, after in zip(model.predict_with_std(images), loaded.predict_with_std(images)):
        np.testing.assert_allclose(after, before, rtol=1e-6)
    np.testing.assert_allclose(loaded.predict(images), model.predict(images), rtol=1e-6)


def test_sigma_decodes_to_task_units_and_a_wrapping_angle_to_degrees():
    """σ is exp(log_var / 2) × the target's training std; a wrapping angle's (its chord, ≈ radians) in degrees."""
    task = {"name": "wrapped", "targets": [{"name": "r", "column": "pose_x", "unit": "mm"},
                                           {"name": "theta", "column": "pose_Rz", "unit": "deg", "wrap": True}],
            "central": {"target": "r", "max_abs": 3.0}}
    model = CnnA(conv_channels=[4], dense=4, image_size=(8, 8), task=task, head="gaussian").eval()
    model.set_target_normalisation([1.0, 0.0], [2.0, 1.0])
    last = model.head[-1]
    assert last.out_features == 3 + 2  # r; sin θ, cos θ; a log-variance for r and θ
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([0.5, 0.0, 1.0, math.log(0.01), math.log(0.04)]))
    mean, std = model.predict_with_std(np.zeros((2, 8, 8), np.uint8))
    np.testing.assert_allclose(mean, [[2.0, 0.0]] * 2, atol=1e-5)  # r = 0.5·2 + 1; θ = atan2(0, 1)
    np.testing.assert_allclose(std, [[0.1 * 2.0, math.degrees(0.2)]] * 2, rtol=1e-5)
    outputs = torch.tensor([[0.0, 0.0, 1.0, 0.0, 0.0]])
    half_turn = torch.tensor([[1.0, 180.0]])  # r: 0 normalised, no error; θ: the opposite direction, chord 2
    # ½(log var + error²/var) per target with var 1, averaged over the two targets: (0 + ½·4) / 2
    assert model.loss(outputs, half_turn).item() == pytest.approx(1.0, rel=1e-5)


def test_the_mse_head_is_unchanged_and_a_bad_head_is_refused():
    model = CnnA(conv_channels=[4], dense=4, image_size=(8, 8), task=SURFACE)
    assert model.head_type == "mse" and not model.has_std and model.head[-1].out_features == 3
    outputs, targets = torch.randn(4, 3), torch.randn(4, 3)
    assert model.loss(outputs, targets).item() == pytest.approx(F.mse_loss(outputs, targets).item())
    with pytest.raises(TouchlabError, match="predicts no standard deviation"):
        model.predict_with_std(np.zeros((1, 8, 8), np.uint8))
    with pytest.raises(TouchlabError, match="head='laplace' must be one of mse, gaussian"):
        CnnA(conv_channels=[4], dense=4, image_size=(8, 8), head="laplace")


def test_mixture_of_gaussians_and_an_ensemble_of_gaussian_models():
    mean, std = mixture(np.array([[[1.0]], [[3.0]]]), np.array([[[1.0]], [[1.0]]]))
    np.testing.assert_allclose([mean[0, 0], std[0, 0]], [2.0, math.sqrt(2.0)])  # √(mean σ² + spread²) = √(1 + 1)
    wrapped = task_of({"name": "a", "targets": [{"name": "theta", "column": "pose_Rz", "unit": "deg", "wrap": True}],
                       "central": {"target": "theta", "max_abs": 5}})
    mean, std = mixture(np.array([[[179.0]], [[-179.0]]]), np.array([[[2.0]], [[2.0]]]), wrapped)
    assert abs(abs(mean[0, 0]) - 180.0) < 1e-9 and std[0, 0] == pytest.approx(math.sqrt(4 + 1))
    torch.manual_seed(2)
    members = [build_kind("model", OmegaConf.create(tiny_config())).eval() for _ in range(2)]
    images = blob_frames(5, 3)[0].images.numpy()
    ensemble = EnsembleModel(members)
    assert ensemble.has_std
    expected = mixture(*map(np.stack, zip(*(m.predict_with_std(images) for m in members))), SURFACE)
    for got, want in zip(ensemble.predict_with_std(images), expected):
        np.testing.assert_allclose(got, want)
    assert not EnsembleModel([members[0], CnnA(conv_channels=[8, 8, 8], dense=16, image_size=(SIZE, SIZE),
                                                task=SURFACE)]).has_std


def edge_5d_shear_dataset(path, n: int = 20):
    """Tiny edge_5d taps with shear_x labels: noise images."""
    rng = np.random.default_rng(0)
    columns = ["pose_x", "pose_z", "pose_Rx", "pose_Ry", "pose_Rz", "shear_x"]
    with DatasetWriter(path, (32, 32), 1, planned_taps=n, label_columns={c: np.float64 for c in columns}) as writer:
        for _ in range(n):
            writer.write_tap(rng.integers(0, 255, (1, 32, 32)).astype(np.uint8),
                             {c: rng.uniform(-5, 5) for c in columns})
    return path


SHEAR_X = {"name": "shear_x", "column": "shear_x", "unit": "mm", "wrap": False}


def train_edge_5d_with_shear(data) -> object:
    """``touchlab train task=edge_5d model=cnn_gaussian`` (tiny) with a shear_x target added; its model.pt."""
    cfg = job_config("train", ["task=edge_5d", "model=cnn_gaussian", "model.conv_channels=[4,4]", "model.dense=[8]",
                               "model.batch_norm=false", "model.image_size=[32,32]", f"path={data}", "max_epochs=1",
                               "batch_size=8", "log_mlflow_model=false", "threads=1"])
    with open_dict(cfg):
        cfg.task.targets.append(SHEAR_X)
    return train.run(cfg)


def test_train_job_picks_the_gaussian_head_by_config_for_edge_5d_with_a_shear_target(tmp_path, outputs, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = edge_5d_shear_dataset(tmp_path / "edge5d.h5")
    model = load_model(train_edge_5d_with_shear(data))
    assert model.has_std and model.task.keys == ["r_mm", "z_mm", "Rx_deg", "Ry_deg", "theta_deg", "shear_x_mm"]
    mean, std = model.predict_with_std(np.zeros((3, 32, 32), np.uint8))
    assert mean.shape == std.shape == (3, 6) and np.all(std > 0)
    metrics = runs(outputs, "train")[0].data.metrics
    assert {"val_std_shear_x_mm", "val_mae_shear_x_mm", "val_std_theta_deg"} <= set(metrics)
    frames_std = evaluate.predict_std(model, data, 8, model.task)  # what evaluate scores, frame by frame
    np.testing.assert_allclose(frames_std[:1], model.predict_with_std(load_frames(data)[:1])[1], rtol=1e-6)


def load_frames(path) -> np.ndarray:
    from touchlab.dataset import open_dataset

    with open_dataset(path) as data:
        images = data.load_images()
    return images.reshape(-1, *images.shape[2:])


@pytest.mark.slow  # evaluate's plots of six targets take about a minute
def test_evaluate_scores_a_gaussian_models_sigma(tmp_path, outputs, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = edge_5d_shear_dataset(tmp_path / "edge5d.h5")
    cfg = job_config("evaluate", ["task=edge_5d", f"model_path={train_edge_5d_with_shear(data)}", f"path={data}"])
    with open_dict(cfg):
        cfg.task.targets.append(SHEAR_X)
    scores = evaluate.run(cfg)
    assert 0.0 <= scores["coverage_1sigma_shear_x_mm"] <= 1.0 and scores["mean_std_shear_x_mm"] > 0
    assert "std_error_corr_z_mm" in scores
    header = (tmp_path / "predictions.csv").read_text().splitlines()[0]  # run_dir(): the cwd outside Hydra
    assert header.endswith("std_theta_deg,std_shear_x_mm")
