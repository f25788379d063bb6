# Best trial of the Optuna study in studies/ddqn.yaml (python -m harness.tune ddqn --trials 20 --jobs 2),
# copied from runs/studies/ddqn/best.yaml. It stops once 10 greedy evaluation episodes score 500.
description: 'ddqn tuned: study ddqn, trial 17'
method: ddqn                # Double DQN: Y = r + gamma * Q'(s', argmax_a Q(s', a)) (target_mode double)
paper_score: null
group: tuned
baselines: [ddqn-v2, dqn-zoo]       # the study's base row and the zoo row: the report's probability of improvement
estimate_s: 70          # seconds a run, one torch thread, this 2-core machine
env:
  id: CartPole-v1
  terminal_reward: -100
  observation: state
  frame_stack: 1
  n_envs: 1
policy:
  net_arch:
  - 512
  - 256
  - 64
  activation: relu
  init: he_uniform
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
    amsgrad: true
algo:
  target_update_interval: 250
  tau: 0.9
  learning_rate: 0.0023316458700164016
  gamma: 0.9517334500758311
  buffer_size: 50000
  learning_starts: 719
  batch_size: 32
  train_freq: 4
  gradient_steps: 4
  loss: mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.9945820496204253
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
  study: ddqn
  trial: 17
  value: 458.14
  date: '2026-12-12'
  study_file: ddqn.yaml
  params:
    algo.tau: 0.9
    policy.optimizer: adam
    policy.optimizer_kwargs:
      eps: 1.0e-07
      amsgrad: true
    algo.learning_rate: 0.0023316458700164016
    algo.gamma: 0.9517334500758311
    algo.batch_size: 32
    algo.buffer_size: 50000
    algo.learning_starts: 719
    algo.exploration_decay: 0.9945820496204253
    policy.net_arch:
    - 512
    - 256
    - 64
    algo.train_freq: 4
    algo.gradient_steps: 4
    algo.target_update_interval: 250
