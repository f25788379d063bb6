# ddqn-fast's validated pick, trial 73: enqueued first in dueling-fast and dqn-fast (--enqueue docs/studies/ddqn-fast/trial-73.yaml)
description: ddqn-fast's trial 73 (500.0 on its 3 seeds and on its 5 validation seeds,
  14.5 s median)
method: ddqn
paper_score: null
group: tuned
estimate_s: 35
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch:
  - 64
  - 64
  activation: relu
  init: he_uniform
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
algo:
  target_update_interval: 100
  tau: 1.0
  learning_rate: 0.0025952660104941643
  gamma: 0.9936107575546282
  buffer_size: 10000
  learning_starts: 516
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.04
  exploration_decay: null
  exploration_fraction: 0.16
budget:
  timesteps: 25000
  stop_score: null
  eval_stop:
    every: 1000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
  episodes: null
test:
  episodes: 100
  batch: 10
