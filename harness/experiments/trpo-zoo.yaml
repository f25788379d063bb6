# RL Baselines3 Zoo's tuned TRPO for CartPole-v1, copied as data.
# Source: DLR-RM/rl-baselines3-zoo, hyperparams/trpo.yml, key CartPole-v1 (unshaped reward).
description: rl-zoo3's tuned sb3-contrib TRPO (2 envs, 1e5 steps, n_steps 512, 20 critic updates)
method: trpo
paper_score: null
group: zoo
estimate_s: 60          # seconds a run, one torch thread, this 2-core machine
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
