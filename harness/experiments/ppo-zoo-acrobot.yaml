# RL Baselines3 Zoo's tuned PPO for Acrobot-v1, copied as data.
description: rl-zoo3's SB3 PPO on Acrobot-v1 (16 envs, 1e6 steps, n_steps 256, VecNormalize)
method: sb3-ppo
paper_score: null
group: zoo
estimate_s: 200          # seconds a run on one torch thread of a 2-core CPU
env:
  id: Acrobot-v1
  terminal_reward: null
  n_envs: 16
  normalize: true             # the zoo's normalize: true (VecNormalize, observations and rewards)
algo:
  n_steps: 256
  gae_lambda: 0.94
  gamma: 0.99
  n_epochs: 4
  ent_coef: 0.0
budget:
  timesteps: 1000000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/ppo.yml, key Acrobot-v1"
  benchmark: "rl-zoo3 benchmark.md, ppo Acrobot-v1: -73.506 +- 18.201 (one trained agent)"
