# touchlab train-policy: PPO (Stable-Baselines3, the `rl` extra) learns policy=learned on edge following
# with randomised objects, motions, starts, start offsets and contact depths (src/touchlab/jobs/train_policy.py):
#   touchlab train-policy steps=200000 threads=1
#   touchlab follow policy=learned policy.model_path=<the policy.pt it prints> perception=oracle
defaults:
  - schema_train-policy    # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - _self_
hydra:
  job:
    name: train-policy
tracking:
  experiment: train-policy
objects: [disk, brick, clover, banana, teardrop, spiral, volute]   # the paper's objects (conf/object)
motions: [tap, slide]
env: []                        # more conf/env.yaml overrides for every training env (step_mm=3, reward.lost=5, sensor=...)
r_init_jitter_mm: 10.0         # each episode starts U(-this, +this) off the edge, at a random point of a closed contour
depth_offset_mm: [-1.5, 2.5]   # each episode presses U(min, max) deeper than the motion's depth (Table 1's Δ range)
noise_r_mm: 0.3                # the perceived (r, θ): the exact contour's plus N(0, these) (a trained CNN's errors)
noise_theta_deg: 3.0
reward_angle: 1.0              # the env's reward minus this x |true θ| / max_dtheta_deg per contact (0: the env's own)
max_steps: 100                 # actions per training episode (random starts cover the rest of a contour)
steps: 200000                  # PPO env steps in total (rounded up to whole rollouts)
time_limit_min: null           # ... or stop once training has run this long (null: no limit)
n_steps: 1024                  # rollout length before each update
batch_size: 128
n_epochs: 10
lr: 3.0e-4
gamma: 0.95
gae_lambda: 0.95
ent_coef: 0.0
hidden: [64, 64]               # the actor's (and critic's) tanh hidden layers
log_std_init: -0.5             # the initial exploration noise: std exp(this) of the normalised action
eval_episodes: 14              # deterministic evaluation episodes after training (and a random policy's, same seeds)
threads: 1                     # torch threads
