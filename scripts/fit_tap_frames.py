"""Fit tactip_sim to tactip_flex on the frames a CNN sees: the kept frames of whole dynamic taps.

`touchlab calibrate` compares one field per contact (a press after a hold, a lift, a slide); this
research script compares the 7 kept frames of 14 taps (r = -4.5 ... 4.5 mm, θ = 0°, 30°) by the mean
per-frame relative pin-field error, and searches the keys named on the command line (bounded
Powell). It found the press-shear constants of README "Sensor fidelity". Until calibrate has a tap
contact kind, this is how they are reproduced:

    .venv/bin/python scripts/fit_tap_frames.py --evaluate                      # default constants: 0.296
    .venv/bin/python scripts/fit_tap_frames.py --evaluate press_shear_mm=0.189 press_shear_length_mm=1.744 \
        membrane_sigma_mm=1.974 pin_length_mm=3.971 normal_push=0.672 drape_length_mm=2.316    # 0.277
    .venv/bin/python scripts/fit_tap_frames.py --fit press_shear_mm,press_shear_length_mm,membrane_sigma_mm
"""
from __future__ import annotations

import argparse
import math

import numpy as np
from omegaconf import OmegaConf
from scipy.optimize import minimize

from touchlab.config import compose
from touchlab.motion import Tap, peak_frames, peak_window
from touchlab.plugins import build, build_kind
from touchlab.rig import build_rig

MM = 1e-3
POSES = [(r, t) for r in (-4.5, -3.0, -1.5, 0.0, 1.5, 3.0, 4.5) for t in (0.0, 30.0)]
KEPT = 7


class PinRecorder:
    """A sensor wrapper that keeps each frame's pin displacement (pixels) besides returning the image."""

    def __init__(self, sensor) -> None:  # noqa: ANN001 - any sensor with last_pins and reference_pins
        self.sensor, self.fields = sensor, []

    def read(self) -> np.ndarray:
        image = self.sensor.read()
        self.fields.append(np.asarray(self.sensor.last_pins, float) - np.asarray(self.sensor.reference_pins, float))
        return image

    def __getattr__(self, name: str):  # noqa: ANN204 - everything else is the sensor's
        return getattr(self.sensor, name)


def tap_fields(rig, sensor, tap: Tap) -> list[np.ndarray]:  # noqa: ANN001
    """The kept frames' pin fields (KEPT × 127 × 2) of one tap at each of POSES."""
    contour = rig.object.contour
    index = contour.index_facing(math.pi / 2)
    out = []
    for r, theta in POSES:
        recorder = PinRecorder(sensor)
        sensor.reset(seed=0)
        result = tap.run(rig.robot, recorder, contour.edge_pose(index, r * MM, math.radians(theta), 0.0))
        _, peak = peak_frames(result.frames, KEPT, return_peak=True)
        out.append(np.array(recorder.fields)[peak_window(peak, KEPT, len(result.frames))])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--evaluate", action="store_true", help="only score the constants given as key=value")
    parser.add_argument("--fit", default="", help="comma-separated tactip_sim keys to search (from the given values)")
    parser.add_argument("--max-evaluations", type=int, default=250)
    parser.add_argument("values", nargs="*", help="tactip_sim key=value overrides")
    args = parser.parse_args()
    flex_cfg, sim_cfg = compose("collect", ["sensor=tactip_flex"]), compose("collect", [])
    start = {k: float(v) for k, v in (item.split("=", 1) for item in args.values)}
    with build_rig(flex_cfg) as rig:
        tap = build(flex_cfg.motion, Tap, kind="motion")
        reference = tap_fields(rig, rig.sensor, tap)

        def error(values: dict[str, float]) -> float:
            sensor = build_kind("sensor", OmegaConf.merge(sim_cfg.sensor, values), world=rig.world)
            try:
                fields = tap_fields(rig, sensor, tap)
            finally:
                sensor.close()
            return float(np.mean([np.linalg.norm(f - g) / np.linalg.norm(g)
                                  for tf, tg in zip(fields, reference) for f, g in zip(tf, tg)]))

        print(f"mean per-frame relative field error with {start or 'the defaults'}: {error(start):.4f}")
        names = [k for k in args.fit.split(",") if k]
        if args.evaluate or not names:
            return
        x0 = np.array([start.get(k, float(sim_cfg.sensor[k])) for k in names])
        bounds = [(0.0, 2.0 if "shear" in k else 10.0) for k in names]
        found = minimize(lambda x: error({**start, **dict(zip(names, map(float, x)))}), x0, method="Powell",
                         bounds=bounds, options={"maxfev": args.max_evaluations, "xtol": 1e-3, "ftol": 1e-4})
        best = {**start, **{k: round(float(v), 4) for k, v in zip(names, found.x)}}
        print(f"best {found.fun:.4f}: " + " ".join(f"{k}={v:g}" for k, v in best.items()))


if __name__ == "__main__":
    main()
