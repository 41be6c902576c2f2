"""``touchlab report`` reads a real (temporary) MLflow store and lays out Table 1 and comparisons."""
import csv

import mlflow

from touchlab.config import compose
from touchlab.jobs import report


def _log_follow(label: str, completed: float, mae_r: float, mae_theta: float, paper_cnn: str) -> None:
    with mlflow.start_run(run_name=label, tags={"touchlab.job": "follow"}):
        mlflow.log_params({"row.label": label, "row.experiment": "tapping contact", "paper.cnn": paper_cnn,
                           "paper.probabilistic": "fail", "sensor.name": "tactip_sim"})
        mlflow.log_metrics({"completed": completed, "mae_r_mm": mae_r, "mae_theta_deg": mae_theta, "steps": 40})
        if not completed:
            mlflow.set_tag("failure_reason", "lost the edge")


def test_report_builds_table1_from_tracked_runs(outputs):
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    mlflow.set_experiment("follow")
    _log_follow("r_init=-6mm", 1.0, 0.42, 6.3, "0 mm, 6°")
    _log_follow("step=9mm", 0.0, 5.0, 40.0, "1 mm, 17°")
    cfg = compose("report", [f"out={outputs}/report", "figure_artifact=null"])
    md = report.run(cfg)
    text = md.read_text()
    assert "| tapping contact | r_init=-6mm | fail | 0 mm, 6° | 0.4 mm, 6° | yes | 40 |" in text
    assert "fail (lost the edge)" in text
    with open(outputs / "report" / "table1.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["variation"] for r in rows] == ["r_init=-6mm", "step=9mm"]
    assert rows[1]["completed"] == "no"


def test_report_compares_any_runs_grouped_by_a_param(outputs):
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    mlflow.set_experiment("evaluate")
    for sensor, err in (("tactip_sim", 0.2), ("tactip_sim", 0.4), ("tactip_331", 0.1)):
        with mlflow.start_run(tags={"touchlab.job": "evaluate"}):
            mlflow.log_params({"sensor.name": sensor})
            mlflow.log_metric("mae_r_mm", err)
    cfg = compose("report", [f"out={outputs}/cmp", "experiments=[evaluate]", "job=evaluate",
                             "group_by=[sensor.name]", "metrics=[mae_r_mm]", "figure_artifact=null"])
    text = report.run(cfg).read_text()
    assert "| tactip_sim | 2 | 0.300 |" in text
    assert "| tactip_331 | 1 | 0.100 |" in text
