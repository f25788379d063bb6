# ddqn-fast's trial 16: enqueued first in dueling-fast and dqn-fast (--enqueue docs/studies/ddqn-fast/trial-16.yaml)
description: ddqn-fast's trial 16 (500.0 on its 3 seeds, 30.5-34.9 s a seed under
  two workers)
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
  learning_rate: 0.0012580007740864636
  gamma: 0.9908850686940943
  buffer_size: 100000
  learning_starts: 323
  batch_size: 128
  train_freq: 4
  gradient_steps: 4
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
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
