"""The MuJoCo scene every simulated job shares: floor, object, light and a mocap sensor body.

The sensor body's origin is the pad tip; its axes are the sensor frame (x = yaw direction, z up
along the sensor axis). It carries the pad (a visual sphere, no collisions) and an orthographic
depth camera looking down, which ``render_depth`` uses to measure the object's top surface under
the pad. Rendering is created lazily, so scenes without a GL context still serve the raster path.
"""
from __future__ import annotations

import mujoco
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.base import TactileObject
from touchlab.pose import Pose

SENSOR_BODY = "sensor"
DEPTH_CAMERA = "sensor_depth"
OBJECT_GROUP = 1
PAD_GROUP = 2
CAMERA_HEIGHT = 0.08  # metres above the pad tip; must exceed the object's height under the pad


class World:
    """A scene holding ``obj`` and a sensor whose pose is set directly (a mocap body)."""

    def __init__(self, obj: TactileObject, pad_radius: float = 0.02) -> None:
        if not pad_radius > 0:
            raise TouchlabError(f"pad_radius must be > 0 m, got {pad_radius}")
        self.obj = obj
        self.pad_radius = float(pad_radius)
        self.spec = self._build_spec()
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._mocap = self.model.body(SENSOR_BODY).mocapid[0]
        self._camera = self.model.camera(DEPTH_CAMERA).id
        self._renderer: mujoco.Renderer | None = None
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[OBJECT_GROUP] = 1
        self._pose = Pose()
        self.set_sensor_pose(Pose(z=obj.surface_z() + 0.05))

    def _build_spec(self) -> mujoco.MjSpec:
        spec = mujoco.MjSpec()
        spec.modelname = f"touchlab_{self.obj.name}"
        spec.visual.quality.shadowsize = 0
        # Fix the clipping planes in metres (near/far are multiples of the model extent).
        spec.stat.extent = 1.0
        spec.visual.map.znear = 0.005
        spec.visual.map.zfar = 1.0
        spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.5, 0.5, 0.01], group=0,
            rgba=[0.35, 0.35, 0.38, 1],
        )
        spec.worldbody.add_light(name="light", pos=[0, 0, 1.0], dir=[0, 0, -1], castshadow=False)
        self.obj.add_to_spec(spec)
        body = spec.worldbody.add_body(name=SENSOR_BODY, mocap=True)
        body.add_geom(
            name="pad", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.pad_radius, 0, 0],
            pos=[0, 0, self.pad_radius], group=PAD_GROUP, contype=0, conaffinity=0,
            rgba=[0.1, 0.1, 0.1, 0.6],
        )
        body.add_camera(
            name=DEPTH_CAMERA, pos=[0, 0, CAMERA_HEIGHT], quat=[1, 0, 0, 0],
            proj=mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC, fovy=2 * self.pad_radius,
        )
        return spec

    @property
    def sensor_pose(self) -> Pose:
        """The pose last set with ``set_sensor_pose``."""
        return self._pose

    def set_sensor_pose(self, pose: Pose) -> None:
        """Place the sensor (pad tip at ``pose``) and update the kinematics."""
        self._pose = pose
        self.data.mocap_pos[self._mocap] = (pose.x, pose.y, pose.z)
        self.data.mocap_quat[self._mocap] = pose.quaternion()
        mujoco.mj_forward(self.model, self.data)

    def render_depth(self, resolution: int, level: bool = False) -> np.ndarray:
        """Object top-surface height (metres above the table) on a square grid under the pad.

        The grid spans 2·pad_radius in the sensor frame, ``resolution`` pixels a side; row 0 is
        sensor +y (image up), column 0 is sensor −x. Where no object is seen the height is 0.
        ``level`` renders with the sensor's roll and pitch taken out (looking straight down at its
        x, y and yaw), so the heights are vertical, as a tilted pad model wants them.
        """
        if self._renderer is None or self._renderer.width != resolution:
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = mujoco.Renderer(self.model, height=resolution, width=resolution)
            self._renderer.enable_depth_rendering()
        tilted = level and (self._pose.roll or self._pose.pitch)
        if tilted:
            self.data.mocap_quat[self._mocap] = self._pose.moved(roll=0.0, pitch=0.0).quaternion()
            mujoco.mj_forward(self.model, self.data)
        self._renderer.update_scene(self.data, camera=self._camera, scene_option=self._option)
        depth = self._renderer.render()
        camera_z = self.data.cam_xpos[self._camera, 2]
        if tilted:
            self.set_sensor_pose(self._pose)
        return np.maximum(camera_z - depth, 0.0).astype(np.float32)

    def close(self) -> None:
        """Free the renderer (the model and data go with the object)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
