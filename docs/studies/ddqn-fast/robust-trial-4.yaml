# ddqn-robust's trial 4, enqueued first in ddqn-fast (--enqueue docs/studies/ddqn-fast/robust-trial-4.yaml)
description: ddqn-robust's trial 4 (440.8 500.0 500.0 on its 3 seeds, 88 s for the
  three under two workers)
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
  target_update_interval: 1
  tau: 0.99
  learning_rate: 0.00040812494434612885
  gamma: 0.9714145657361677
  buffer_size: 10000
  learning_starts: 413
  batch_size: 32
  train_freq: 4
  gradient_steps: 2
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.02
  exploration_decay: null
  exploration_fraction: 0.1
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
