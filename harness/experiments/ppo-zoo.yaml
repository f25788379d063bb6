# RL Baselines3 Zoo's tuned PPO for CartPole-v1, copied as data.
description: rl-zoo3's tuned SB3 PPO (8 envs, 1e5 steps, n_steps 32, lin_0.001)
method: sb3-ppo
paper_score: null
group: zoo
estimate_s: 40          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: null
  n_envs: 8
algo:
  n_steps: 32
  batch_size: 256
  gae_lambda: 0.8
  gamma: 0.98
  n_epochs: 20
  ent_coef: 0.0
  learning_rate: lin_0.001
  clip_range: lin_0.2
budget:
  timesteps: 100000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/ppo.yml, key CartPole-v1"
  note: "Zoo trains on the unshaped reward (+1 per step, no terminal penalty)."
