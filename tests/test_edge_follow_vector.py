"""The vector EdgeFollow env equals N single envs (Gymnasium's SyncVectorEnv) stepped with the same seeds and actions."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import touchlab.envs  # noqa: F401 - registers the ids
from touchlab.envs.edge_follow import EdgeFollowEnv
from touchlab.envs.edge_follow_vector import EdgeFollowVectorEnv
from touchlab.envs.vector_workers import EdgeFollowVectorWorkers
from touchlab.errors import TouchlabError

# Short episodes that start at random points and offsets, so members truncate, get lost and autoreset in the run.
OVERRIDES = ["max_steps=5", "random_start=true", "r_init_jitter_mm=3"]
MEMBERS = 3
MAX_PIXEL_DIFF = 3  # the batched renderer's tolerance (tests/test_tactip_batch.py)


def actions(steps: int) -> np.ndarray:
    """``[steps, MEMBERS, 2]``: random moves, and member 2 pushed off the edge until the env calls it lost."""
    chosen = np.random.default_rng(5).uniform(-0.6, 0.6, (steps, MEMBERS, 2)).astype(np.float32)
    chosen[:4, 2] = [1.0, 0.0]
    return chosen


def test_vector_env_equals_single_envs_with_the_same_seeds_and_actions() -> None:
    vector = EdgeFollowVectorEnv(MEMBERS, OVERRIDES)
    sync = gym.vector.SyncVectorEnv([lambda: EdgeFollowEnv(OVERRIDES) for _ in range(MEMBERS)])
    seeds = [4, 17, 29]
    compare(vector.reset(seed=seeds), sync.reset(seed=seeds))
    ends = 0
    for action in actions(9):
        got, want = vector.step(action), sync.step(action)
        compare(got, want)
        ends += int(np.sum(want[2] | want[3]))
    assert ends >= 3 and want[4]["reason"].tolist()  # episodes ended (lost and truncated) and members were reset
    vector.close()
    sync.close()


def compare(got: tuple, want: tuple) -> None:
    """``reset``'s (obs, info) or ``step``'s five results: observations within the renderer's tolerance;
    rewards, ends and every info entry equal."""
    (obs, info), (want_obs, want_info) = (got[0], got[-1]), (want[0], want[-1])
    diff = np.abs(obs.astype(int) - want_obs)
    assert obs.shape == want_obs.shape and obs.dtype == np.uint8
    assert diff.mean() < 0.05 and diff.max() <= MAX_PIXEL_DIFF
    if len(got) == 5:
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(got[2], want[2])
        np.testing.assert_array_equal(got[3], want[3])
    assert sorted(info) == sorted(want_info)
    for key, value in want_info.items():
        if value.dtype.kind == "f":
            np.testing.assert_allclose(info[key], value, rtol=0, atol=1e-9, err_msg=key)
        else:
            np.testing.assert_array_equal(info[key], value, err_msg=key)


def test_vector_env_api_and_the_env_checker_on_its_member_env() -> None:
    vector = gym.make_vec("touchlab/EdgeFollow-v0", num_envs=2, overrides=["max_steps=3"], observe_pose=True)
    assert isinstance(vector, EdgeFollowVectorEnv)
    check_env(vector.env, skip_render_check=True)  # the env every member is (Gymnasium has no vector checker)
    assert vector.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = vector.reset(seed=0)
    assert obs in vector.observation_space and info["_step"].all()
    assert vector.single_observation_space == vector.env.observation_space
    assert vector.action_space.shape == (2, 2)
    for _ in range(3):
        obs, reward, terminated, truncated, info = vector.step(vector.action_space.sample())
        assert obs in vector.observation_space and reward.shape == (2,) and reward.dtype == np.float64
    assert truncated.all() or terminated.any()
    obs, reward, terminated, truncated, info = vector.step(np.zeros((2, 2), dtype=np.float32))
    assert info["step"].tolist() == [0, 0] and reward.tolist() == [0.0, 0.0]  # the autoreset step
    vector.close()


def test_vector_env_refuses_what_it_cannot_batch() -> None:
    with pytest.raises(TouchlabError, match="motion=tap"):
        EdgeFollowVectorEnv(2, motion="slide")
    with pytest.raises(TouchlabError, match="height_source=raster"):
        EdgeFollowVectorEnv(2, ["sensor.height_source=depth_camera"])


def test_workers_give_the_vector_env_of_all_members() -> None:
    """Members split over two processes: the same observations, rewards, ends and infos as one process."""
    one = EdgeFollowVectorEnv(MEMBERS, OVERRIDES)
    split = EdgeFollowVectorWorkers(MEMBERS, workers=2, overrides=OVERRIDES)
    assert split.observation_space == one.observation_space and split.action_space == one.action_space
    got, want = split.reset(seed=7), one.reset(seed=7)
    np.testing.assert_array_equal(got[0], want[0])
    for action in actions(6):
        got, want = split.step(action), one.step(action)
        for part, expected in zip(got[:4], want[:4]):
            np.testing.assert_array_equal(part, expected)
        assert sorted(got[4]) == sorted(want[4])
        for key, value in want[4].items():
            np.testing.assert_array_equal(got[4][key], value, err_msg=key)
    split.close()
    one.close()
