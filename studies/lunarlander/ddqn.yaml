# Double DQN on LunarLander-v3 (python -m harness.tune ddqn --task lunarlander): ddqn-v2-lunarlander's settings, the paper's
# row on this task, widened to the usual DQN knobs. Each seed is scored by its final policy's mean
# return over 50 selection episodes, a trial by the worst of 3 seeds. No stop rule and no wall
# constraint yet: none has been measured on this task.
method: ddqn
base: ddqn-v2-lunarlander
zoo: dqn-zoo-lunarlander  # the zoo row the tuned row is compared with
trial:
  budget: {timesteps: 30000}   # under a third of the paper rows' 100,000 on this task: a trial's cost
  eval_every: 3000            # 10 evaluations per trial: the median pruner has steps to act on
  eval_episodes: 5
  test: {batch: 10}
  seeds: 3
  aggregate: worst
  objective: final
  final_episodes: 50
pruner: {n_startup_trials: 5, n_warmup_steps: 2}
space:
  algo.learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
  algo.gamma: {type: float, low: 0.95, high: 0.999}
  algo.batch_size: {type: categorical, choices: [32, 64, 128]}
  algo.buffer_size: {type: categorical, choices: [2000, 10000, 50000]}
  algo.learning_starts: {type: int, low: 200, high: 2000, log: true}
  policy.net_arch:
    type: categorical
    choices: {"64-64": [64, 64], "256-256": [256, 256], "512-256-64": [512, 256, 64]}
  exploration:
    type: categorical
    choices:
      "paper-0.999": {algo.exploration_decay: 0.999, algo.exploration_final_eps: 0.01}
      "linear-0.12": {algo.exploration_decay: null, algo.exploration_fraction: 0.12, algo.exploration_final_eps: 0.1}
  train_freq:
    type: categorical
    choices:
      "1x1": {algo.train_freq: 1, algo.gradient_steps: 1}
      "4x4": {algo.train_freq: 4, algo.gradient_steps: 4}
      "4x2": {algo.train_freq: 4, algo.gradient_steps: 2}
  algo.target_update_interval:
    type: categorical
    choices: {episode: episode, "250": 250, "1000": 1000}
  loss:
    type: categorical
    choices:
      paper: {algo.loss: keras_mse, algo.max_grad_norm: null}
      sb3: {algo.loss: huber, algo.max_grad_norm: 10}
