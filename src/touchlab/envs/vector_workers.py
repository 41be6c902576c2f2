"""The vector EdgeFollow env over several processes: each worker steps its share of the members in one batch.

One :class:`~touchlab.envs.edge_follow_vector.EdgeFollowVectorEnv` uses one core. :class:`EdgeFollowVectorWorkers`
splits ``num_envs`` members over ``workers`` processes (members 0..n₀−1 in the first, and so on), sends
each its actions, and joins their observations, rewards, ends and infos in member order, so it is the
same vector env as one ``EdgeFollowVectorEnv`` of all the members (seeds included: ``reset(seed=s)``
gives member i the seed s + i wherever it runs).
"""
from __future__ import annotations

import multiprocessing as mp
import traceback
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from touchlab.envs.edge_follow_vector import member_seeds
from touchlab.errors import TouchlabError


def _serve(pipe: Any, members: int, kwargs: dict[str, Any]) -> None:
    """A worker: build its vector env, then answer ``reset``/``step``/``close`` until closed."""
    from touchlab.envs.edge_follow_vector import EdgeFollowVectorEnv

    env = None
    try:
        env = EdgeFollowVectorEnv(members, **kwargs)
        pipe.send(("ok", (env.single_observation_space, env.single_action_space)))
        while True:
            command, payload = pipe.recv()
            if command == "close":
                break
            if command == "reset":
                seeds, options = payload
                pipe.send(("ok", env.reset(seed=seeds, options=options)))
            else:
                pipe.send(("ok", env.step(payload)))
    except (KeyboardInterrupt, EOFError):
        pass
    except Exception as exc:  # noqa: BLE001 - handed to the parent, which raises it
        pipe.send(("error", (exc, traceback.format_exc())))
    finally:
        if env is not None:
            env.close()
        pipe.close()


def _join(parts: list[Any]) -> Any:
    """Members' arrays (or dicts of them) from each worker, concatenated in member order."""
    if isinstance(parts[0], dict):
        return {key: _join([part[key] for part in parts]) for key in parts[0]}
    return np.concatenate(parts)


class EdgeFollowVectorWorkers(VectorEnv):
    """``num_envs`` EdgeFollow members over ``workers`` processes; other keywords as ``EdgeFollowVectorEnv``'s."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, workers: int = 2, overrides: Sequence[str] = (), motion: str | None = None,
                 observe_pose: bool = False, context: str | None = None) -> None:
        if not 1 <= int(workers) <= int(num_envs):
            raise TouchlabError(f"workers={workers!r} must be between 1 and num_envs={num_envs}")
        self.num_envs = int(num_envs)
        counts = [len(part) for part in np.array_split(np.arange(self.num_envs), int(workers))]
        self._starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).tolist()
        kwargs = {"overrides": list(overrides), "motion": motion, "observe_pose": observe_pose}
        ctx = mp.get_context(context)
        self._pipes, self._processes = [], []
        for count in counts:
            parent, child = ctx.Pipe()
            process = ctx.Process(target=_serve, args=(child, count, kwargs), daemon=True)
            process.start()
            child.close()
            self._pipes.append(parent)
            self._processes.append(process)
        self._counts = counts
        spaces = self._gather()
        self.single_observation_space, self.single_action_space = spaces[0]
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None

    def _gather(self) -> list[Any]:
        """Every worker's answer, raising the first worker's error (closing them all) if one failed."""
        answers = [pipe.recv() for pipe in self._pipes]
        for status, payload in answers:
            if status == "error":
                exc, trace = payload
                self.close()
                raise TouchlabError(f"a vector env worker failed: {exc}\n{trace}") from exc
        return [payload for _, payload in answers]

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset every member; ``seed`` as ``EdgeFollowVectorEnv.reset`` (member i gets s + i for an int s)."""
        seeds = member_seeds(seed, self.num_envs)
        for pipe, start, count in zip(self._pipes, self._starts, self._counts):
            pipe.send(("reset", (seeds[start:start + count], options)))
        answers = self._gather()
        return _join([a[0] for a in answers]), _join([a[1] for a in answers])

    def step(self, actions: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Every worker steps its members with its share of ``actions``; results joined in member order."""
        actions = np.asarray(actions)
        for pipe, start, count in zip(self._pipes, self._starts, self._counts):
            pipe.send(("step", actions[start:start + count]))
        answers = self._gather()
        return tuple(_join([a[k] for a in answers]) for k in range(5))

    def close_extras(self, **kwargs: Any) -> None:
        """Ask every worker to close its env, and wait for it."""
        for pipe in self._pipes:
            try:
                pipe.send(("close", None))
            except (BrokenPipeError, OSError):
                pass
        for process in self._processes:
            process.join(timeout=10)
            if process.is_alive():
                process.terminate()
