# The validated pick of the 3-seed Optuna study ppo-vec-3seed (studies/ppo.yaml), whose rollout spans
# vectorised envs: 4 envs x 100 steps a rollout.
description: 'ppo tuned: study ppo-vec-3seed, trial 48'
method: ppo
paper_score: null
group: tuned
estimate_s: 40
env:
  id: CartPole-v1
  terminal_reward: 0
  n_envs: 4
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
budget:
  timesteps: 40000
  eval_stop:
    every: 2000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
  episodes: null
test:
  episodes: 100
  batch: 100  # all 100 test episodes side by side: the scores of one at a time, in less time
baselines:
- ppo
- ppo-zoo
provenance:
  study: ppo-vec-3seed
  trial: 48
  value: 431.14
  date: '2026-12-14'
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
  - 467.84
  - 473.8
  - 431.14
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
    median_training_s: 7.55
  source: "studies/ppo.yaml, study ppo-vec-3seed, copied from its best.yaml"
  command: >-
    python -m harness.tune ppo --study-name ppo-vec-3seed --storage docs/studies/ppo-vec-3seed/journal.log
    --trials 60 --jobs 2 --enqueue ppo-tuned --validate 5
  study_run: "61 trials"
  selection: >-
    docs/studies/ppo-vec-3seed/validation.md: the top 5 trials on 5 validation seeds, all five 500.0 on every
    seed, chosen by the worst seed, the mean, then the median training wall time
  note: >-
    Stops after three evaluations in a row of 10 greedy episodes at 500 (played side by side); a run that
    never stops keeps its best-evaluated parameters.
