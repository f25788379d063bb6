# RL Baselines3 Zoo's tuned QR-DQN for CartPole-v1, copied as data.
description: rl-zoo3's tuned sb3-contrib QR-DQN (5e4 steps, [256, 256], 10 quantiles)
method: qrdqn
paper_score: null
group: zoo
estimate_s: 90          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: null
policy:
  net_arch: [256, 256]
  n_quantiles: 10
algo:
  learning_rate: 2.3e-3
  batch_size: 64
  buffer_size: 100000
  learning_starts: 1000
  gamma: 0.99
  target_update_interval: 10
  train_freq: 256
  gradient_steps: 128
  exploration_fraction: 0.16
  exploration_final_eps: 0.04
budget:
  timesteps: 50000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/qrdqn.yml, key CartPole-v1"
  note: "Zoo trains on the unshaped reward."
