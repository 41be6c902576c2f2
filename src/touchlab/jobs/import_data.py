"""``touchlab import``: a Bristol-layout image folder → a touchlab dataset, tracked in MLflow."""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from touchlab.dataset import open_dataset
from touchlab.importers.bristol import import_bristol
from touchlab.errors import TouchlabError
from touchlab.tracking import tracked_run
from touchlab.validate import check_number


def validate(cfg: DictConfig) -> None:
    """Column names, signs, offsets and image size checked before any file is read."""
    for key in ("r_column", "theta_column", "dataset"):
        if not isinstance(cfg[key], str) or not cfg[key].strip():
            raise TouchlabError(f"{key}={cfg[key]!r}: must be a non-empty name")
    for key in ("r_sign", "theta_sign"):
        if check_number(key, cfg[key]) == 0:
            raise TouchlabError(f"{key}=0: must be non-zero (1 or -1 flips the axis)")
    for key in ("r_offset_mm", "theta_offset_deg"):
        check_number(key, cfg[key])
    size = cfg.image_size
    if not hasattr(size, "__len__") or isinstance(size, str) or len(size) != 2:
        raise TouchlabError(f"image_size={size!r}: must be [height, width] in pixels")
    for axis, value in zip(("height", "width"), size):
        check_number(f"image_size {axis}", value, 8, 4096, integer=True)


def run(cfg: DictConfig) -> Path:
    validate(cfg)
    out = Path(str(cfg.datasets_dir)) / f"{cfg.dataset}.h5"
    with tracked_run(cfg, "import", run_name=f"import-{cfg.dataset}") as mlrun:
        import_bristol(str(cfg.folder), out, str(cfg.r_column), str(cfg.theta_column),
                       image_size=list(cfg.image_size), r_sign=float(cfg.r_sign),
                       r_offset_mm=float(cfg.r_offset_mm), theta_sign=float(cfg.theta_sign),
                       theta_offset_deg=float(cfg.theta_offset_deg), depth_column=cfg.get("depth_column"),
                       object_name=str(cfg.object_name))
        with open_dataset(out) as data:
            taps = len(data)
        if mlrun is not None:
            import mlflow

            mlflow.log_metric("taps_total", taps)
            mlflow.set_tag("touchlab.dataset", str(out))
    print(f"[touchlab import] {taps} taps from {cfg.folder} -> {out} (train on it with dataset={cfg.dataset})")
    return out
