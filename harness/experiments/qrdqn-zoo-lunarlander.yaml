# RL Baselines3 Zoo's tuned QR-DQN for LunarLander-v2, copied as data.
description: rl-zoo3's tuned sb3-contrib QR-DQN on LunarLander-v3 (1e5 steps, [256, 256], 170 quantiles, lin_1.5e-3)
method: qrdqn
paper_score: null
group: zoo
estimate_s: 2900        # seconds a run on one torch thread of a 2-core CPU: 90,000 gradient steps of
                        # 29.4 ms alone (python -m bench.bench_train_step qrdqn-zoo-lunarlander)
env:
  id: LunarLander-v3
  terminal_reward: null
policy:
  net_arch: [256, 256]
  n_quantiles: 170
algo:
  learning_rate: lin_1.5e-3
  batch_size: 128
  buffer_size: 100000
  learning_starts: 10000
  gamma: 0.995
  target_update_interval: 1
  train_freq: 256
  gradient_steps: -1
  exploration_fraction: 0.24
  exploration_final_eps: 0.18
budget:
  timesteps: 100000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/qrdqn.yml, key LunarLander-v2"
  benchmark: "rl-zoo3 benchmark.md, qrdqn LunarLander-v2: 70.236 +- 225.491 (one trained agent)"
  note: "gymnasium 1.x registers LunarLander-v3 only (v2 with its bugs fixed); the zoo's key is v2."
