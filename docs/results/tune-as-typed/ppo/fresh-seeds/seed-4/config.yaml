name: best
description: 'ppo tuned: study ppo, trial 0'
method: ppo
paper_score: null
group: tuned
estimate_s: 40
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: state
  frame_stack: 1
  n_envs: 4
  downsample: null
  renderer: pygame
policy:
  net_arch:
    pi:
    - 64
    - 64
    vf:
    - 64
    - 64
  activation: tanh
  init: glorot_uniform
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
  extractor: flatten
  normalize_images: true
  ortho_init: false
algo:
  learning_rate: 0.0011002976435681587
  vf_learning_rate: 0.00064254611613447
  n_steps: 100
  gamma: 0.9589594764966467
  gae_lambda: 0.9311391751660955
  normalize_advantage: true
  clip_range: 0.10988348924581386
  n_epochs: 32
  target_kl: 0.016539787123999786
  vf_n_epochs: 79
  ent_coef: 0.0
  batch_size: null
  clip_range_vf: null
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_kwargs: null
  stats_window_size: 100
budget:
  episodes: null
  timesteps: 40000
  stop_score: null
  eval_stop:
    every: 2000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
    confirm: 0
test:
  episodes: 100
  batch: 10
baselines:
- ppo
- ppo-zoo
provenance:
  study: ppo
  trial: 0
  value: 422.02
  date: '2026-12-24'
  study_file: ppo.yaml
  params:
    algo.learning_rate: 0.0011002976435681587
    algo.vf_learning_rate: 0.00064254611613447
    env.n_envs: 4
    algo.n_steps: 100
    algo.gamma: 0.9589594764966467
    algo.gae_lambda: 0.9311391751660955
    algo.clip_range: 0.10988348924581386
    algo.n_epochs: 32
    algo.vf_n_epochs: 79
    algo.target_kl: 0.016539787123999786
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 448.52
  - 443.64
  - 422.02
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
    median_training_s: 2.52
seed: 4
