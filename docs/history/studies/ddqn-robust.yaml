# Double DQN scored by what the tuned row's bar asks of each seed: studies/ddqn-wide.yaml's
# space, with each seed's value the mean of 50 greedy episodes of the policy its run ends with (the
# stop's, or the best-evaluated one) on selection seeds (trial.objective: final), worst of 3 seeds. In
# ddqn-3seed, dqn-3seed and dueling-3seed the schedule's mean (the earlier objective) said little about
# the validation seeds: the most robust validated configurations often had the lowest study values.
# Two cheaper train_freq x gradient_steps blocks (4x2, 64x32) leave room under the wall bar (half of
# dqn-zoo's training time).
method: ddqn
base: ddqn-v2
zoo: dqn-zoo  # the zoo row the tuned row is compared with
trial:
  # Three evaluations in a row of 10 greedy episodes at 500 stop a trial; a run that never stops keeps
  # its best-evaluated parameters.
  budget:
    timesteps: 25000
    stop_score: null
    eval_stop: {every: 1000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
  eval_every: 2500            # 10 evaluations per trial: the median pruner has steps to act on
  eval_episodes: 5
  test: {batch: 10}           # the evaluations' episodes side by side, one predict a step
  seeds: 3
  aggregate: worst
  objective: final            # a seed's value: its final policy's mean over final_episodes episodes
  final_episodes: 50
pruner: {n_startup_trials: 5, n_warmup_steps: 2}
space:
  algo.tau: {type: categorical, choices: [0.9, 0.99, 1.0]}
  optimizer:
    type: categorical
    choices:
      rmsprop: {policy.optimizer: rmsprop, policy.optimizer_kwargs: {alpha: 0.95, eps: 0.01}}
      adam: {policy.optimizer: adam, policy.optimizer_kwargs: {eps: 1.0e-7}}
      adam_amsgrad: {policy.optimizer: adam, policy.optimizer_kwargs: {eps: 1.0e-7, amsgrad: true}}
  algo.learning_rate: {type: float, low: 1.0e-4, high: 5.0e-3, log: true}
  algo.gamma: {type: float, low: 0.95, high: 0.999}
  algo.batch_size: {type: categorical, choices: [32, 64, 128]}
  algo.buffer_size: {type: categorical, choices: [10000, 50000, 100000]}
  algo.learning_starts: {type: int, low: 200, high: 2000, log: true}
  exploration:
    type: categorical
    choices:
      "paper-0.999": {algo.exploration_decay: 0.999, algo.exploration_final_eps: 0.01}
      "linear-0.1": {algo.exploration_decay: null, algo.exploration_fraction: 0.1, algo.exploration_final_eps: 0.02}
      "linear-0.16": {algo.exploration_decay: null, algo.exploration_fraction: 0.16, algo.exploration_final_eps: 0.04}
  policy.net_arch:
    type: categorical
    choices: {"64-64": [64, 64], "256-256": [256, 256], "512-256-64": [512, 256, 64]}
  train_freq:
    type: categorical
    choices:
      "1x1": {algo.train_freq: 1, algo.gradient_steps: 1}
      "4x2": {algo.train_freq: 4, algo.gradient_steps: 2}
      "4x4": {algo.train_freq: 4, algo.gradient_steps: 4}
      "64x32": {algo.train_freq: 64, algo.gradient_steps: 32}
      "64x64": {algo.train_freq: 64, algo.gradient_steps: 64}
      "256x128": {algo.train_freq: 256, algo.gradient_steps: 128}
  algo.target_update_interval:
    type: categorical
    choices: {episode: episode, "1": 1, "10": 10, "100": 100, "1000": 1000}
  objective:
    type: categorical
    choices:
      paper: {algo.loss: keras_mse, algo.max_grad_norm: null, env.terminal_reward: -100}
      sb3: {algo.loss: huber, algo.max_grad_norm: 10, env.terminal_reward: null}
