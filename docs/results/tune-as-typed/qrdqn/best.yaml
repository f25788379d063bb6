description: 'qrdqn tuned: study qrdqn, trial 3'
method: qrdqn
paper_score: null
group: tuned
estimate_s: 90
env:
  id: CartPole-v1
  terminal_reward: null
policy:
  net_arch:
  - 256
  - 256
  n_quantiles: 10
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
budget:
  timesteps: 25000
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
baselines:
- qrdqn-zoo
