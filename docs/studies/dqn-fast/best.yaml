description: 'dqn tuned: study dqn-fast, trial 21'
method: dqn
paper_score: null
group: tuned
estimate_s: 90
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch:
  - 512
  - 256
  - 64
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95
    eps: 0.01
algo:
  learning_rate: 0.000386673537276837
  gamma: 0.9893070413888994
  buffer_size: 10000
  learning_starts: 1043
  batch_size: 64
  train_freq: 256
  gradient_steps: 128
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
  tau: 0.99
  target_update_interval: 1000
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
- dqn-v2
- dqn-zoo
provenance:
  study: dqn-fast
  trial: 21
  value: 493.8
  date: '2026-12-14'
  study_file: dqn-fast.yaml
  params:
    algo.tau: 0.99
    policy.optimizer: rmsprop
    policy.optimizer_kwargs:
      alpha: 0.95
      eps: 0.01
    algo.learning_rate: 0.000386673537276837
    algo.gamma: 0.9893070413888994
    algo.batch_size: 64
    algo.buffer_size: 10000
    algo.learning_starts: 1043
    algo.exploration_decay: 0.999
    algo.exploration_final_eps: 0.01
    policy.net_arch:
    - 512
    - 256
    - 64
    algo.train_freq: 256
    algo.gradient_steps: 128
    algo.target_update_interval: 1000
    algo.loss: keras_mse
    algo.max_grad_norm: null
    env.terminal_reward: -100
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 500.0
  - 493.8
  - 500.0
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 500.0
    - 453.96
    - 398.6
    - 500.0
    - 498.14
    worst: 398.6
    mean: 470.14
    candidates: 4
    median_training_s: 28.21
