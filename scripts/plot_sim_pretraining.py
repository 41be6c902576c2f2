"""Plots docs/results/sim_pretraining.csv (val_data MAE per target against the real taps trained on,
from scratch and after sim pretraining) into docs/results/sim_pretraining.png.

Usage: python scripts/plot_sim_pretraining.py [CSV] [PNG]
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TARGETS = (("z_mm", "MAE z (mm)"), ("Rx_deg", "MAE Rx (°)"), ("Ry_deg", "MAE Ry (°)"))


def main(table: Path, figure: Path) -> None:
    """One panel per target, a line per start (scratch, sim), real training taps on a log axis."""
    rows = list(csv.DictReader(table.open()))
    fig, axes = plt.subplots(1, len(TARGETS), figsize=(12, 3.6))
    for ax, (key, label) in zip(axes, TARGETS):
        for start, style in (("scratch", "o-"), ("sim", "s--")):
            points = sorted((int(r["train_taps"]), float(r[key])) for r in rows if r["start"] == start)
            if points:
                ax.plot(*zip(*points), style, label="sim-pretrained" if start == "sim" else "from scratch")
        ax.set_xscale("log")
        ax.set_xlabel("real training taps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle("surface_3d on real TacTip val_data: sim pretraining vs from scratch")
    fig.tight_layout()
    fig.savefig(figure, dpi=120)


if __name__ == "__main__":
    here = Path(__file__).resolve().parents[1] / "docs" / "results"
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else here / "sim_pretraining.csv",
         Path(sys.argv[2]) if len(sys.argv) > 2 else here / "sim_pretraining.png")
