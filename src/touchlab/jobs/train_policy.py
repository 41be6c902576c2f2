"""``touchlab train-policy``: PPO (Stable-Baselines3) learns ``policy=learned`` on randomised edge following.

Trains on :class:`~touchlab.envs.randomised.RandomisedEdgeFollowEnv` (the config's objects and motions,
random starts, start offsets and contact depths, the perceived (r, θ) with a CNN's noise, the env's reward
less ``reward_angle`` × |θ|), then copies PPO's actor into a :class:`~touchlab.policy.learned.PolicyNetwork`
and writes it as a plain ``policy.pt`` (:func:`~touchlab.policy.learned.save_policy`). MLflow gets every training episode
(``episode_*`` metrics indexed by episode), the reward curve, the deterministic evaluation episodes
beside a random policy's on the same seeds (``eval_*``, ``random_*``, ``eval_episodes.csv``) and the model.
"""
from __future__ import annotations

import csv
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from touchlab.envs.randomised import RandomisedEdgeFollowEnv
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open
from touchlab.policy.learned import PolicyNetwork, save_policy
from touchlab.schema import check_config
from touchlab.tracking import log_figure, run_dir, tracked_run

EVAL_SEED_OFFSET = 1_000_003  # evaluation episodes draw from seeds no training episode used
EPISODE_KEYS = ("reward", "length", "progress_mm", "completed")


def run(cfg: DictConfig) -> dict[str, float]:
    check_config("train-policy", cfg)
    import torch

    try:
        from stable_baselines3 import PPO
    except ImportError as exc:
        raise TouchlabError(f"train-policy needs Stable-Baselines3: pip install -e '.[rl]' ({exc})") from None
    torch.set_num_threads(int(cfg.threads))
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    env = training_env(cfg)
    began = time.perf_counter()
    try:
        with tracked_run(cfg, "train-policy", run_name=f"train-policy-{len(env.envs)}envs") as mlrun:
            model = PPO("MlpPolicy", _monitored(env), n_steps=int(cfg.n_steps), batch_size=int(cfg.batch_size),
                        n_epochs=int(cfg.n_epochs), learning_rate=float(cfg.lr), gamma=float(cfg.gamma),
                        gae_lambda=float(cfg.gae_lambda), ent_coef=float(cfg.ent_coef), seed=int(cfg.seed),
                        device="cpu", verbose=0,
                        policy_kwargs={"net_arch": {"pi": list(cfg.hidden), "vf": list(cfg.hidden)},
                                       "activation_fn": torch.nn.Tanh, "log_std_init": float(cfg.log_std_init)})
            limit_s = None if cfg.time_limit_min is None else float(cfg.time_limit_min) * 60
            logger = _episode_logger(int(cfg.steps), tracked=mlrun is not None, limit_s=limit_s)
            model.learn(total_timesteps=int(cfg.steps), callback=logger)
            train_s = time.perf_counter() - began
            network = actor_network(model, list(cfg.hidden))
            path = save_policy(out / "policy.pt", network, *env.scale,
                               info={"steps": int(model.num_timesteps), "train_s": train_s,
                                     "objects": ",".join(str(o) for o in cfg.objects),
                                     "motions": ",".join(str(m) for m in cfg.motions), "seed": int(cfg.seed)})
            trained = evaluate(env, lambda obs: network.act(obs), int(cfg.eval_episodes), int(cfg.seed))
            rng = np.random.default_rng(int(cfg.seed))
            randomly = evaluate(env, lambda obs: rng.uniform(-1.0, 1.0, 2).astype(np.float32),
                                int(cfg.eval_episodes), int(cfg.seed))
            metrics = {"train_steps": float(model.num_timesteps), "train_s": train_s,
                       "train_episodes": float(len(logger.episodes)),
                       **summary("eval", trained), **summary("random", randomly)}
            write_episodes(out / "eval_episodes.csv", trained, randomly)
            fig = reward_figure(logger.episodes, metrics["eval_reward_mean"], metrics["random_reward_mean"],
                                f"train-policy: {model.num_timesteps} steps in {train_s / 60:.1f} min")
            log_figure(fig, "reward_curve.png", local_dir=out)
            if mlrun is not None:
                import mlflow

                mlflow.log_metrics(metrics)
                _log_episode_metrics("eval", trained)
                mlflow.log_artifact(str(path))
                mlflow.log_artifact(str(out / "eval_episodes.csv"))
    finally:
        env.close()
    print(f"[touchlab train-policy] PPO {int(metrics['train_steps'])} steps, {len(logger.episodes)} episodes in "
          f"{train_s / 60:.1f} min; evaluation ({len(trained)} episodes): mean reward {metrics['eval_reward_mean']:.1f}, "
          f"{metrics['eval_completed_mean']:.0%} completed (a random policy: {metrics['random_reward_mean']:.1f}, "
          f"{metrics['random_completed_mean']:.0%})")
    run_note = f"; MLflow run {mlrun.info.run_id} (runs:/{mlrun.info.run_id}/policy.pt)" if mlrun is not None else ""
    print(f"[touchlab train-policy] policy.pt, reward_curve.png, eval_episodes.csv in {out}{run_note}")
    print(f"[touchlab train-policy] follow with it: touchlab follow policy=learned policy.model_path={path} "
          "perception=oracle")
    return metrics


def training_env(cfg: DictConfig) -> RandomisedEdgeFollowEnv:
    """The randomised env of the config: every object × motion, random starts, the start offset and depth draws."""
    overrides = ["random_start=true", f"r_init_jitter_mm={float(cfg.r_init_jitter_mm)}",
                 f"max_steps={int(cfg.max_steps)}", *[str(o) for o in cfg.env]]
    with _outside_hydra_app():
        return RandomisedEdgeFollowEnv(list(cfg.objects), list(cfg.motions), overrides, list(cfg.depth_offset_mm),
                                       float(cfg.noise_r_mm), float(cfg.noise_theta_deg), float(cfg.reward_angle))


@contextmanager
def _outside_hydra_app() -> Iterator[None]:
    """Hydra's global state set aside inside the block, so ``conf/env.yaml`` composes (the env's
    :func:`~touchlab.envs.env_config`) as it does outside an app; the running app's is restored after."""
    from hydra.core.global_hydra import GlobalHydra

    state = GlobalHydra.instance()
    saved = state.hydra
    state.clear()
    try:
        yield
    finally:
        state.clear()
        state.hydra = saved


def actor_network(model: Any, hidden: list[int]) -> PolicyNetwork:
    """PPO's deterministic actor (its policy MLP and action head) as a :class:`PolicyNetwork` with the same weights."""
    import torch

    network = PolicyNetwork(hidden)
    source = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    source.append(model.policy.action_net)
    target = [m for m in network.layers if isinstance(m, torch.nn.Linear)]
    for src, dst in zip(source, target, strict=True):
        dst.load_state_dict(src.state_dict())
    network.eval()
    return network


def evaluate(env: RandomisedEdgeFollowEnv, act: Callable[[np.ndarray], np.ndarray], episodes: int,
             seed: int) -> list[dict[str, Any]]:
    """``episodes`` episodes with ``act(observation) -> action`` on evaluation seeds (the same for every ``act``)."""
    rows = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + EVAL_SEED_OFFSET + k)
        total, steps, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total, steps, done = total + reward, steps + 1, terminated or truncated
        rows.append({"episode": k, "object": info["object"], "motion": info["motion"],
                     "depth_offset_mm": info["depth_offset_mm"], "reward": total, "length": float(steps),
                     "progress_mm": info["progress_mm"], "completed": float(info["is_success"]),
                     "reason": info["reason"]})
    return rows


def summary(prefix: str, rows: list[dict[str, Any]]) -> dict[str, float]:
    """The mean of each episode figure: ``<prefix>_reward_mean``, ``_length_mean``, ``_progress_mm_mean``,
    ``_completed_mean`` (the completed fraction)."""
    return {f"{prefix}_{key}_mean": float(np.mean([row[key] for row in rows])) for key in EPISODE_KEYS}


def write_episodes(path: Path, trained: list[dict[str, Any]], randomly: list[dict[str, Any]]) -> None:
    """Both policies' evaluation episodes, one row each, as CSV."""
    columns = ["policy", *trained[0].keys()]
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for policy, rows in (("learned", trained), ("random", randomly)):
            writer.writerows({"policy": policy, **row} for row in rows)


def reward_figure(episodes: list[dict[str, float]], eval_reward: float, random_reward: float, title: str) -> Any:
    """Training episode reward against episode, its moving mean, and the evaluation's and a random policy's means."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rewards = np.array([e["episode_reward"] for e in episodes])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(rewards, ".", alpha=0.3, ms=2, label="training episode")
    if len(rewards) >= 5:
        window = max(5, len(rewards) // 20)
        ax.plot(np.arange(window - 1, len(rewards)), np.convolve(rewards, np.ones(window) / window, "valid"),
                label=f"mean of {window}")
    ax.axhline(eval_reward, color="k", ls="--", lw=1, label="evaluation (deterministic)")
    ax.axhline(random_reward, color="r", ls=":", lw=1, label="random policy")
    ax.set(xlabel="training episode", ylabel="episode reward", title=title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _monitored(env: RandomisedEdgeFollowEnv) -> Any:
    """``env`` in SB3's Monitor (the ``info["episode"]`` the logger reads) and a one-env DummyVecEnv."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: Monitor(env)])


def _episode_logger(total_steps: int, tracked: bool, limit_s: float | None) -> Any:
    """An SB3 callback keeping every finished training episode and logging them to MLflow after each rollout;
    it stops the training once ``limit_s`` seconds have passed (None: never)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class EpisodeLogger(BaseCallback):
        """Training episodes (``episode_reward``, ``_length``, ``_progress_mm``, ``_completed``) indexed by episode."""

        def __init__(self) -> None:
            super().__init__()
            self.episodes: list[dict[str, float]] = []
            self.logged = 0
            self.bar = tqdm(total=total_steps, desc="PPO steps", unit="step", mininterval=5.0)
            self.began = time.perf_counter()

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            for info in self.locals["infos"]:
                if "episode" in info:
                    self.episodes.append({"episode_reward": float(info["episode"]["r"]),
                                          "episode_length": float(info["episode"]["l"]),
                                          "episode_progress_mm": float(info["progress_mm"]),
                                          "episode_completed": float(info["is_success"])})
            return limit_s is None or time.perf_counter() - self.began < limit_s

        def _on_rollout_end(self) -> None:
            recent = self.episodes[-20:]
            if recent:
                self.bar.set_postfix(episodes=len(self.episodes),
                                     reward=f"{np.mean([e['episode_reward'] for e in recent]):.1f}")
            if tracked:
                _log_rows(self.episodes[self.logged:], self.logged)
            self.logged = len(self.episodes)

        def _on_training_end(self) -> None:
            self._on_rollout_end()
            self.bar.close()

    return EpisodeLogger()


def _log_episode_metrics(prefix: str, rows: list[dict[str, Any]]) -> None:
    """Each evaluation episode's figures as ``<prefix>_episode_*`` metrics indexed by episode."""
    _log_rows([{f"{prefix}_episode_{key}": float(row[key]) for key in EPISODE_KEYS} for row in rows], 0)


def _log_rows(rows: list[dict[str, float]], first: int) -> None:
    """``rows`` (one dict of metrics each) to the active run at steps ``first``, ``first + 1``, … in batches."""
    import mlflow
    from mlflow.entities import Metric
    from mlflow.tracking import MlflowClient

    now = int(time.time() * 1000)
    metrics = [Metric(name, value, now, first + k) for k, row in enumerate(rows) for name, value in row.items()]
    client, run_id = MlflowClient(), mlflow.active_run().info.run_id
    for start in range(0, len(metrics), 1000):
        client.log_batch(run_id, metrics=metrics[start:start + 1000])
