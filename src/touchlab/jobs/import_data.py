"""``touchlab import``: a Bristol-layout image folder → a touchlab dataset, tracked in MLflow."""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from touchlab.dataset import open_dataset
from touchlab.importers.bristol import import_bristol
from touchlab.tracking import tracked_run


def run(cfg: DictConfig) -> Path:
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
