"""The Bristol importer on tiny layouts built here: both image folders, both pose schemes, odd image
sizes, shear/object columns, angles across ±180°, the dataset's own processing parameters, and its errors."""
from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from omegaconf import DictConfig, open_dict

from touchlab.config import check_overrides, compose
from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.importers.bristol import import_bristol
from touchlab.jobs import import_data, train
from touchlab.model.store import load_model
from touchlab.sensor.preprocess import Preprocess
from touchlab.task import Task, builtin_task, check_target_values, wrap_degrees

YAW = [-180.0, -179.5, -90.0, 0.0, 90.0, 179.5]  # across ±180°


def labels_of(k: int) -> dict[str, float]:
    """Tap k's pose (Bristol names) and shear, each distinct per tap and per column."""
    return {"pose_x": 0.5 * k - 1, "pose_y": 0.25 * k, "pose_z": 1 + 0.7 * k, "pose_Rx": -25 + 9.5 * k,
            "pose_Ry": 20 - 7.25 * k, "pose_Rz": YAW[k % len(YAW)], "shear_x": -5 + 1.5 * k, "shear_Rz": 0.1 * k}


def bristol_folder(root: Path, image_dir: str = "processed_images", scheme: str = "xyz", size=(44, 45),
                   n: int = 6, params: dict | None = None, colour: bool = False) -> Path:
    """A Bristol-layout folder: ``image_dir/image_N.png`` (H×W ``size``; a bright band as wide as N) and targets.csv.

    ``scheme`` "xyz" writes sensor_image, object_label, pose_x … pose_Rz, shear_x, shear_Rz, object_x;
    "123" the older sensor_image, pose_1 … pose_6.
    """
    (root / image_dir).mkdir(parents=True)
    poses = ["pose_x", "pose_y", "pose_z", "pose_Rx", "pose_Ry", "pose_Rz"]
    header = (["sensor_image", "object_label", *poses, "shear_x", "shear_Rz", "object_x"] if scheme == "xyz"
              else ["sensor_image", *(f"pose_{i}" for i in range(1, 7))])
    lines = [",".join(header)]
    height, width = size
    for k in range(n):
        image = np.full((height, width, 3) if colour else (height, width), 30, np.uint8)
        image[:, : int(width * (k + 1) / (n + 1))] = 220
        cv2.imwrite(str(root / image_dir / f"image_{k + 1}.png"), image)
        values = labels_of(k)
        row = [f"image_{k + 1}.png"] + (["surface"] if scheme == "xyz" else []) + [repr(values[p]) for p in poses]
        if scheme == "xyz":
            row += [repr(values["shear_x"]), repr(values["shear_Rz"]), "-50"]
        lines.append(",".join(row))
    (root / "targets.csv").write_text("\n".join(lines) + "\n")
    if params is not None:
        name = "sensor_image_params.json" if image_dir == "images" else "processed_image_params.json"
        (root / name).write_text(json.dumps(params))
    return root


def test_the_layouts_untouched_image_0_becomes_the_reference_image(tmp_path):
    folder = bristol_folder(tmp_path / "published", n=3)
    rest = np.full((44, 45), 30, np.uint8)
    rest[10:20, 10:20] = 240
    cv2.imwrite(str(folder / "processed_images" / "image_0.png"), rest)
    summary = import_bristol(folder, tmp_path / "d.h5", image_size=(44, 45), progress=False)
    with open_dataset(summary.path) as ds:
        np.testing.assert_array_equal(ds.attrs["reference_image"], rest)
        assert len(ds) == 3  # the reference is no tap
    plain = import_bristol(bristol_folder(tmp_path / "other", n=3), tmp_path / "e.h5", progress=False)
    with open_dataset(plain.path) as ds:
        assert "reference_image" not in ds.attrs


@pytest.mark.parametrize("image_dir, scheme, size", [
    ("processed_images", "xyz", (44, 45)),
    ("images", "123", (60, 50)),
    ("processed_images", "123", (50, 60)),
    ("images", "xyz", (45, 44)),
])
def test_layouts_import_with_their_labels_by_name(tmp_path, image_dir, scheme, size):
    folder = bristol_folder(tmp_path / "published", image_dir, scheme, size, colour=image_dir == "images")
    summary = import_bristol(folder, tmp_path / "datasets" / "d.h5", image_size=(32, 48), progress=False)
    assert summary.taps == 6 and summary.source_sizes == [size] and summary.image_size == (32, 48)
    expected = ["pose_x", "pose_y", "pose_z", "pose_Rx", "pose_Ry", "pose_Rz"]
    if scheme == "xyz":
        expected += ["shear_x", "shear_Rz", "object_x"]
    assert summary.columns == [*expected, "object"]
    with open_dataset(summary.path) as ds:
        assert len(ds) == 6 and ds.frames == 1 and ds.image_shape == (32, 48)
        assert sorted(ds.labels) == sorted(summary.columns)
        for column in expected:
            assert ds.labels[column].dtype == np.float64
            want = [-50.0] * 6 if column == "object_x" else [labels_of(k)[column] for k in range(6)]
            np.testing.assert_allclose(ds.labels[column], want, err_msg=column)
        np.testing.assert_allclose(ds.labels["pose_Rz"], YAW)  # no wrapping or clipping of ±180°
        assert list(ds.labels["object"]) == ["surface" if scheme == "xyz" else "unknown"] * 6
        bright = (ds.images[:, 0] > 125).mean(axis=(1, 2))
        assert np.all(np.diff(bright) > 0)  # the bright band widens with N: images kept in csv order
    assert sorted(p.name for p in summary.path.parent.iterdir()) == [".d.h5.lock", "d.h5"]  # no partial left


def raw_frame(height: int = 80, width: int = 100) -> np.ndarray:
    """A grey camera frame: dark background with bright dots and a bright rim outside the pin area."""
    frame = np.full((height, width), 60, np.uint8)
    for y in range(10, height - 10, 9):
        for x in range(10, width - 10, 9):
            cv2.circle(frame, (x, y), 2, 200, -1)
    frame[:3] = 250
    return frame


def test_raw_images_get_the_datasets_crop_threshold_and_mask(tmp_path):
    params = {"bbox": [20, 5, 80, 65], "thresh": [11, 5], "circle_mask_radius": 25, "gray": True}
    folder = bristol_folder(tmp_path / "raw", "images", n=2, params=params)
    for k in (1, 2):
        cv2.imwrite(str(folder / "images" / f"image_{k}.png"), raw_frame())
    summary = import_bristol(folder, tmp_path / "d.h5", image_size=(60, 60), progress=False)
    crop = raw_frame()[5:65, 20:80]
    want = cv2.adaptiveThreshold(crop, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY, 11, 5)
    yy, xx = np.mgrid[:60, :60]
    outside = (yy - 30) ** 2 + (xx - 30) ** 2 > 26 ** 2
    want[outside] = 0
    with open_dataset(summary.path) as ds:
        image = ds.images[0, 0]
    assert image[0, 0] == 0 and image[2, 30] == 0  # outside the mask: black, though the source is bright there
    inside = (yy - 30) ** 2 + (xx - 30) ** 2 < 24 ** 2
    np.testing.assert_array_equal(image[inside], want[inside])
    assert set(np.unique(image)) == {0, 255}
    assert "bbox=[20, 5, 80, 65] (sensor_image_params.json, on 2 images)" in summary.preprocessing


def test_processing_already_done_is_not_repeated(tmp_path):
    """processed_images/ are only resized; raw images already of the bbox's size and binary are only masked."""
    params = {"bbox": [20, 5, 80, 65], "thresh": [11, 5], "circle_mask_radius": 25}
    done = np.where(raw_frame()[5:65, 20:80] > 100, 255, 0).astype(np.uint8)
    for image_dir in ("processed_images", "images"):
        folder = bristol_folder(tmp_path / image_dir, image_dir, n=2, params=params)
        for k in (1, 2):
            cv2.imwrite(str(folder / image_dir / f"image_{k}.png"), done)
        summary = import_bristol(folder, tmp_path / f"{image_dir}.h5", image_size=(60, 60), progress=False)
        with open_dataset(summary.path) as ds:
            image = ds.images[1, 0]
        if image_dir == "processed_images":
            np.testing.assert_array_equal(image, done)
            assert "processed_image_params.json records processing already done" in summary.preprocessing
        else:
            np.testing.assert_array_equal(image, Preprocess.from_bristol((60, 60), {"circle_mask_radius": 25})(done))
            assert "bbox=[20, 5, 80, 65] (sensor_image_params.json, on 0 images)" in summary.preprocessing


def test_config_preprocessing_overrides_the_datasets_own(tmp_path):
    folder = bristol_folder(tmp_path / "raw", "images", n=1, params={"bbox": [0, 0, 10, 10], "thresh": [11, 5]})
    cv2.imwrite(str(folder / "images" / "image_1.png"), raw_frame())
    summary = import_bristol(folder, tmp_path / "d.h5", image_size=(40, 50), progress=False,
                             preprocess={"bbox": [0, 0, 100, 80], "thresh": False})
    with open_dataset(summary.path) as ds:
        image = ds.images[0, 0]
    np.testing.assert_array_equal(image, cv2.resize(raw_frame(), (50, 40), interpolation=cv2.INTER_AREA))


def assert_error_leaves_nothing(out_dir: Path, match: str, **kwargs) -> None:
    with pytest.raises(TouchlabError, match=match):
        import_bristol(out_path=out_dir / "d.h5", progress=False, **kwargs)
    assert not out_dir.exists() or [p.name for p in out_dir.iterdir()] in ([], [".d.h5.lock"])  # the lock stays


def test_each_bad_input_is_one_clear_error_and_leaves_no_file(tmp_path):
    out = tmp_path / "datasets"
    out.mkdir()
    folder = bristol_folder(tmp_path / "b", "processed_images", "xyz")
    assert_error_leaves_nothing(out, r"folder=.*nowhere is not a folder", folder=tmp_path / "nowhere")
    empty = tmp_path / "empty"
    empty.mkdir()
    assert_error_leaves_nothing(out, r"has no images/ or processed_images/ folder", folder=empty)
    assert_error_leaves_nothing(out, r"image_dir='frames': .* has no such folder; its folders: processed_images",
                                folder=folder, image_dir="frames")
    assert_error_leaves_nothing(out, r"has no image column 'frame'.*set image_column=", folder=folder,
                                image_column="frame")
    odd = Task.from_config({"name": "odd", "targets": [{"name": "r", "column": "pose_x", "unit": "mm"},
                                                       {"name": "q", "column": "pose_q", "unit": "mm"}],
                            "central": {"target": "r", "max_abs": 3.0}})
    assert_error_leaves_nothing(out, r"^task=odd \(r mm, q mm\) reads label columns pose_x, pose_q; .*targets.csv "
                                     r"lacks pose_q \(its numeric columns, .*: pose_x, pose_y, .*object_x\); pass the "
                                     r"task this data is for \(task=NAME\) or map the target to a column with "
                                     r"task.targets.1.column=COLUMN$", folder=folder, task=odd)

    lines = (folder / "targets.csv").read_text().splitlines()
    lines[3] = lines[3].replace("surface,", "surface,abc,", 1).replace(",-50", "")  # row 3: pose_x = abc
    (folder / "targets.csv").write_text("\n".join(lines) + "\n")
    assert_error_leaves_nothing(out, r"row 3 \(image_3.png\): pose_x='abc' is not a number", folder=folder)
    (folder / "targets.csv").write_text("\n".join(lines[:3] + lines[4:]) + "\n")
    (folder / "processed_images" / "image_5.png").write_bytes(b"not a png")  # found only while streaming
    assert_error_leaves_nothing(out, r"image .*image_5.png \(row 4 of targets.csv\) cannot be read", folder=folder)
    (folder / "processed_images" / "image_5.png").unlink()
    assert_error_leaves_nothing(out, r"names image file\(s\) missing from .*processed_images: image_5.png",
                                folder=folder)
    (folder / "targets.csv").unlink()
    assert_error_leaves_nothing(out, r"has no targets.csv", folder=folder)
    (folder / "images").mkdir()
    assert_error_leaves_nothing(out, r"holds both images/ and processed_images/; choose one with image_dir=",
                                folder=folder)


def test_an_existing_dataset_is_not_overwritten(tmp_path):
    folder = bristol_folder(tmp_path / "b")
    import_bristol(folder, tmp_path / "d.h5", progress=False)
    with pytest.raises(TouchlabError, match=r"d.h5 already exists; delete it or import under another dataset="):
        import_bristol(folder, tmp_path / "d.h5", progress=False)


def test_an_interrupted_import_leaves_only_a_hidden_partial_that_the_same_import_resumes(tmp_path, monkeypatch):
    folder = bristol_folder(tmp_path / "b")
    read = cv2.imread
    calls = []

    def interrupted_after_three(path, flags):
        calls.append(path)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return read(path, flags)

    monkeypatch.setattr(cv2, "imread", interrupted_after_three)
    out = tmp_path / "datasets" / "d.h5"
    with pytest.raises(KeyboardInterrupt):
        import_bristol(folder, out, progress=False)
    monkeypatch.setattr(cv2, "imread", read)
    assert sorted(p.name for p in out.parent.iterdir()) == [".d.h5.lock", ".d.partial.h5"] and not out.exists()
    summary = import_bristol(folder, out, progress=False)
    assert summary.resumed_at == 3 and sorted(p.name for p in out.parent.iterdir()) == [".d.h5.lock", "d.h5"]
    with open_dataset(out) as ds:
        np.testing.assert_allclose(ds.labels["pose_z"], [labels_of(k)["pose_z"] for k in range(6)])
        bright = (ds.images[:, 0] > 125).mean(axis=(1, 2))
        assert np.all(np.diff(bright) > 0)


def job_config(job: str, overrides: list[str]) -> DictConfig:
    """A job's composed config without the Hydra node, to call ``run(cfg)`` in-process."""
    cfg = compose(job, [*overrides, "tracking.enabled=false"])
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg


def test_import_checks_the_default_tasks_columns_before_reading_images(tmp_path, outputs):
    """Without task=, the labels must hold edge_2d's columns: a targets.csv of forces is refused, listing both."""
    (tmp_path / "forces" / "images").mkdir(parents=True)
    (tmp_path / "forces" / "targets.csv").write_text("sensor_image,force_x,force_z\nimage_1.png,0.1,2.0\n")
    with pytest.raises(TouchlabError, match=r"^task=edge_2d \(r mm, theta deg\) reads label columns pose_x, pose_Rz; "
                                            r".*targets.csv lacks pose_x, pose_Rz \(its numeric columns, .*: "
                                            r"force_x, force_z\); pass the task this data is for"):
        import_data.run(job_config("import", [f"folder={tmp_path / 'forces'}"]))
    assert not (outputs / "datasets").exists() or not list((outputs / "datasets").iterdir())


def test_a_constant_target_or_an_unwrapped_full_turn_is_refused_naming_the_key(tmp_path):
    task = builtin_task("edge_2d")
    varying = np.linspace(-3, 3, 5)
    labels = {"pose_x": np.zeros(5), "pose_y": varying, "pose_Rz": np.linspace(-40, 40, 5), "object_x": np.ones(5)}
    with pytest.raises(TouchlabError, match=r"^task=edge_2d \(r mm, theta deg\): target r reads column pose_x, which "
                                            r"is 0 in every tap of DATA; map it to the column that holds r with "
                                            r"task.targets.0.column=COLUMN \(columns that vary: pose_y\), or pass the "
                                            r"task this data is for$"):
        check_target_values(task, np.stack([labels["pose_x"], labels["pose_Rz"]], 1), "DATA", labels)
    yaw = np.array([-179.0, -90.0, 0.0, 90.0, 179.0])
    with pytest.raises(TouchlabError, match=r"target theta \(pose_Rz\) spans 358° \(-179° to 179°\) in DATA without "
                                            r"wrapping, .*; set task.targets.1.wrap=true$"):
        check_target_values(task, np.stack([varying, yaw], 1), "DATA")
    check_target_values(task, np.stack([varying, np.linspace(-150, 150, 5)], 1), "DATA")  # 300°: allowed
    wrapped = Task.from_config({**task.to_config(), "targets": [
        {"name": "r", "column": "pose_x", "unit": "mm"}, {"name": "theta", "column": "pose_Rz", "unit": "deg",
                                                          "wrap": True}]})
    check_target_values(wrapped, np.stack([varying, yaw], 1), "DATA")
    check_target_values(task, np.zeros((1, 2)), "DATA")  # one tap has no spread to judge


EDGE_PX, MM_PER_PX = 32, 0.25


def edge_image(r_mm: float, yaw_deg: float) -> np.ndarray:
    """A grey edge: bright on the object's side of a line ``r_mm`` from the centre, at angle ``yaw_deg``."""
    c = (np.arange(EDGE_PX) - (EDGE_PX - 1) / 2) * MM_PER_PX
    x, y = np.meshgrid(c, -c)
    t = np.radians(yaw_deg)
    distance = x * np.sin(t) + y * np.cos(t) - r_mm
    return (40 + 180 / (1 + np.exp(distance / 0.4))).astype(np.uint8)


def another_labs_folder(root: Path, n: int, seed: int = 0) -> Path:
    """Another lab's layout: r in pose_2 (pose_1 all zero), a yaw over the whole ±180° in pose_6."""
    rng = np.random.default_rng(seed)
    (root / "processed_images").mkdir(parents=True)
    lines = ["sensor_image,pose_1,pose_2,pose_3,pose_4,pose_5,pose_6"]
    for k in range(n):
        r, yaw = rng.uniform(-3, 3), rng.uniform(-180, 180)
        cv2.imwrite(str(root / "processed_images" / f"image_{k}.png"), edge_image(r, yaw))
        lines.append(f"image_{k}.png,0,{r!r},3.0,0,0,{yaw!r}")
    (root / "targets.csv").write_text("\n".join(lines) + "\n")
    return root


@pytest.mark.integration
def test_another_labs_layout_is_refused_by_default_and_trains_once_its_columns_are_mapped(tmp_path, outputs,
                                                                                           monkeypatch):
    monkeypatch.chdir(tmp_path)  # the run folder of a job run outside Hydra
    folder = another_labs_folder(tmp_path / "lab", 320)
    imported = [f"folder={folder}", f"image_size=[{EDGE_PX},{EDGE_PX}]"]
    with pytest.raises(TouchlabError, match=r"target r reads column pose_x, which is 0 in every tap of .*targets.csv; "
                                            r"map it .* task.targets.0.column=COLUMN \(columns that vary: pose_y\)"):
        import_data.run(job_config("import", imported))
    with pytest.raises(TouchlabError, match=r"target theta \(pose_Rz\) spans 3\d\d° .* set task.targets.1.wrap=true"):
        import_data.run(job_config("import", [*imported, "task.targets.0.column=pose_y"]))
    mapped = ["task.targets.0.column=pose_y", "task.targets.1.wrap=true"]
    check_overrides("train", mapped)  # one-key overrides pass the up-front check
    import_data.run(job_config("import", [*imported, *mapped]))

    small = ["dataset=imported", f"model.image_size=[{EDGE_PX},{EDGE_PX}]", "model.conv_channels=[8,16,16]",
             "model.dropout=0", "max_epochs=6", "patience=6", "lr=3e-3", "threads=2", "log_mlflow_model=false"]
    with pytest.raises(TouchlabError, match=r"which is 0 in every tap of dataset .*imported.h5"):
        train.run(job_config("train", small))  # the default task at train: refused too, not MAE r 0.000 mm
    model = load_model(train.run(job_config("train", [*small, *mapped])))
    rng = np.random.default_rng(1)  # unseen taps
    r, yaw = rng.uniform(-3, 3, 200), rng.uniform(-180, 180, 200)
    predicted = model.predict(np.stack([edge_image(a, b) for a, b in zip(r, yaw)]))
    r_error = np.abs(predicted[:, 0] - r)
    yaw_error = np.abs(wrap_degrees(predicted[:, 1] - yaw))
    assert r_error.mean() < 0.75  # half the constant predictor's 1.5 mm
    assert yaw_error.mean() < 15  # the constant predictor's is 90°
    assert np.median(yaw_error[np.abs(yaw) > 150]) < 15  # wrapping: no jump across ±180°
