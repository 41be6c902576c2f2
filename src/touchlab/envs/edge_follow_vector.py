"""``touchlab/EdgeFollow-v0`` as a ``gymnasium.vector.VectorEnv``: many tapping contacts stepped in one call.

A tap in the simulated rig is kinematic: the sensor goes straight down from above the target and back,
one frame per robot frame, so its poses follow from the target alone and no MuJoCo step is needed.
:class:`EdgeFollowVectorEnv` builds one :class:`~touchlab.envs.edge_follow.EdgeFollowEnv` (its rig, tap,
contour, limits and rewards; the env every member is), works out every member's tap poses, checks
them against the robot's limits, and renders all members' frames through one
:class:`~touchlab.sensor.tactip_batch.TactipBatch` (each member's sensor reset with its tap's seed,
as ``Tap.contact`` resets the single sensor). The frame each member observes is the tap's
peak (largest RMS change from its first frame), chosen as ``Tap.contact`` chooses it.

Autoreset is Gymnasium's default (``AutoresetMode.NEXT_STEP``, as ``SyncVectorEnv``): the step after a
member's episode ends resets it (its action ignored, reward 0). Member i equals an ``EdgeFollowEnv``
reset with the same seed and stepped with the same actions (tests/test_edge_follow_vector.py), its
images within the batched renderer's tolerance. Taps only (``motion=tap``), on ``robot=sim`` with a
``tactip_sim`` sensor on its raster path; other configurations are refused with the fix.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from touchlab.envs.edge_follow import MM, RESET_OPTIONS, EdgeFollowEnv, plan_in_sensor_frame
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.follow import ContourTracker, stop_reason
from touchlab.motion.frames import rms_change
from touchlab.motion.tap import Tap
from touchlab.perception.base import EdgeEstimate
from touchlab.policy.base import Action
from touchlab.pose import Pose, wrap_angle
from touchlab.robot.sim import SimRobot
from touchlab.sensor.tactip_batch import TactipBatch
from touchlab.sensor.tactip_sim import TactipSim

TAP_SEED_STRIDE = 1_000_003  # Tap.contact seeds contact k of a run with seed·stride + k
PARKED_HEIGHT = 0.05  # m above the top: where a member that makes no contact this step is read (no contact)


class _Member:
    """One member's episode: its generator, the contour point followed, the contact pose and image, the step."""

    def __init__(self) -> None:
        self.rng: np.random.Generator | None = None
        self.tracker: ContourTracker | None = None
        self.pose: Pose | None = None
        self.image: np.ndarray | None = None
        self.steps = 0
        self.seed = 0  # the run's tap seed, as Motion.begin keeps it


def member_seeds(seed: int | Sequence[int | None] | None, count: int) -> list[int | None]:
    """One seed per member from a vector reset's ``seed``: None for all, s, s+1, ... for an int s (as
    ``SyncVectorEnv``), or the given list, which must have one per member."""
    if seed is None:
        return [None] * count
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(count)]
    seeds = list(seed)
    if len(seeds) != count:
        raise TouchlabError(f"reset got {len(seeds)} seeds for num_envs={count}")
    return seeds


class EdgeFollowVectorEnv(VectorEnv):
    """``num_envs`` EdgeFollow episodes; ``overrides``, ``motion`` and ``observe_pose`` as ``EdgeFollowEnv``'s.

    ``gymnasium.make_vec("touchlab/EdgeFollow-v0", num_envs=N, overrides=[...])`` builds one (its
    ``vector_entry_point``; ``vectorization_mode="sync"`` gives Gymnasium's ``SyncVectorEnv`` instead).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, overrides: Sequence[str] = (), motion: str | None = None,
                 observe_pose: bool = False) -> None:
        if int(num_envs) < 1:
            raise TouchlabError(f"num_envs={num_envs!r}: a vector env needs at least one member")
        self.env = EdgeFollowEnv(overrides, motion=motion, observe_pose=observe_pose)
        rig = self.env.rig
        if not isinstance(self.env.motion, Tap):
            self.env.close()
            raise TouchlabError(f"the vector env taps (motion=tap); motion={self.env.motion.name} keeps contact between "
                                "steps: use gymnasium.vector.SyncVectorEnv/AsyncVectorEnv of EdgeFollowEnv instead")
        if not isinstance(rig.robot, SimRobot) or not isinstance(rig.sensor, TactipSim):
            self.env.close()
            raise TouchlabError(f"the vector env renders tactip_sim on robot=sim (got sensor={rig.sensor.name}, "
                                f"robot={rig.robot.name}); use gymnasium.vector.SyncVectorEnv of EdgeFollowEnv instead")
        self.num_envs = int(num_envs)
        self.batch = TactipBatch(rig.sensor, self.num_envs)
        self.single_observation_space = self.env.observation_space
        self.single_action_space = self.env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.members = [_Member() for _ in range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        tap, robot = self.env.motion, rig.robot
        self._down_steps = max(1, int(round(tap.duration / 2 * robot.frame_rate)))
        self._up_steps = max(1, int(round(tap.duration / 2 * robot.frame_rate)))

    # -- Gymnasium's vector API --------------------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset every member (``seed``: None, an int s giving s, s+1, ... as ``SyncVectorEnv``, or one per member)."""
        seeds = member_seeds(seed, self.num_envs)
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise TouchlabError(f"reset options {unknown}: not supported; the options are {', '.join(RESET_OPTIONS)}")
        targets = [self._first_target(i, seeds[i], options) for i in range(self.num_envs)]
        self._contacts(list(range(self.num_envs)), targets)
        self._autoreset[:] = False
        infos: dict[str, Any] = {}
        for i, member in enumerate(self.members):
            _, truth = member.tracker.update(member.pose)
            infos = self._add_info(infos, self._info(member, truth, False, ""), i)
        return self._observations(), infos

    def step(self, actions: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One contact for every member: the next tap of a running episode, or the first of a reset one."""
        actions = np.asarray(actions)
        env = self.env
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        outcomes: dict[int, tuple[float, bool, bool, dict[str, Any]]] = {}
        touching, targets, befores = [], [], {}
        for i, member in enumerate(self.members):
            if self._autoreset[i]:
                targets.append(self._first_target(i, None, {}))
                touching.append(i)
                continue
            a = np.clip(np.asarray(actions[i], dtype=np.float32).reshape(2), -1.0, 1.0).astype(float)
            move = Action(dr=a[0] * env.max_dr, dtheta=a[1] * env.max_dtheta, de=env.step_length)
            member.steps += 1
            befores[i] = member.tracker.progress
            target = plan_in_sensor_frame(member.pose, move)
            try:
                self._check(target)
            except SafetyLimitError as exc:
                reason = f"robot refused the move at step {member.steps}: {exc}"
                outcomes[i] = (-env.weights["lost"], True, False,
                               self._info(member, EdgeEstimate(math.nan, math.nan), False, reason))
                continue
            targets.append(target)
            touching.append(i)
        self._contacts(touching, targets)
        infos: dict[str, Any] = {}
        for i, member in enumerate(self.members):
            if self._autoreset[i]:
                _, truth = member.tracker.update(member.pose)
                info = self._info(member, truth, False, "")
            elif i in outcomes:
                rewards[i], terminated[i], truncated[i], info = outcomes[i]
            else:
                rewards[i], terminated[i], truncated[i], info = self._land(member, befores[i])
            infos = self._add_info(infos, info, i)
        self._autoreset = terminated | truncated
        return self._observations(), rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        """Close the rig of the env the members are copies of."""
        self.env.close()

    # -- one member's episode, as EdgeFollowEnv.reset and .step -------------------------------------------
    def _start(self, i: int, seed: int | None, options: dict[str, Any]) -> Pose:
        """Member ``i``'s new episode: its generator (reseeded when ``seed`` is given), start, tap seed; the first target."""
        member, env = self.members[i], self.env
        if seed is not None or member.rng is None:
            member.rng, _ = seeding.np_random(seed)
        rng, cfg = member.rng, env.cfg
        r_init = float(options.get("r_init_mm", cfg.r_init_mm)) * MM
        r_init += float(rng.uniform(-1.0, 1.0)) * float(cfg.r_init_jitter_mm) * MM
        index = int(env.contour.index_at(float(rng.uniform(0.0, env.contour.length)))) if (
            cfg.random_start and env.contour.closed) else 0
        member.seed = int(rng.integers(2**31 - 1))
        member.tracker = ContourTracker(env.contour, env.step_length)
        member.steps = 0
        return env.contour.edge_pose(index, r_init, 0.0)

    def _first_target(self, i: int, seed: int | None, options: dict[str, Any]) -> Pose:
        """:meth:`_start` member ``i``'s episode; its first contact's target, checked (a refused first contact
        raises ``SafetyLimitError``, as the single env's reset does)."""
        target = self._start(i, seed, options)
        self._check(target)
        return target

    def _land(self, member: _Member, before: float) -> tuple[float, bool, bool, dict[str, Any]]:
        """Reward, terminated, truncated and info of ``member``'s new contact (``before``: its progress before it)."""
        env, settings = self.env, self.env.settings
        index, truth = member.tracker.update(member.pose)
        outcome = stop_reason(env.contour, index, truth, member.tracker.progress, settings, member.steps)
        completed, reason = outcome if outcome is not None else (False, "")
        if outcome is not None and not completed:
            reward = -env.weights["lost"]
        else:
            reward = (env.weights["progress"] * (member.tracker.progress - before) / env.step_length
                      - env.weights["offset"] * abs(truth.r) / settings.max_offset
                      + (env.weights["completed"] if completed else 0.0))
        terminated = outcome is not None
        truncated = not terminated and member.steps >= settings.max_steps
        if truncated:
            reason = (f"step limit: max_steps={settings.max_steps} reached after "
                      f"{member.tracker.progress / MM:.0f} of {env.contour.length / MM:.0f} mm")
        return float(reward), terminated, truncated, self._info(member, truth, completed, reason)

    def _info(self, member: _Member, truth: EdgeEstimate, completed: bool, reason: str) -> dict[str, Any]:
        """The single env's ``info`` for ``member``."""
        contour = self.env.contour
        return {
            "step": member.steps,
            "true_r_mm": truth.r / MM,
            "true_theta_deg": math.degrees(truth.theta),
            "progress_mm": member.tracker.progress / MM,
            "contour_length_mm": contour.length / MM,
            "x_mm": member.pose.x / MM,
            "y_mm": member.pose.y / MM,
            "yaw_deg": math.degrees(wrap_angle(member.pose.yaw)),
            "is_success": completed,
            "reason": reason,
        }

    # -- the taps -------------------------------------------------------------------------------------------
    def _tap_poses(self, targets: list[Pose]) -> np.ndarray:
        """The poses ``[taps, frames, 6]`` at which ``Tap.run`` (stopping after the peak, as the env's tap does)
        reads the sensor for taps at ``targets``: the start above each, each frame down, and the first frame
        up (with ``early_stop`` off, every frame up); the same arithmetic as ``Pose.interpolate``."""
        tap, robot = self.env.motion, self.env.rig.robot
        top = np.array([target.as_array() for target in targets])
        top[:, 2] = robot.surface_z + tap.start_above
        bottom = top.copy()
        bottom[:, 2] = top[:, 2] - tap.depth
        down = np.arange(1, self._down_steps + 1)[None, :, None] / self._down_steps
        frames_down = top[:, None] + down * (bottom - top)[:, None]
        lowest = frames_down[:, -1]
        up = np.arange(1, (1 if tap.early_stop else self._up_steps) + 1)[None, :, None] / self._up_steps
        frames_up = lowest[:, None] + up * (top - lowest)[:, None]
        return np.concatenate([top[:, None], frames_down, frames_up], axis=1)

    def _check(self, target: Pose) -> None:
        """Raise ``SafetyLimitError`` as the robot would refuse the tap at ``target`` (its bottom, then its start)."""
        tap, robot = self.env.motion, self.env.rig.robot
        top = target.moved(z=robot.surface_z + tap.start_above)
        robot.check(top.moved(z=top.z - tap.depth))
        robot.check(top)

    def _contacts(self, members: list[int], targets: list[Pose]) -> None:
        """Tap ``members`` at ``targets`` together; each gets the peak frame and its pose (others are not touched)."""
        if not members:
            return
        taps = self._tap_poses(targets)
        poses = np.empty((self.num_envs, taps.shape[1], 6))
        parked = np.zeros(6)
        parked[2] = self.env.rig.robot.surface_z + PARKED_HEIGHT
        poses[:] = parked
        poses[members] = taps
        self.batch.reset([self.members[i].seed * TAP_SEED_STRIDE + self.members[i].steps for i in members], members)
        first = self.batch.read(poses[:, 0])
        best = np.zeros(len(members))
        peak_image = first[members].copy()
        peak = np.zeros(len(members), dtype=int)
        for k in range(1, poses.shape[1]):
            frames = self.batch.read(poses[:, k])
            for j, i in enumerate(members):
                change = rms_change(frames[i], first[i])
                if change > best[j]:
                    best[j], peak[j] = change, k
                    peak_image[j] = frames[i]
        for j, i in enumerate(members):
            member = self.members[i]
            member.pose = Pose.from_array(taps[j, peak[j]])
            member.image = peak_image[j][..., None]

    def _observations(self) -> Any:
        """Every member's observation batched: images ``[N, H, W, C]`` (with ``observe_pose`` a Dict with the poses)."""
        images = np.stack([member.image for member in self.members])
        if not self.env.observe_pose:
            return images
        pose = np.array([[m.pose.x, m.pose.y, math.cos(m.pose.yaw), math.sin(m.pose.yaw)] for m in self.members],
                        dtype=np.float32)
        return {"image": images, "pose": pose}
