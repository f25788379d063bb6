description: 'ddqn tuned: study ddqn-wide, trial 32'
method: ddqn
paper_score: null
group: tuned
estimate_s: 35
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch:
  - 256
  - 256
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95
    eps: 0.01
algo:
  target_update_interval: 10
  tau: 0.9
  learning_rate: 0.00012875197705337362
  gamma: 0.9970405019908815
  buffer_size: 50000
  learning_starts: 360
  batch_size: 128
  train_freq: 4
  gradient_steps: 4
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
baselines:
- ddqn-v2
- dqn-zoo
provenance:
  study: ddqn-wide
  trial: 32
  value: 254.34
  date: '2026-12-14'
  study_file: ddqn-wide.yaml
  params:
    algo.tau: 0.9
    policy.optimizer: rmsprop
    policy.optimizer_kwargs:
      alpha: 0.95
      eps: 0.01
    algo.learning_rate: 0.00012875197705337362
    algo.gamma: 0.9970405019908815
    algo.batch_size: 128
    algo.buffer_size: 50000
    algo.learning_starts: 360
    algo.exploration_decay: null
    algo.exploration_fraction: 0.16
    algo.exploration_final_eps: 0.04
    policy.net_arch:
    - 256
    - 256
    algo.train_freq: 4
    algo.gradient_steps: 4
    algo.target_update_interval: 10
    algo.loss: keras_mse
    algo.max_grad_norm: null
    env.terminal_reward: -100
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 262.48
  - 312.36
  - 254.34
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 410.0
    - 418.95
    - 495.5
    - 500.0
    - 446.36
    worst: 410.0
    mean: 454.162
    candidates: 7
    median_training_s: 55.83
