# Best trial of the Optuna study in studies/dueling-ddqn.yaml (python -m harness.tune dueling-ddqn --trials 16
# --jobs 2), copied from runs/studies/dueling-ddqn/best.yaml. It stops once 10 greedy evaluation episodes score 500.
description: 'dueling-ddqn tuned: study dueling-ddqn, trial 15'
method: dueling-ddqn        # Double DQN targets, Q = V + A - mean(A) (target_mode double, dueling)
paper_score: null
group: tuned
baselines: [dueling-initial, dqn-zoo]       # the study's base row and the zoo row: the report's probability of improvement
estimate_s: 50          # seconds a run, one torch thread, this 2-core machine
env:
  id: CartPole-v1
  terminal_reward: -100
  observation: state
  frame_stack: 1
  n_envs: 1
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
  target_update_interval: episode
  tau: 0.99
  learning_rate: 0.0003455389119038044
  gamma: 0.9286226714637436
  buffer_size: 50000
  learning_starts: 238
  batch_size: 32
  train_freq: 4
  gradient_steps: 4
  loss: mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.9961313881948394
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
  study: dueling-ddqn
  trial: 15
  value: 500.0
  date: '2026-12-12'
  study_file: dueling-ddqn.yaml
  params:
    algo.tau: 0.99
    policy.optimizer: rmsprop
    policy.optimizer_kwargs:
      alpha: 0.95
      eps: 0.01
    algo.learning_rate: 0.0003455389119038044
    algo.gamma: 0.9286226714637436
    algo.batch_size: 32
    algo.buffer_size: 50000
    algo.learning_starts: 238
    algo.exploration_decay: 0.9961313881948394
    policy.net_arch:
    - 256
    - 256
    algo.train_freq: 4
    algo.gradient_steps: 4
    algo.target_update_interval: episode
