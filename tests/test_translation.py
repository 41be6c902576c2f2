"""Real-to-sim translation: on a generated paired set the trained translator brings held-out real images
closer to their sim pairs; its file round-trips and a hostile one is refused without running code; pairing
is checked; evaluate and the model perception run the model on translated images."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from test_follow import job_config, runs
from test_model_safety import WritesOnUnpickle, edge_dataset, nested_write
from touchlab.config import compose
from touchlab.dataset import DatasetWriter, open_dataset
from touchlab.errors import TouchlabError
from touchlab.jobs import evaluate, translate
from touchlab.model.cnn import CnnA
from touchlab.model.store import load_model, save_model
from touchlab.translation.paired import PairedImages, read_pairs
from touchlab.translation.store import FORMAT, load_translator, save_translator, translator_option
from touchlab.translation.translated import TranslatedModel
from touchlab.translation.unet import UNet

SIZE = 32
UNET = {"_target_": "touchlab.translation.unet.UNet", "name": "unet", "base_channels": 4, "depth": 2,
        "image_size": [SIZE, SIZE]}
SMALL_CNN = {"_target_": "touchlab.model.cnn.CnnA", "name": "cnn_a", "conv_channels": [4, 4], "dense": 8,
             "image_size": [SIZE, SIZE]}


def sim_image(dx: float, dy: float) -> np.ndarray:
    """White pins on black on a lattice moved by (dx, dy) pixels: the 'simulated' domain."""
    image = np.zeros((SIZE, SIZE), np.uint8)
    for y in range(4, SIZE, 8):
        for x in range(4, SIZE, 8):
            cv2.circle(image, (round((x + dx) * 16), round((y + dy) * 16)), 2 * 16, 255, -1, cv2.LINE_AA, shift=4)
    return image


def real_of(sim: np.ndarray) -> np.ndarray:
    """The 'real' domain: the sim image shifted by (2, 1) px, blurred and thresholded to grey pins on dark grey."""
    blurred = cv2.GaussianBlur(np.roll(sim, (2, 1), axis=(0, 1)), (0, 0), 1.2)
    return np.where(blurred > 60, 200, 30).astype(np.uint8)


def write(path: Path, images: np.ndarray, labels: np.ndarray) -> Path:
    with DatasetWriter(path, images.shape[1:], 1, len(images), attrs={"seed": 0},
                       label_columns={"pose_x": np.float64, "pose_z": np.float64}) as writer:
        for image, (x, z) in zip(images, labels):
            writer.write_tap(image[None], {"pose_x": x, "pose_z": z})
    return path


@pytest.fixture(scope="module")
def paired(tmp_path_factory) -> tuple[Path, Path]:
    """48 paired taps: (real.h5, sim.h5), tap i of both at the same labelled pose."""
    folder = tmp_path_factory.mktemp("paired")
    labels = np.random.default_rng(0).uniform(-2, 2, (48, 2))
    sim = np.stack([sim_image(*pose) for pose in labels])
    return (write(folder / "real.h5", np.stack([real_of(s) for s in sim]), labels),
            write(folder / "sim.h5", sim, labels))


def test_translation_training_brings_held_out_real_images_close_to_their_sim_pairs(paired, tmp_path, outputs,
                                                                                 monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # outside a Hydra run, the job's run folder is the current folder
    real, sim = paired
    path = translate.run(job_config("translate", [
        f"real={real}", f"sim={sim}", "max_taps=48", "val_fraction=0.25", "epochs=20", "batch_size=4", "lr=3e-3",
        "translator.base_channels=8", "translator.depth=2", "threads=1", "shift_augmentation=0.04"]))
    (run,) = runs(outputs, "translate")
    metrics = run.data.metrics
    assert metrics["distance_before"] > 60  # the domains differ: shifted, blurred, other grey levels
    assert metrics["distance_after"] < 0.5 * metrics["distance_before"]
    assert metrics["pin_iou_after"] > metrics["pin_iou_before"] + 0.3
    assert metrics["held_out_pairs"] == 12 and metrics["train_pairs"] == 36
    assert run.data.params["max_taps"] == "48" and run.data.params["translator.depth"] == "2"
    from mlflow import MlflowClient

    history = MlflowClient().get_metric_history(run.info.run_id, "val_l1")
    assert [m.step for m in history] == list(range(1, 21))
    assert min(m.value for m in history) < history[0].value / 2
    assert (path.parent / "translation_examples.png").is_file() and path.name == "translator.pt"
    artifacts = {a.path for a in MlflowClient().list_artifacts(run.info.run_id)}
    assert {"translation_examples.png", "translator"} <= artifacts
    loaded = load_translator(path)  # the saved translator is the one measured
    pairs = read_pairs(real, sim, 48)
    held_out = torch.load(path, weights_only=True)["trained_on"]["held_out_taps"]
    after = np.abs(loaded.translate(pairs.real[held_out]).astype(int) - pairs.sim[held_out]).mean()
    assert after == pytest.approx(metrics["distance_after"])
    out = capsys.readouterr().out
    assert "[touchlab translate] held-out image distance to sim:" in out and f"translator_path={path}" in out


def saved_unet(path: Path, seed: int = 0) -> tuple[UNet, Path]:
    torch.manual_seed(seed)
    unet = UNet(**{k: v for k, v in UNET.items() if k != "_target_"}).eval()
    return unet, save_translator(unet, translator_option(UNET), path, trained_on={"real": "r.h5", "sim": "s.h5"})


def test_a_translator_file_holds_plain_data_and_round_trips(tmp_path):
    unet, path = saved_unet(tmp_path / "translator.pt")
    payload = torch.load(path, weights_only=True)
    assert payload["format"] == FORMAT and payload["option"] == {
        "kind": "translator", "name": "unet", "class": UNET["_target_"],
        "params": {k: v for k, v in UNET.items() if k != "_target_"}}
    loaded = load_translator(path)
    assert type(loaded) is UNet and loaded.image_size == (SIZE, SIZE) and not loaded.training
    images = np.random.default_rng(1).integers(0, 256, (3, SIZE, SIZE), dtype=np.uint8)
    np.testing.assert_array_equal(loaded.translate(images), unet.translate(images))
    with pytest.raises(TouchlabError, match="trained on 32x32 images, got 64x64"):
        loaded.translate(np.zeros((1, 64, 64), np.uint8))


def hostile_file(path: Path, cls: str, params: dict) -> Path:
    option = {"kind": "translator", "name": "unet", "class": cls, "params": params}
    torch.save({"format": FORMAT, "touchlab_version": "0", "option": option, "state_dict": {}, "trained_on": {}}, path)
    return path


@pytest.mark.parametrize("cls, params, refusal", [
    (UNET["_target_"], {"base_channels": nested_write, "depth": 2}, r"params\.base_channels\._target_ is the Hydra"),
    ("os.system", {"command": "touch {target}"}, "class os.system is not the _target_ of any registered translator"),
    ("touchlab.model.cnn.CnnA", {}, "class touchlab.model.cnn.CnnA is not the _target_ of any registered translator"),
])
def test_a_hostile_translator_file_is_refused_without_running_anything(tmp_path, cls, params, refusal):
    target = tmp_path / "pwned.txt"
    params = {k: (v(target) if callable(v) else v.format(target=target) if isinstance(v, str) else v)
              for k, v in params.items()}
    path = hostile_file(tmp_path / "translator.pt", cls, params)
    with pytest.raises(TouchlabError, match=refusal) as info:
        load_translator(path)
    assert str(info.value).startswith(f"translator file {path} is refused: ")
    assert not target.exists()


def test_a_pickled_translator_file_is_never_unpickled(tmp_path):
    target, path = tmp_path / "pwned.txt", tmp_path / "translator.pt"
    torch.save({"format": FORMAT, "option": WritesOnUnpickle(target), "state_dict": {}}, path)
    with pytest.raises(TouchlabError, match="is refused: it holds pickled Python objects, which touchlab never loads"):
        load_translator(path)
    assert not target.exists()


def test_the_unet_refuses_bad_keys_and_sizes():
    with pytest.raises(TouchlabError, match="depth=0"):
        UNet(depth=0)
    with pytest.raises(TouchlabError, match="base_channels=2.5"):
        UNet(base_channels=2.5)
    with pytest.raises(TouchlabError, match="multiples of 8, got 36x36"):
        UNet(depth=3, image_size=[36, 36])
    assert UNet(4, 2)(torch.zeros(2, 1, 16, 24)).shape == (2, 1, 16, 24)


def test_pairs_must_match_tap_for_tap(paired, tmp_path):
    real, sim = paired
    with pytest.raises(TouchlabError, match=r"max_taps=49 but real=.* hold 48 taps; pass max_taps=48 or fewer"):
        read_pairs(real, sim, 49)
    with pytest.raises(TouchlabError, match="frame=1 but real=.* keeps 1 frame"):
        read_pairs(real, sim, 8, frame=1)
    with open_dataset(sim) as data:
        images, labels = data.images[:, 0], np.stack([data.labels["pose_x"], data.labels["pose_z"]], 1)
    shorter = write(tmp_path / "short.h5", images[:40], labels[:40])
    with pytest.raises(TouchlabError, match=r"has 48 taps but sim=.*short.h5 has 40"):
        read_pairs(real, shorter, 8)
    labels[17, 1] += 1e-3
    moved = write(tmp_path / "moved.h5", images, labels)
    with pytest.raises(TouchlabError, match=r"^tap 17 is not a pair: its pose_z is"):
        read_pairs(real, moved, 8)
    labels[17, 1] -= 1e-3 - 1e-7  # within the tolerance
    assert read_pairs(real, write(tmp_path / "close.h5", images, labels), 8).checked_columns == ("pose_x", "pose_z")


def test_both_images_of_a_pair_are_shifted_alike(paired):
    pairs = read_pairs(*paired, 48)
    same = type(pairs)(pairs.sim, pairs.sim, pairs.real_path, pairs.sim_path, 0, ())
    torch.manual_seed(0)
    items = [PairedImages(same, max_shift=3)[i] for i in range(16)]
    assert all(torch.equal(real, sim) for real, sim in items)
    unshifted = PairedImages(same)
    assert sum(not torch.equal(items[i][1], unshifted[i][1]) for i in range(16)) >= 12


def random_cnn(path: Path) -> Path:
    torch.manual_seed(3)
    model = CnnA(conv_channels=[4, 4], dense=8, image_size=(SIZE, SIZE))
    model.set_target_normalisation([1.0, 0.0], [3.0, 20.0])
    return save_model(model, SMALL_CNN, path)


def test_evaluate_predicts_on_translated_images_and_records_the_translator(tmp_path, outputs, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = edge_dataset(tmp_path / "edge.h5", taps=6)
    model_path, (_, translator_path) = random_cnn(tmp_path / "model.pt"), saved_unet(tmp_path / "translator.pt")
    metrics = evaluate.run(job_config("evaluate", [f"model_path={model_path}", f"path={data}", "device=cpu",
                                                   f"translator_path={translator_path}"]))
    with open_dataset(data) as d:
        images, true = d.load_images().reshape(-1, SIZE, SIZE), np.repeat(d.targets(), 2, axis=0)
    model = load_model(model_path)
    expected = np.abs(model.predict(load_translator(translator_path).translate(images))[:, 0] - true[:, 0]).mean()
    assert metrics["mae_r_mm"] == pytest.approx(expected)
    assert abs(expected - np.abs(model.predict(images)[:, 0] - true[:, 0]).mean()) > 1e-3  # translating changes it
    (run,) = runs(outputs, "evaluate")
    assert run.data.params["translator_path"] == str(translator_path)
    assert run.data.tags["touchlab.translator"] == str(translator_path)
    assert "-translated-" in run.data.tags["mlflow.runName"]


def test_the_model_perception_reads_translated_frames(tmp_path):
    from touchlab.perception.model import ModelPerception
    from touchlab.pose import Pose

    model_path, (_, translator_path) = random_cnn(tmp_path / "model.pt"), saved_unet(tmp_path / "translator.pt")
    perception = ModelPerception.from_paths(model_path=str(model_path), translator_path=str(translator_path),
                                            device="cpu")
    assert isinstance(perception.model, TranslatedModel)
    frames = np.random.default_rng(2).integers(0, 256, (3, SIZE, SIZE), dtype=np.uint8)
    estimate = perception(frames, Pose())
    expected = load_model(model_path).predict(load_translator(translator_path).translate(frames)).mean(0)
    assert estimate.r == pytest.approx(expected[0] * 1e-3)
    cfg = compose("follow", [f"translator_path={translator_path}", f"model_path={model_path}"])
    assert cfg.perception.translator_path == str(translator_path)
