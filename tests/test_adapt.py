"""``touchlab adapt`` (AdaBN): batch-norm statistics re-estimated on another domain's unlabelled images.

The statistics must be exactly those of the new images' features, nothing else may change, a model trained
on one image domain must read a shifted domain better once adapted to it, and the job writes a model file
that loads like any other, tracked in MLflow."""
from __future__ import annotations

import mlflow
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from test_follow import job_config
from test_gaussian_head import SIZE, SURFACE, blob_frames
from touchlab.dataset import DatasetWriter
from touchlab.errors import TouchlabError
from touchlab.jobs import adapt
from touchlab.model.batch_stats import batch_norm_layers, reestimate_batch_norm
from touchlab.model.store import load_model, save_model
from touchlab.plugins import build_kind
from touchlab.training import EdgePoseRegressor, make_loader, make_trainer

BN_CONFIG = {"_target_": "touchlab.model.cnn.CnnA", "name": "tiny_bn", "conv_channels": [8, 8, 8], "dense": 16,
             "dropout": 0.0, "batch_norm": True, "image_size": [SIZE, SIZE], "task": SURFACE.to_config()}


@pytest.fixture(autouse=True)
def one_thread():
    """One intra-op thread, for the same trainings every run (conftest restores the count afterwards)."""
    torch.set_num_threads(1)


def _inputs_of(layer: torch.nn.Module, network: torch.nn.Module, x: torch.Tensor) -> torch.Tensor:
    """What ``layer`` receives when ``network`` (in eval mode) reads ``x``."""
    seen = []
    hook = layer.register_forward_hook(lambda module, args, out: seen.append(args[0].detach().clone()))
    with torch.no_grad():
        network.eval()(x)
    hook.remove()
    return seen[0]


def test_the_statistics_are_the_new_images_features_and_nothing_else_changes():
    torch.manual_seed(0)
    network = torch.nn.Sequential(torch.nn.Conv2d(1, 4, 3), torch.nn.ReLU(), torch.nn.BatchNorm2d(4),
                                  torch.nn.Conv2d(4, 3, 3), torch.nn.BatchNorm2d(3), torch.nn.Dropout(0.5),
                                  torch.nn.Flatten())
    first, second = batch_norm_layers(network)
    network[2].running_mean.fill_(5.0)
    network[2].running_var.fill_(9.0)
    weights = {k: v.clone() for k, v in network.state_dict().items() if "running" not in k and "num_batches" not in k}
    x = torch.rand(64, 1, 12, 12) * 0.5 + 0.3
    before = reestimate_batch_norm(network, [x])  # one batch: the statistics are exactly its own
    assert float(before[0]["mean"][0]) == 5.0 and float(before[0]["var"][0]) == 9.0
    # The second layer's inputs were normalised by the batch's biased variance while it was estimated and
    # by the unbiased running one here: equal to N/(N-1) of the 64·10·10 values, hence the tolerance.
    for layer, rtol in ((first, 1.3e-6), (second, 1e-3)):
        seen = _inputs_of(layer, network, x)
        torch.testing.assert_close(layer.running_mean, seen.mean(dim=(0, 2, 3)), rtol=rtol, atol=1e-5)
        torch.testing.assert_close(layer.running_var, seen.var(dim=(0, 2, 3), unbiased=True), rtol=rtol, atol=1e-5)
        assert layer.momentum == 0.1  # restored
    assert not network.training
    for key, value in network.state_dict().items():
        if key in weights:
            torch.testing.assert_close(value, weights[key], rtol=0, atol=0)


def _fit(frames, folder) -> torch.nn.Module:
    torch.manual_seed(0)
    config = OmegaConf.create(BN_CONFIG)
    model = build_kind("model", config)
    regressor = EdgePoseRegressor(model, lr=3e-3, model_config=config)
    regressor.fit_normalisation(frames.targets)
    trainer = make_trainer(max_epochs=6, patience=6, checkpoint_dir=folder, accelerator="cpu")
    trainer.fit(regressor, make_loader(frames, 32, shuffle=True), make_loader(frames, 128))
    return model.eval()


def _dimmer(images: np.ndarray) -> np.ndarray:
    """Another sensor's look of the same contacts: 0.6 of the contrast on a brighter background."""
    return (images.astype(np.float64) * 0.6 + 40).astype(np.uint8)


def test_a_model_adapted_to_a_shifted_domain_reads_it_better(tmp_path):
    train, _ = blob_frames(384, 0)
    test, true = blob_frames(128, 1)
    model = _fit(train, tmp_path)
    source = np.abs(model.predict(test.images.numpy()) - true).mean(axis=0)
    shifted = _dimmer(test.images.numpy())
    before = np.abs(model.predict(shifted) - true).mean(axis=0)
    unlabelled = _dimmer(blob_frames(256, 2)[0].images.numpy())  # other contacts of the new domain, no labels
    changes = model.adapt_statistics(unlabelled)
    after = np.abs(model.predict(shifted) - true).mean(axis=0)
    assert len(changes) == 3 and all(c["mean_shift"] > 0 for c in changes)
    # Measured at 2026-12-22: MAE z/Rx/Ry on the source domain 1.09/5.04/5.17, shifted 1.24/7.87/9.12, adapted
    # 1.07/4.98/5.30: adapting recovers the source's accuracy on every target.
    assert np.all(after < before) and np.mean(after / before) < 0.8, (before, after)
    assert np.all(after < 1.1 * source), (source, after)


def test_a_model_without_batch_norm_is_refused_with_the_fix():
    config = OmegaConf.create({**BN_CONFIG, "batch_norm": False})
    with pytest.raises(TouchlabError, match="no batch-norm layer.*model=cnn_real"):
        build_kind("model", config).adapt_statistics(np.zeros((4, SIZE, SIZE), np.uint8))


@pytest.mark.integration
def test_the_adapt_job_writes_the_adapted_model_and_tracks_it(tmp_path, outputs, monkeypatch):
    monkeypatch.chdir(tmp_path)
    torch.manual_seed(0)
    config = OmegaConf.create(BN_CONFIG)
    source = save_model(build_kind("model", config), config, tmp_path / "source.pt")
    images = _dimmer(blob_frames(12, 3)[0].images.numpy()).reshape(6, 2, SIZE, SIZE)  # 6 taps of 2 frames
    data = tmp_path / "other_sensor.h5"
    with DatasetWriter(data, (SIZE, SIZE), 2, planned_taps=6, label_columns={"pose_z": np.float64}) as writer:
        for tap in images:
            writer.write_tap(tap, {"pose_z": 1.0})
    store = tmp_path / "mlflow.db"
    with pytest.raises(TouchlabError, match="taps=7: .* holds 6 taps"):
        adapt.run(job_config("adapt", [f"model_path={source}", f"path={data}", "taps=7"]))
    path = adapt.run(job_config("adapt", [f"model_path={source}", f"path={data}", "taps=4",
                                          f"tracking.uri=sqlite:///{store}"]))
    adapted, original = load_model(path), load_model(source)
    x = torch.from_numpy(images[:4].reshape(-1, 1, SIZE, SIZE)).float() / 255.0
    layer = batch_norm_layers(adapted)[0]
    seen = _inputs_of(batch_norm_layers(original)[0], original, x)  # the first layer's input needs no earlier stats
    torch.testing.assert_close(layer.running_mean, seen.mean(dim=(0, 2, 3)))
    for key, value in original.state_dict().items():
        if "running" not in key and "num_batches" not in key:
            torch.testing.assert_close(adapted.state_dict()[key], value, rtol=0, atol=0)
    assert not torch.equal(layer.running_mean, batch_norm_layers(original)[0].running_mean)
    mlflow.set_tracking_uri(f"sqlite:///{store}")
    (run,) = mlflow.search_runs(experiment_names=["adapt"], output_format="list")
    assert run.data.metrics["images"] == 8 and run.data.metrics["layers"] == 3
    assert run.data.tags["touchlab.source_model"] == str(source)
