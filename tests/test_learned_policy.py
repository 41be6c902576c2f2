"""``policy=learned`` and ``touchlab train-policy``: the edge features, the plain policy file, the randomised
training env, a tiny PPO run beating a random policy, and the learned policy following the disk."""
from __future__ import annotations

import math

import mlflow
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from omegaconf import open_dict

from touchlab.config import compose
from touchlab.envs.randomised import RandomisedEdgeFollowEnv
from touchlab.errors import TouchlabError
from touchlab.policy.base import Observation
from touchlab.policy.learned import (FEATURES, LearnedPolicy, PolicyNetwork, edge_features, load_policy,
                                     save_policy)
from touchlab.perception.base import EdgeEstimate
from touchlab.pose import Pose

MM = 1e-3
MAX_DR, MAX_DTHETA = 5 * MM, math.radians(30)
SMALL_SENSOR = ["sensor.image_size=[32,32]", "sensor.pin_rings=3", "sensor.sample_spacing_mm=2.0"]  # cheap: the
# features read the contact pose, never the image


def job_config(job: str, overrides: list[str]):
    """A job's composed config without the Hydra node, to call ``run(cfg)`` in-process."""
    cfg = compose(job, overrides)
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg


def servo_network(gain: float = 1e-3) -> PolicyNetwork:
    """Weights that make the network Eq. 1 in the sensor frame (a = −(r, θ) scaled): tanh's linear range
    (inputs times ``gain``, outputs divided by it)."""
    network = PolicyNetwork([2])
    first, last = network.layers[0], network.layers[2]
    with torch.no_grad():
        first.weight.zero_(), first.bias.zero_(), last.bias.zero_()
        first.weight[0, 0], first.weight[1, 1] = gain, gain
        last.weight.copy_(torch.tensor([[-1 / gain, 0.0], [0.0, -1 / gain]]))
    return network


def test_edge_features_scale_the_reading_its_change_and_the_last_action():
    features = edge_features(2.5 * MM, math.radians(15), (1.5 * MM, math.radians(-15)), [0.5, -0.25],
                             MAX_DR, MAX_DTHETA)
    assert features.shape == (FEATURES,) and features.dtype == np.float32
    assert features == pytest.approx([0.5, 0.5, 0.2, 1.0, 0.5, -0.25], abs=1e-6)
    first = edge_features(math.nan, 0.3, None, [0.0, 0.0], MAX_DR, MAX_DTHETA)  # unreadable: on the edge
    assert first == pytest.approx(np.zeros(FEATURES))
    far = edge_features(50 * MM, math.radians(179) + 2 * math.pi, None, [0.0, 0.0], MAX_DR, MAX_DTHETA)
    assert far[0] == 4.0 and far[1] == 4.0  # clipped, θ wrapped first


def test_policy_file_is_a_plain_dict_read_with_weights_only(tmp_path):
    network = servo_network()
    path = save_policy(tmp_path / "policy.pt", network, MAX_DR, MAX_DTHETA, info={"steps": 7})
    payload = torch.load(path, weights_only=True)
    assert payload["format"] == "touchlab-learned-policy-1" and payload["max_dr_mm"] == pytest.approx(5.0)
    loaded, max_dr, max_dtheta, info = load_policy(path)
    assert (max_dr, max_dtheta, info) == (pytest.approx(MAX_DR), pytest.approx(MAX_DTHETA), {"steps": 7})
    x = np.array([0.3, -0.2, 0, 0, 0, 0], dtype=np.float32)
    assert loaded.act(x) == pytest.approx(network.act(x)) and loaded.act(x) == pytest.approx([-0.3, 0.2], abs=1e-4)


def test_learned_policy_refuses_no_file_a_pickle_and_another_torch_file(tmp_path):
    with pytest.raises(TouchlabError, match=r"policy\.model_path=null"):
        LearnedPolicy(model_path=None)
    with pytest.raises(TouchlabError, match=r"policy\.model_path=.*does not exist"):
        LearnedPolicy(model_path=str(tmp_path / "missing.pt"))
    pickled = tmp_path / "pickled.pt"
    torch.save({"format": "touchlab-learned-policy-1", "net": PolicyNetwork()}, pickled)
    with pytest.raises(TouchlabError, match="pickled Python objects"):
        LearnedPolicy(model_path=str(pickled))
    other = tmp_path / "other.pt"
    torch.save({"state_dict": {}}, other)
    with pytest.raises(TouchlabError, match="not a learned policy"):
        LearnedPolicy(model_path=str(other))


def test_learned_policy_turns_then_moves_along_its_new_axis(tmp_path):
    """r = +2 mm off, θ = +10°: the servo weights turn by −10° and move 2 mm in along the turned axis, 3 mm across."""
    path = save_policy(tmp_path / "policy.pt", servo_network(), MAX_DR, MAX_DTHETA)
    policy = LearnedPolicy(model_path=str(path), step_mm=3.0)
    pose = Pose(0.01, 0.02, 0.005, yaw=math.radians(40))
    decision = policy.decide(Observation(EdgeEstimate(2 * MM, math.radians(10)), pose))
    yaw = math.radians(30)
    expected = np.array([0.01, 0.02]) - 2 * MM * np.array([math.cos(yaw), math.sin(yaw)]) \
        + 3 * MM * np.array([-math.sin(yaw), math.cos(yaw)])
    assert decision.target.xy == pytest.approx(expected, abs=2e-6)
    assert decision.target.yaw == pytest.approx(yaw, abs=1e-4) and decision.target.z == pose.z
    # recorded in the predicted edge frame (normal at yaw − θ = 30°): the same as the servo's move there
    assert (decision.action.dr, decision.action.de) == (pytest.approx(-2 * MM, abs=2e-6), pytest.approx(3 * MM, abs=2e-6))
    shifted = LearnedPolicy(model_path=str(path), setpoint_r_mm=2.0)
    assert shifted.normalised_action(2 * MM, 0.0) == pytest.approx([0.0, 0.0], abs=1e-6)  # at its set-point


@pytest.mark.integration
def test_learned_policy_follows_the_disk_in_touchlab_follow(tmp_path, outputs, monkeypatch):
    """``touchlab follow policy=learned`` with servo weights completes the disk (oracle perception), tracking
    it as closely as the paper's servo does."""
    from touchlab.jobs import follow

    monkeypatch.chdir(tmp_path)  # the run folder outside a Hydra app
    path = save_policy(tmp_path / "policy.pt", servo_network(), MAX_DR, MAX_DTHETA)
    common = ["perception=oracle", "motion=slide", *SMALL_SENSOR, "tracking.enabled=false"]
    learned = follow.run(job_config("follow", [*common, "policy=learned", f"policy.model_path={path}"]))
    servo = follow.run(job_config("follow", [*common, "policy=servo"]))
    assert learned["completed"] == 1.0 and learned["progress_mm"] >= learned["contour_length_mm"]
    assert learned["steps"] == pytest.approx(servo["steps"], abs=2)
    assert learned["mae_r_mm"] < 1.0 and learned["mae_r_mm"] == pytest.approx(servo["mae_r_mm"], abs=0.1)


@pytest.mark.integration
def test_randomised_env_passes_the_env_checker_and_draws_objects_motions_and_depths():
    env = RandomisedEdgeFollowEnv(["disk", "brick"], ["tap", "slide"], ["random_start=true", "r_init_jitter_mm=5",
                                  "max_steps=3", *SMALL_SENSOR], depth_offset_mm=[-1.0, 2.0], noise_r_mm=0.3)
    try:
        check_env(env, skip_render_check=True)
        drawn = [env.reset(seed=s)[1] for s in range(12)]
        assert {(d["object"], d["motion"]) for d in drawn} == {(o, m) for o in ("disk", "brick") for m in ("tap", "slide")}
        offsets = np.array([d["depth_offset_mm"] for d in drawn])
        assert offsets.min() >= -1.0 and offsets.max() <= 2.0 and offsets.std() > 0.3
        obs, info = env.reset(seed=3)
        tap = env.envs[env.names.index((info["object"], info["motion"]))]
        assert tap.motion.contact_depth == pytest.approx(env.depths[env.envs.index(tap)] + info["depth_offset_mm"] * MM)
        assert abs(obs[0] * 5.0 - info["true_r_mm"]) < 2.0  # r / max_dr_mm, within the noise (0.3 mm) and the
        # exact contour's nearest point against the tracker's
    finally:
        env.close()


@pytest.mark.integration
def test_angle_penalty_takes_the_true_angle_off_the_envs_reward():
    """The same episode with and without ``angle_penalty``: the rewards differ by exactly |θ| / max_dtheta_deg."""
    rewards = {}
    for penalty in (0.0, 2.0):
        env = RandomisedEdgeFollowEnv(["disk"], ["slide"], ["max_steps=5", *SMALL_SENSOR], angle_penalty=penalty)
        try:
            env.reset(seed=4)
            rewards[penalty] = [env.step(np.array([0.0, 0.5], dtype=np.float32))[1:5:3] for _ in range(3)]
        finally:
            env.close()
    for (plain, info), (penalised, _) in zip(rewards[0.0], rewards[2.0]):
        assert abs(info["true_theta_deg"]) > 5  # turning 15° a step: off the normal
        assert penalised == pytest.approx(plain - 2.0 * abs(info["true_theta_deg"]) / 30.0)


@pytest.mark.integration
def test_actor_network_is_ppos_deterministic_actor():
    from stable_baselines3 import PPO

    from touchlab.jobs.train_policy import actor_network

    env = RandomisedEdgeFollowEnv(["disk"], ["slide"], ["max_steps=2", *SMALL_SENSOR])
    try:
        model = PPO("MlpPolicy", env, n_steps=8, batch_size=8, seed=1, device="cpu",
                    policy_kwargs={"net_arch": {"pi": [16, 8], "vf": [16, 8]}, "activation_fn": torch.nn.Tanh})
        network = actor_network(model, [16, 8])
        features = np.random.default_rng(0).uniform(-2, 2, (20, FEATURES)).astype(np.float32)
        expected = model.predict(features, deterministic=True)[0]
        assert np.array([network.act(f) for f in features]) == pytest.approx(expected, abs=1e-6)
    finally:
        env.close()


@pytest.mark.integration
def test_tiny_training_beats_a_random_policy_and_logs_to_mlflow(tmp_path, outputs, capsys, monkeypatch):
    """512 PPO steps on the disk: the deterministic evaluation's mean reward beats a random policy's on the same
    seeds by a wide margin; the model, reward curve and episodes are in MLflow; the policy.pt loads."""
    from touchlab.jobs import train_policy

    monkeypatch.chdir(tmp_path)  # the run folder outside a Hydra app
    metrics = train_policy.run(job_config("train-policy", [
        "objects=[disk]", "motions=[slide]", "steps=512", "n_steps=128", "batch_size=64", "max_steps=15",
        "eval_episodes=3", "r_init_jitter_mm=3", "env=[" + ",".join(f"'{o}'" for o in SMALL_SENSOR) + "]"]))
    assert metrics["train_steps"] == 512 and metrics["train_episodes"] >= 5
    assert metrics["random_reward_mean"] < 0  # a random policy loses the edge within 15 steps
    assert metrics["eval_reward_mean"] > metrics["random_reward_mean"] + 5
    out = capsys.readouterr().out
    assert "[touchlab train-policy] policy.pt, reward_curve.png, eval_episodes.csv in" in out and "MLflow run" in out
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    (run,) = mlflow.search_runs(experiment_names=["train-policy"], output_format="list")
    client = mlflow.tracking.MlflowClient()
    assert len(client.get_metric_history(run.info.run_id, "episode_reward")) == metrics["train_episodes"]
    assert len(client.get_metric_history(run.info.run_id, "eval_episode_reward")) == 3
    names = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert {"policy.pt", "reward_curve.png", "eval_episodes.csv"} <= names
    policy = LearnedPolicy(model_path=f"runs:/{run.info.run_id}/policy.pt")
    assert policy.info["steps"] == 512 and policy.max_dr == pytest.approx(MAX_DR)


def test_train_policy_config_errors_name_the_key():
    from touchlab.schema import check_config

    check_config("train-policy", job_config("train-policy", []))
    with pytest.raises(TouchlabError, match=r"^objects=\['disk', 'moon'\]: must list options of object"):
        check_config("train-policy", job_config("train-policy", ["objects=[disk,moon]"]))
    with pytest.raises(TouchlabError, match=r"^depth_offset_mm=\[3.0, 1.0\]: the minimum must not exceed"):
        check_config("train-policy", job_config("train-policy", ["depth_offset_mm=[3,1]"]))
    with pytest.raises(TouchlabError, match=r"^gamma=1.5: must be a number in \(0, 1\]"):
        check_config("train-policy", job_config("train-policy", ["gamma=1.5"]))
