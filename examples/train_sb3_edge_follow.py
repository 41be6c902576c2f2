"""Train a Stable-Baselines3 PPO agent on ``touchlab/EdgeFollow-v0`` and log its reward curve to MLflow.

The agent sees the tactile image of each contact (``CnnPolicy``; with ``--observe-pose`` also the
sensor pose, ``MultiInputPolicy``) and chooses the radial and angular correction of the next one.
Every finished training episode is an MLflow metric (``episode_reward``, ``episode_length``,
``episode_progress_mm``, ``episode_completed``, indexed by episode); at the end the reward curve
(``reward_curve.png``, with the reward of the paper's servo on the true edge pose for scale), the
trained model (``model.zip``) and one deterministic evaluation episode (``eval_*`` metrics) are
logged too. The run goes to the ``rl`` experiment of the store in ``conf/base.yaml``
(``tracking.uri``), its files to ``outputs/rl/<time>/``.

Needs the ``rl`` extra (``pip install -e '.[rl]'``: stable-baselines3). For example:

    python examples/train_sb3_edge_follow.py --steps 2000 --threads 1
    python examples/train_sb3_edge_follow.py --steps 200000 --n-envs 2 --override motion=slide \\
        --override r_init_jitter_mm=3 --override random_start=true --observe-pose
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tqdm import tqdm

import touchlab.envs  # noqa: F401 - registers the ids
from touchlab.envs import env_config
from touchlab.envs.agents import OracleServoAgent
from touchlab.files import atomic_open
from touchlab.tracking import log_figure, step_dir, tracked_run

try:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
except ImportError as exc:  # the optional extra
    raise SystemExit(f"this example needs Stable-Baselines3: pip install -e '.[rl]' ({exc})") from None

ENV_ID = "touchlab/EdgeFollow-v0"


class EpisodeLogger(BaseCallback):
    """Logs every finished episode (from SB3's Monitor ``info["episode"]``) to MLflow and shows a progress bar."""

    def __init__(self, total_steps: int, tracked: bool) -> None:
        super().__init__()
        self.tracked = tracked
        self.episodes: list[dict[str, float]] = []
        self.bar = tqdm(total=total_steps, desc="PPO steps", unit="step", mininterval=1.0)

    def _on_step(self) -> bool:
        import mlflow

        self.bar.update(self.training_env.num_envs)
        for info in self.locals["infos"]:
            if "episode" not in info:
                continue
            row = {"episode_reward": float(info["episode"]["r"]), "episode_length": float(info["episode"]["l"]),
                   "episode_progress_mm": float(info["progress_mm"]), "episode_completed": float(info["is_success"])}
            if self.tracked:
                mlflow.log_metrics(row, step=len(self.episodes))
            self.episodes.append(row)
            self.bar.set_postfix(episodes=len(self.episodes), reward=f"{row['episode_reward']:.1f}")
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


def run_episode(env: gym.Env, act: Any, seed: int) -> dict[str, float]:
    """One episode with ``act(observation) -> action``: its total reward, length, progress and completion."""
    obs, info = env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total, steps, done = total + reward, steps + 1, terminated or truncated
    return {"reward": total, "length": float(steps), "progress_mm": info["progress_mm"],
            "completed": float(info["is_success"])}


def reward_figure(episodes: list[dict[str, float]], servo_reward: float, title: str) -> Any:
    """Episode reward against training episode, a moving average and the oracle servo's reward."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rewards = np.array([e["episode_reward"] for e in episodes])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(rewards, ".", alpha=0.5, label="episode")
    if len(rewards) >= 5:
        window = max(5, len(rewards) // 20)
        ax.plot(np.arange(window - 1, len(rewards)), np.convolve(rewards, np.ones(window) / window, "valid"),
                label=f"mean of {window}")
    ax.axhline(servo_reward, color="k", ls="--", lw=1, label="servo on the true pose")
    ax.set(xlabel="training episode", ylabel="episode reward", title=title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="PPO environment steps in total")
    parser.add_argument("--n-envs", type=int, default=1, help="environments stepped together (SB3 DummyVecEnv)")
    parser.add_argument("--n-steps", type=int, default=256, help="PPO rollout length per env before each update")
    parser.add_argument("--features-dim", type=int, default=64, help="CNN features (SB3's default 512 makes "
                        "a 128x128 image's model.zip ~57 MB; 64: ~7 MB)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--observe-pose", action="store_true", help="Dict observation: image + sensor pose")
    parser.add_argument("--override", action="append", default=[], help="a conf/env.yaml override, repeatable "
                        "(object=brick, motion=slide, sensor=tactip_flex, tracking.uri=...)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = env_config(args.override)
    out = Path(cfg.paths.outputs) / "rl" / time.strftime("%Y-%m-%d_%H-%M-%S")
    policy = "MultiInputPolicy" if args.observe_pose else "CnnPolicy"
    label = f"ppo-{cfg.object.name}-{cfg.motion.name}"
    make_env = lambda: gym.make(ENV_ID, overrides=args.override, observe_pose=args.observe_pose)  # noqa: E731
    with step_dir(out), tracked_run(cfg, "rl", run_name=label) as run:
        import mlflow

        def log_metrics(metrics: dict[str, float]) -> None:
            if run is not None:
                mlflow.log_metrics(metrics)

        if run is not None:
            mlflow.log_params({"algo": "PPO", "algo.policy": policy, "algo.total_steps": args.steps,
                               "algo.n_envs": args.n_envs, "algo.n_steps": args.n_steps, "algo.seed": args.seed,
                               "algo.features_dim": args.features_dim})
        baseline_env = make_env()
        servo = run_episode(baseline_env, OracleServoAgent(baseline_env), seed=args.seed)
        log_metrics({f"servo_oracle_{k}": v for k, v in servo.items()})

        vec = make_vec_env(make_env, n_envs=args.n_envs, seed=args.seed)
        features = {("cnn_output_dim" if args.observe_pose else "features_dim"): args.features_dim}
        model = PPO(policy, vec, n_steps=args.n_steps, batch_size=64, seed=args.seed, device="cpu", verbose=0,
                    policy_kwargs={"features_extractor_kwargs": features})
        rollout = args.n_steps * args.n_envs  # PPO collects whole rollouts: the steps rounded up to one
        logger = EpisodeLogger(-(-args.steps // rollout) * rollout, tracked=run is not None)
        model.learn(total_timesteps=args.steps, callback=logger)
        vec.close()

        with atomic_open(out / "model.zip", "wb") as fh:
            model.save(fh)
        if run is not None:
            mlflow.log_artifact(str(out / "model.zip"))
        evaluation = run_episode(baseline_env, lambda obs: model.predict(obs, deterministic=True)[0], seed=args.seed)
        log_metrics({f"eval_{k}": v for k, v in evaluation.items()})
        baseline_env.close()
        fig = reward_figure(logger.episodes, servo["reward"], f"{label}: {args.steps} steps")
        log_figure(fig, "reward_curve.png", local_dir=out)
    print(f"[touchlab rl] {label}: {args.steps} steps, {len(logger.episodes)} training episodes; deterministic "
          f"episode reward {evaluation['reward']:.1f} ({'completed' if evaluation['completed'] else 'not completed'}, "
          f"{evaluation['progress_mm']:.0f} mm along the contour); the servo on the true pose: {servo['reward']:.1f} "
          f"({servo['progress_mm']:.0f} mm)")
    print(f"[touchlab rl] reward_curve.png, model.zip in {out}" + (f"; MLflow run {run.info.run_id}" if run else ""))


if __name__ == "__main__":
    main()
