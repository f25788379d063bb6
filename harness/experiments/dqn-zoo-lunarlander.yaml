# RL Baselines3 Zoo's tuned DQN for LunarLander-v2, copied as data.
description: rl-zoo3's tuned SB3 DQN on LunarLander-v3 (1e5 steps, [256, 256], train_freq 4, a gradient step per env step)
method: sb3-dqn
paper_score: null
group: zoo
estimate_s: 250          # seconds a run on one torch thread of a 2-core CPU
env:
  id: LunarLander-v3
  terminal_reward: null
policy:
  net_arch: [256, 256]
algo:
  learning_rate: 6.3e-4
  batch_size: 128
  buffer_size: 50000
  learning_starts: 0
  gamma: 0.99
  target_update_interval: 250
  train_freq: 4
  gradient_steps: -1
  exploration_fraction: 0.12
  exploration_final_eps: 0.1
budget:
  timesteps: 100000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/dqn.yml, key LunarLander-v2"
  benchmark: "rl-zoo3 benchmark.md, dqn LunarLander-v2: 154.382 +- 79.241 (one trained agent)"
  note: "gymnasium 1.x registers LunarLander-v3 only (v2 with its bugs fixed); the zoo's key is v2."
