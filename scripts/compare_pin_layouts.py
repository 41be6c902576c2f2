"""Measure the pin layout of two TacTip datasets (e.g. real and simulated) and print them side by side.

    python scripts/compare_pin_layouts.py outputs/datasets/real_surface_train.h5 \
        outputs/datasets/sim_rings331.h5 --out outputs/pin_layouts.png

In the ``--taps`` taps of each dataset nearest rest (smallest depth, shear and tilt) it finds the pins as
bright blobs (connected components of the image above ``--level``), fits the layout's centre, groups
the pins into rings by radius (a gap wider than ``--gap`` px starts a new ring) and prints, as medians
over the taps with the most common number of rings: the pin count, the pins and the radius (px) of
each ring, the pins' radius spread within each ring, the dot area and the disc radius (outermost ring
+ dot radius). The PNG shows each dataset's nearest-rest tap with its rings drawn. The simulated
331-pin skin and its measured match: docs/design.md, "Pin layouts".
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from touchlab.dataset import label_column, open_dataset
from touchlab.errors import TouchlabError

DOT_AREA_PX = (4, 40)  # blob areas (px, at 128×128) counted as pins: smaller is speckle, larger merged pins


@dataclass
class Layout:
    """One image's pins: centroids (column, row), areas (px), the fitted centre and each pin's ring."""

    pins: np.ndarray
    areas: np.ndarray
    centre: np.ndarray
    ring: np.ndarray

    @property
    def radii(self) -> np.ndarray:
        return np.hypot(*(self.pins - self.centre).T)

    def ring_radii(self) -> list[float]:
        return [float(np.median(self.radii[self.ring == k])) for k in range(self.ring.max() + 1)]

    def ring_counts(self) -> list[int]:
        return np.bincount(self.ring).tolist()

    def ring_spread(self) -> list[float]:
        return [float(self.radii[self.ring == k].std()) for k in range(self.ring.max() + 1)]


def pin_blobs(image: np.ndarray, level: int) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (column, row) and areas of the bright blobs of pin size in a grey image."""
    _, _, stats, centroids = cv2.connectedComponentsWithStats((image > level).astype(np.uint8), connectivity=4)
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = (areas >= DOT_AREA_PX[0]) & (areas <= DOT_AREA_PX[1])
    return centroids[1:][keep], areas[keep]


def rings_of(radii: np.ndarray, gap: float) -> np.ndarray:
    """Ring index (0 = innermost) of each radius: sorted radii split where consecutive ones differ by > gap."""
    order = np.argsort(radii)
    ring = np.empty(len(radii), dtype=int)
    ring[order] = np.concatenate([[0], np.cumsum(np.diff(radii[order]) > gap)])
    return ring


def layout_of(image: np.ndarray, level: int, gap: float) -> Layout:
    """The pins of ``image`` grouped into rings about a centre refitted as the mean of the complete rings
    (all but the innermost and outermost: the outer one may be cut by the image's mask)."""
    pins, areas = pin_blobs(image, level)
    centre = pins.mean(axis=0)
    for _ in range(3):
        ring = rings_of(np.hypot(*(pins - centre).T), gap)
        inner = (ring > 0) & (ring < ring.max())
        if inner.any():
            centre = pins[inner].mean(axis=0)
    return Layout(pins, areas, centre, rings_of(np.hypot(*(pins - centre).T), gap))


def nearest_rest(path: Path, taps: int) -> tuple[list[np.ndarray], np.ndarray]:
    """The middle frame of the ``taps`` taps nearest rest, and their pose_z (mm): the smallest
    pose_z + planar shear (mm) + 0.1·tilt (deg), the columns a dataset lacks counting 0."""
    with open_dataset(path) as data:
        column = lambda name: (label_column(data.labels, name, str(path)) if _has(data.labels, name)  # noqa: E731
                               else np.zeros(len(data)))
        z = column("pose_z")
        score = (z + np.hypot(column("shear_x"), column("shear_y"))
                 + 0.1 * np.hypot(column("pose_Rx"), column("pose_Ry")))
        chosen = np.sort(np.argsort(score)[:taps])
        images = data.load_images(chosen.tolist())
        return [tap[images.shape[1] // 2] for tap in images], z[chosen]


def _has(labels, name: str) -> bool:
    try:
        label_column(labels, name)
    except TouchlabError:
        return False
    return True


def summary(name: str, layouts: list[Layout], z: np.ndarray) -> dict[str, object]:
    """Median over the taps of each measured number, over the taps with the most common number of rings
    (a tap deformed so two rings merge, or with stray blobs further out, would shift the ring indices)."""
    counts = [len(layout.ring_counts()) for layout in layouts]
    rings = max(set(counts), key=counts.count)
    used = [layout for layout, n in zip(layouts, counts) if n == rings]
    per = lambda f: np.median([f(layout) for layout in used], axis=0)  # noqa: E731
    dot_area = float(np.median([np.median(layout.areas) for layout in used]))
    radii = per(Layout.ring_radii)
    return {"name": name, "taps": f"{len(used)} of {len(layouts)}", "pose_z": f"{z.min():.2f}-{z.max():.2f}",
            "pins": float(np.median([len(layout.pins) for layout in used])),
            "ring_counts": per(Layout.ring_counts).astype(int).tolist(), "ring_radii": radii.round(2).tolist(),
            "ring_spread": per(Layout.ring_spread).round(2).tolist(), "dot_area": dot_area,
            "disc_radius": round(float(radii[-1] + np.sqrt(dot_area / np.pi)), 2)}


def side_by_side(images: list[np.ndarray], layouts: list[Layout], zoom: int) -> np.ndarray:
    """The images upscaled ``zoom`` times, grey, each with its rings drawn in colour about its centre."""
    panels = []
    for image, layout in zip(images, layouts):
        big = cv2.cvtColor(cv2.resize(image, None, fx=zoom, fy=zoom, interpolation=cv2.INTER_NEAREST),
                           cv2.COLOR_GRAY2BGR)
        centre = tuple(int(round((c + 0.5) * zoom - 0.5)) for c in layout.centre)
        for radius, count in list(zip(layout.ring_radii(), layout.ring_counts()))[1:]:
            if count < 6:  # a stray blob or two (speckle), not a ring
                continue
            cv2.circle(big, centre, int(round(radius * zoom)), (0, 160, 255), 1, cv2.LINE_AA)
        panels.append(big)
    gap = np.full((panels[0].shape[0], 8, 3), 255, dtype=np.uint8)
    return np.hstack([panels[0], gap, *panels[1:]])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("real", type=Path, help="the reference dataset (.h5), e.g. real TacTip taps")
    parser.add_argument("sim", type=Path, help="the dataset to compare with it (.h5), e.g. simulated taps")
    parser.add_argument("--out", type=Path, required=True, help="side-by-side PNG of the nearest-rest taps")
    parser.add_argument("--taps", type=int, default=6, help="taps of each dataset measured (smallest pose_z)")
    parser.add_argument("--level", type=int, default=127, help="grey level above which a pixel is part of a pin")
    parser.add_argument("--gap", type=float, default=2.0, help="radial gap (px) that separates two rings")
    args = parser.parse_args()
    rows, shown, shown_layouts = [], [], []
    for path in (args.real, args.sim):
        images, z = nearest_rest(path, args.taps)
        layouts = [layout_of(image, args.level, args.gap) for image in images]
        first = int(np.argmin(z))
        shown.append(images[first])
        shown_layouts.append(layouts[first])
        rows.append(summary(path.stem, layouts, z))
    for key in rows[0]:
        print(f"{key:>12}: " + " | ".join(str(row[key]) for row in rows))
    real, sim = (np.array(row["ring_radii"]) for row in rows)
    rings = min(len(real), len(sim))
    print(f"{'pin count':>12}: sim/real {rows[1]['pins'] / rows[0]['pins']:.3f}")
    print(f"{'radius diff':>12}: sim − real per ring {np.round(sim[:rings] - real[:rings], 2).tolist()} px "
          f"(max |diff| {np.abs(sim[:rings] - real[:rings])[1:].max():.2f} px over rings 1-{rings - 1})")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), side_by_side(shown, shown_layouts, zoom=4))
    print(f"side by side (left {rows[0]['name']}, right {rows[1]['name']}): {args.out}")


if __name__ == "__main__":
    main()
