# Best trial of the Optuna study in studies/dqn.yaml (python -m harness.tune dqn --trials 16 --jobs 2),
# copied from runs/studies/dqn/best.yaml. It stops once 10 greedy evaluation episodes score 500.
description: 'dqn tuned: study dqn, trial 16'
method: dqn                 # no target network: Y = r + gamma * max_a Q(s', a) (target_mode online)
paper_score: null
group: tuned
baselines: [dqn-v2, dqn-zoo]       # the study's base row and the zoo row: the report's probability of improvement
estimate_s: 30          # seconds a run, one torch thread, this 2-core machine
env:
  id: CartPole-v1
  terminal_reward: -100
  observation: state
  frame_stack: 1
  n_envs: 1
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
  learning_rate: 0.0006292613124447902
  gamma: 0.9480697292900649
  buffer_size: 2000
  learning_starts: 511
  batch_size: 128
  train_freq: 4
  gradient_steps: 4
  loss: mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.9954503571246262
budget:
  timesteps: 20000
  stop_score: null
  eval_stop:
    every: 1000
    episodes: 10
    score: 500
  episodes: null
test:
  episodes: 100
provenance:
  study: dqn
  trial: 16
  value: 466.3
  date: '2026-12-12'
  study_file: dqn.yaml
  params:
    policy.optimizer: adam
    policy.optimizer_kwargs:
      eps: 1.0e-07
    algo.learning_rate: 0.0006292613124447902
    algo.gamma: 0.9480697292900649
    algo.batch_size: 128
    algo.buffer_size: 2000
    algo.learning_starts: 511
    algo.exploration_decay: 0.9954503571246262
    policy.net_arch:
    - 64
    - 64
    algo.train_freq: 4
    algo.gradient_steps: 4
