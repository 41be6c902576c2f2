"""The MJCF of ``robot=arm``: a 6-revolute-joint arm (shoulder, elbow, spherical wrist) carrying the sensor.

Written for touchlab (MIT, like the rest of the package). The proportions are those of a
mid-size industrial arm: a 0.25 m column, a 0.35 m upper arm, a 0.30 m forearm to the wrist
centre and 0.06 m between the wrist axes, then the sensor (``tool_length`` from the last wrist axis
to the pad tip). In the zero configuration every link points along the base's +x. Each joint has
a position servo (``<position>`` actuator, ``kp`` and ``dampratio`` per joint) stepped at the
physics rate; gravity is compensated (``gravcomp``), as an industrial controller does. The body
``sensor_mount`` (fixed to the flange) and its site ``tip`` are the pad tip with the sensor frame's
axes (z back along the sensor, towards the flange); the world mounts the pad's collision sphere on
that body (:meth:`touchlab.world.World.mount`). The arm's own geoms are visual only (no contacts).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: (name, axis, range in degrees, kp N·m/rad, max speed deg/s) of the six joints, base to flange.
JOINTS: tuple[tuple[str, str, tuple[float, float], float, float], ...] = (
    ("base_yaw", "0 0 1", (-170.0, 170.0), 2000.0, 150.0),
    ("shoulder", "0 1 0", (-120.0, 60.0), 2000.0, 150.0),
    ("elbow", "0 1 0", (-10.0, 160.0), 1000.0, 180.0),
    ("wrist_roll", "1 0 0", (-180.0, 180.0), 60.0, 300.0),
    ("wrist_pitch", "0 1 0", (-125.0, 125.0), 60.0, 300.0),
    ("flange_roll", "1 0 0", (-400.0, 400.0), 20.0, 300.0),   # ±400°: axis 6 of the paper's ABB IRB 120
)


TOOL_BODY = "sensor_mount"
#: Indices in JOINTS of the spherical wrist's roll, pitch and flange roll.
WRIST_ROLL, WRIST_PITCH, FLANGE_ROLL = 3, 4, 5


def wrist_twin(joints: np.ndarray, flange_near: float) -> np.ndarray:
    """The other wrist configuration that puts the tool at the same pose: wrist roll turned by π (back into
    its ±180° range), wrist pitch negated, flange roll turned by π (of ψ ± π the one nearer ``flange_near``).

    Rx(φ+π)·Ry(−θ)·Rx(ψ+π) = Rx(φ)·Ry(θ)·Rx(ψ), and the wrist's link offsets lie along the roll axes (x),
    which Rx(π) leaves alone, so the twin's tool pose is the same exactly. Near the wrist singularity
    (pitch 0: wrist and flange roll aligned) a small turn about the lost axis swings the wrist roll by up
    to 90° either way, and crossing it takes the IK onto the twin branch, whose wrist roll sits at ±180°,
    its joint limit; the twin brings it back.
    """
    twin = np.array(joints, dtype=float)
    roll = twin[WRIST_ROLL]
    twin[WRIST_ROLL] = roll - math.pi if roll > 0 else roll + math.pi
    twin[WRIST_PITCH] = -twin[WRIST_PITCH]
    flange = twin[FLANGE_ROLL]
    twin[FLANGE_ROLL] = min((flange - math.pi, flange + math.pi), key=lambda v: abs(v - flange_near))
    return twin


def arm_mjcf(base: Sequence[float], tool_length: float, dampratio: float, timestep: float, gain: float = 1.0) -> str:
    """The arm's MJCF with its base at ``base`` (m, work frame), the pad tip ``tool_length`` (m) past the wrist
    and every joint's servo stiffness ``kp`` scaled by ``gain``."""
    joints = {name: (axis, rng) for name, axis, rng, _, _ in JOINTS}

    def joint(name: str) -> str:
        axis, (lo, hi) = joints[name]
        return f'<joint name="{name}" axis="{axis}" range="{math.radians(lo):.6f} {math.radians(hi):.6f}"/>'

    actuators = "\n    ".join(
        f'<position name="{name}" joint="{name}" kp="{kp * gain:g}" dampratio="{dampratio}" '
        f'ctrlrange="{math.radians(rng[0]):.6f} {math.radians(rng[1]):.6f}"/>'
        for name, _, rng, kp, _ in JOINTS
    )
    x, y, z = (float(v) for v in base)
    sensor = tool_length - 0.03
    return f"""<mujoco model="touchlab_arm6">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep}" integrator="implicitfast"/>
  <default>
    <joint damping="1" armature="0.05"/>
    <geom contype="0" conaffinity="0" density="1500" rgba="0.75 0.75 0.78 1"/>
  </default>
  <worldbody>
    <body name="base" pos="{x} {y} {z}">
      <geom type="cylinder" size="0.07 0.04" pos="0 0 0.04" rgba="0.3 0.3 0.32 1"/>
      <body name="column" pos="0 0 0.08" gravcomp="1">
        {joint("base_yaw")}
        <geom type="capsule" fromto="0 0 0 0 0 0.17" size="0.05"/>
        <body name="upper_arm" pos="0 0 0.17" gravcomp="1">
          {joint("shoulder")}
          <geom type="capsule" fromto="0 0 0 0.35 0 0" size="0.045"/>
          <body name="forearm" pos="0.35 0 0" gravcomp="1">
            {joint("elbow")}
            <geom type="capsule" fromto="0 0 0 0.30 0 0" size="0.035"/>
            <body name="wrist_1" pos="0.30 0 0" gravcomp="1">
              {joint("wrist_roll")}
              <geom type="cylinder" fromto="0 0 0 0.03 0 0" size="0.035"/>
              <body name="wrist_2" pos="0.03 0 0" gravcomp="1">
                {joint("wrist_pitch")}
                <geom type="sphere" size="0.035"/>
                <body name="flange" pos="0.03 0 0" gravcomp="1">
                  {joint("flange_roll")}
                  <geom type="cylinder" fromto="0 0 0 {sensor:.4f} 0 0" size="0.02" rgba="0.1 0.1 0.1 1"/>
                  <body name="{TOOL_BODY}" pos="{tool_length - 0.03:.4f} 0 0" gravcomp="1" quat="{math.cos(math.pi / 4):.9f} 0 {-math.sin(math.pi / 4):.9f} 0">
                    <site name="tip" size="0.005"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    {actuators}
  </actuator>
</mujoco>
"""
