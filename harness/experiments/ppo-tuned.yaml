# Validated pick of the 3-seed Optuna study in studies/ppo.yaml (41 trials; python -m harness.tune ppo
# --study-name ppo-3seed --storage docs/studies/ppo-3seed/journal.log --trials 40 --jobs 2 --enqueue ppo-tuned
# --validate), copied from its best.yaml: the top 5 trials on 5 validation seeds, chosen by the worst seed
# (docs/studies/ppo-3seed/validation.md). It stops after three evaluations in a row of 10 greedy
# episodes at 500 and otherwise keeps its best-evaluated parameters.
description: 'ppo tuned: study ppo-3seed, trial 0'
method: ppo
paper_score: null
group: tuned
estimate_s: 40
env:
  id: CartPole-v1
  terminal_reward: 0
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
  learning_rate: 0.0004130399570052625
  vf_learning_rate: 0.0015755991874283903
  n_steps: 400
  gamma: 0.9591267503575058
  gae_lambda: 0.8656565381381791
  normalize_advantage: true
  clip_range: 0.179353494846134
  n_epochs: 30
  target_kl: 0.024220856951494747
  vf_n_epochs: 23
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
baselines:
- ppo
- ppo-zoo
provenance:
  study: ppo-3seed
  trial: 0
  value: 435.74
  date: '2026-12-14'
  study_file: ppo.yaml
  params:
    algo.learning_rate: 0.0004130399570052625
    algo.vf_learning_rate: 0.0015755991874283903
    algo.n_steps: 400
    algo.gamma: 0.9591267503575058
    algo.gae_lambda: 0.8656565381381791
    algo.clip_range: 0.179353494846134
    algo.n_epochs: 30
    algo.vf_n_epochs: 23
    algo.target_kl: 0.024220856951494747
  trial_seeds:
  - 100000
  - 100001
  - 100002
  trial_seed_values:
  - 435.74
  - 449.66
  - 457.68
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
