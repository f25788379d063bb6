# Best trial of the Optuna study in studies/ppo.yaml (python -m harness.tune ppo --trials 16 --jobs 2),
# copied from runs/studies/ppo/best.yaml. It stops once 10 greedy evaluation episodes score 500.
description: 'ppo tuned: study ppo, trial 1'
method: ppo
paper_score: null
group: tuned
baselines: [ppo, ppo-zoo]       # the study's base row and the zoo row: the report's probability of improvement
estimate_s: 20          # seconds a run, one torch thread, this 2-core machine
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: state
  frame_stack: 1
  n_envs: 1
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
  episodes: null
test:
  episodes: 100
provenance:
  study: ppo
  trial: 1
  value: 500.0
  date: '2026-12-12'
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
