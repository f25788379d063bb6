name: best
description: 'qrdqn tuned: study qrdqn, trial 3'
method: qrdqn
paper_score: null
group: tuned
estimate_s: 90
env:
  id: CartPole-v1
  terminal_reward: null
  observation: state
  frame_stack: 1
  n_envs: 1
  downsample: null
  renderer: pygame
policy:
  net_arch:
  - 256
  - 256
  n_quantiles: 10
  extractor: flatten
  optimizer: adam
  normalize_images: true
  activation: relu
  optimizer_kwargs:
    eps: 0.0003125
algo:
  learning_rate: 0.0028214262717463023
  batch_size: 32
  buffer_size: 100000
  learning_starts: 1000
  gamma: 0.9922390371272278
  target_update_interval: 10
  train_freq: 64
  gradient_steps: 64
  exploration_fraction: 0.26676637650846957
  exploration_final_eps: 0.02981671682209531
  flush_denormal: true
  tau: 1.0
  replay_buffer_kwargs: null
  optimize_memory_usage: false
  n_steps: 1
  exploration_initial_eps: 1.0
  max_grad_norm: null
  stats_window_size: 100
budget:
  episodes: null
  timesteps: 25000
  stop_score: null
  eval_stop:
    every: 1000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
    confirm: 0
test:
  episodes: 100
  batch: 10
baselines:
- qrdqn-zoo
provenance:
  study: qrdqn
  trial: 3
  value: 327.32
  date: '2026-12-24'
  study_file: qrdqn.yaml
  params:
    algo.learning_rate: 0.0028214262717463023
    algo.gamma: 0.9922390371272278
    algo.batch_size: 32
    algo.target_update_interval: 10
    algo.exploration_fraction: 0.26676637650846957
    algo.exploration_final_eps: 0.02981671682209531
    policy.n_quantiles: 10
    algo.train_freq: 64
    algo.gradient_steps: 64
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 388.12
  - 350.1
  - 327.32
  validation:
    seeds:
    - 200000
    - 200001
    - 200002
    - 200003
    - 200004
    test_means:
    - 500.0
    - 500.0
    - 500.0
    - 500.0
    - 500.0
    worst: 500.0
    mean: 500.0
    candidates: 5
    median_training_s: 11.35
seed: 0
