# RL Baselines3 Zoo's tuned TRPO for CartPole-v1, copied as data.
description: rl-zoo3's tuned sb3-contrib TRPO (2 envs, 1e5 steps, n_steps 512, 20 critic updates)
method: trpo
paper_score: null
group: zoo
estimate_s: 60          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: null
  n_envs: 2
algo:
  n_steps: 512
  batch_size: 512
  cg_damping: 1.0e-3
  gae_lambda: 0.98
  gamma: 0.99
  learning_rate: 1.0e-3
  n_critic_updates: 20
budget:
  timesteps: 100000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/trpo.yml, key CartPole-v1"
  note: "Zoo trains on the unshaped reward."
