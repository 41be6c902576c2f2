"""The skin terms of ``tactip_sim`` a real tip is calibrated in (issue 28): a tilted press sliding across the
contact (``shear_frame=sensor``), the shear dragging the skin around the contact (``shear_spread_mm``), the gel
pressed out on one side moving the whole skin (``gel_flow``), the share of a press the skin takes up
(``skin_give``) and a rig's depth zero off the first touch (``depth_offset_mm``). Each is off by default,
leaving the model as it was."""
from __future__ import annotations

import numpy as np
import pytest

from touchlab.errors import TouchlabError
from touchlab.object.disk import Disk
from touchlab.pose import Pose
from touchlab.sensor.tactip_batch import TactipBatch
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3


def centre_pose(disk: Disk, depth: float, roll: float = 0.0) -> Pose:
    """The pad over the disk's centre, its tip ``depth`` below the top, rolled by ``roll`` (rad)."""
    return Pose(0.0, 0.0, disk.surface_z() - depth, roll=roll)


def tap(sensor: TactipSim, world: World, disk: Disk, depth: float, roll: float = 0.0) -> None:
    """A vertical tap from just above the top down to ``depth`` in 0.25 mm steps."""
    sensor.reset()
    for step in np.arange(-0.5, depth / MM + 1e-9, 0.25):
        world.set_sensor_pose(centre_pose(disk, step * MM, roll))
        sensor.read()


def test_a_tilted_vertical_press_slides_across_the_contact_only_in_the_sensor_frame(world: World, disk: Disk) -> None:
    roll = np.radians(15.0)
    yaw_frame = TactipSim(world, noise_std=0.0, shear_max_mm=0.5, shear_length_mm=1.0)
    tap(yaw_frame, world, disk, 3 * MM, roll)
    assert np.abs(yaw_frame.shear).max() == 0.0  # across the table the press does not move
    sensor_frame = TactipSim(world, noise_std=0.0, shear_max_mm=0.5, shear_length_mm=1.0, shear_frame="sensor")
    tap(sensor_frame, world, disk, 3 * MM, roll)
    sheared = np.abs(sensor_frame.shear).max(axis=1) > 0
    assert sheared.any()
    # pressing down, a pad rolled about x moves towards its own −y (sin(roll) per unit of travel): the stuck
    # contact lags towards +y, by at most shear_max
    y_shear = sensor_frame.shear[sheared, 1]
    assert np.all(y_shear > 0) and y_shear.max() <= 0.5 * MM + 1e-12
    assert np.abs(sensor_frame.shear[sheared, 0]).max() < 1e-3 * y_shear.max()
    level = TactipSim(world, noise_std=0.0, shear_max_mm=0.5, shear_length_mm=1.0, shear_frame="sensor")
    tap(level, world, disk, 3 * MM)
    assert np.abs(level.shear).max() == 0.0  # a level press moves along the axis only


def test_the_spread_carries_the_contact_shear_to_the_skin_around_it(world: World, disk: Disk) -> None:
    def slid(spread_mm: float) -> TactipSim:
        sensor = TactipSim(world, noise_std=0.0, shear_max_mm=0.5, shear_length_mm=1.0, shear_spread_mm=spread_mm)
        tap(sensor, world, disk, 1.5 * MM)
        for x in np.linspace(0, 3, 13) * MM:
            world.set_sensor_pose(Pose(x, 0.0, disk.surface_z() - 1.5 * MM))
            sensor.read()
        return sensor

    own, spread = slid(0.0), slid(8.0)
    np.testing.assert_allclose(own.shear, spread.shear)  # the contact's own shear is the same
    free = np.abs(own.shear).max(axis=1) == 0
    assert free.sum() > 20
    moved_own = own.last_pins - own.reference_pins
    moved_spread = spread.last_pins - spread.reference_pins
    # pins off the contact move only with the spread, and against the slide (image −x for a +x slide)
    assert np.abs(moved_own[free, 0]).mean() < 0.05 * np.abs(moved_spread[free, 0]).mean()
    assert moved_spread[free, 0].mean() < -0.05
    # the weights are a mean: every row sums to one
    np.testing.assert_allclose(spread.shear_spreader.sum(axis=1), 1.0)


def test_gel_flow_moves_the_whole_skin_away_from_the_pressed_side(world: World, disk: Disk) -> None:
    roll = np.radians(10.0)
    still = TactipSim(world, noise_std=0.0, press_shear_mm=0.0)
    flowing = TactipSim(world, noise_std=0.0, press_shear_mm=0.0, gel_flow=2.0)
    for sensor in (still, flowing):
        tap(sensor, world, disk, 3 * MM, roll)
    # rolled about x, the pad's lower side is its −y: the gel flows towards +y (image up, rows decreasing)
    shift = flowing.gel_shift
    assert shift[1] > 0 and abs(shift[0]) < 0.05 * shift[1]
    assert 0.1 * MM < shift[1] < 0.3 * MM  # about 0.08 mm per unit of gel_flow at 3 mm and 10°, within a factor
    np.testing.assert_allclose(flowing.pin_tips(np.zeros(3 * len(flowing.lattice)))[:, :2]
                               - still.pin_tips(np.zeros(3 * len(still.lattice)))[:, :2],
                               np.broadcast_to(shift, (len(still.lattice), 2)), atol=1e-12)
    level = TactipSim(world, noise_std=0.0, gel_flow=2.0)
    tap(level, world, disk, 3 * MM)
    assert np.abs(level.gel_shift).max() < 1e-3 * shift[1]  # a press centred on the pad: no flow


def test_the_batched_renderer_refuses_the_drag_terms_it_does_not_model(world: World) -> None:
    for keys in ({"shear_frame": "sensor"}, {"shear_spread_mm": 5.0}, {"gel_flow": 1.0}, {"depth_offset_mm": 0.5}):
        with pytest.raises(TouchlabError, match="read the sensors one by one"):
            TactipBatch(TactipSim(world, **keys), 2)


def test_skin_give_takes_up_its_share_of_the_press(world: World, disk: Disk) -> None:
    pose = centre_pose(disk, 2 * MM)
    rigid, giving = TactipSim(world, noise_std=0.0), TactipSim(world, noise_std=0.0, skin_give=0.25)
    full = rigid.indentation(pose)
    assert full.max() == pytest.approx(2 * MM, rel=0.02)
    np.testing.assert_allclose(giving.indentation(pose), 0.75 * full, rtol=1e-6)


@pytest.mark.parametrize("roll_deg", [0.0, 12.0])
def test_a_depth_offset_presses_as_the_pose_that_much_higher_up_the_axis(world: World, disk: Disk,
                                                                         roll_deg: float) -> None:
    roll = np.radians(roll_deg)
    plain, offset = TactipSim(world, noise_std=0.0), TactipSim(world, noise_std=0.0, depth_offset_mm=0.8)
    deep = centre_pose(disk, 3 * MM, roll)
    up = -0.8 * MM * np.sin(roll), 0.8 * MM * np.cos(roll)  # the axis of a pad rolled about x: (0, −sin, cos)
    shallower = deep.moved(y=deep.y + up[0], z=deep.z + up[1])
    np.testing.assert_allclose(offset.indentation(deep), plain.indentation(shallower), atol=1e-9)
    assert offset.indentation(deep).max() < plain.indentation(deep).max() - 0.7 * MM


@pytest.mark.parametrize("key,value,allowed", [("shear_frame", "tool", "yaw, sensor"),
                                               ("shear_spread_mm", -1.0, "[0"), ("gel_flow", 1e3, "100]"),
                                               ("skin_give", 1.0, "0.95]"), ("depth_offset_mm", 9.0, "5.0]")])
def test_bad_drag_keys_are_refused_naming_the_key(world: World, key: str, value: object, allowed: str) -> None:
    with pytest.raises(TouchlabError, match=key) as error:
        TactipSim(world, **{key: value})
    assert allowed in str(error.value)
