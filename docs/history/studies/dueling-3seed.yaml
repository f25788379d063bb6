# Dueling Double DQN: the ddqn space on the dueling network (dueling-initial as the base).
method: dueling-ddqn
base: dueling-initial
zoo: dqn-zoo  # the zoo row the tuned row is compared with
trial:
  # Trials stop once three evaluations in a row of 10 greedy episodes average 500 (a validated stop,
  # unlike the paper's first-500-training-episode rule; bench/bench_stop_rule.py: a single such
  # evaluation stopped 1 of 5 dqn-zoo seeds on a policy that then tested 464.1, three in a row none).
  # A run that never stops keeps its best-evaluated parameters (keep_best), as SB3's EvalCallback
  # keeps best_model.
  budget:
    timesteps: 20000
    stop_score: null
    eval_stop: {every: 1000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
  eval_every: 2000            # 10 evaluations per trial: the median pruner has steps to act on
  eval_episodes: 5
  test: {batch: 10}           # the evaluations' episodes side by side, one predict a step
  # 3 training seeds a trial (100000-100002), scored by the worst: one lucky seed no longer carries a
  # configuration (1-seed studies picked rows that solved 1-2 of 5 new seeds).
  seeds: 3
  aggregate: worst
pruner: {n_startup_trials: 5, n_warmup_steps: 2}
space:
  algo.tau: {type: categorical, choices: [0.9, 0.99, 1.0]}
  optimizer:
    type: categorical
    choices:
      rmsprop: {policy.optimizer: rmsprop, policy.optimizer_kwargs: {alpha: 0.95, eps: 0.01}}
      adam: {policy.optimizer: adam, policy.optimizer_kwargs: {eps: 1.0e-7}}
      adam_amsgrad: {policy.optimizer: adam, policy.optimizer_kwargs: {eps: 1.0e-7, amsgrad: true}}
  algo.learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
  algo.gamma: {type: float, low: 0.9, high: 0.995}
  algo.batch_size: {type: categorical, choices: [32, 64, 128]}
  algo.buffer_size: {type: categorical, choices: [2000, 10000, 50000]}
  algo.learning_starts: {type: int, low: 200, high: 2000, log: true}
  algo.exploration_decay: {type: float, low: 0.99, high: 0.9995}
  policy.net_arch:
    type: categorical
    choices: {"64-64": [64, 64], "256-256": [256, 256], "512-256-64": [512, 256, 64]}
  train_freq:
    type: categorical
    choices:
      "1x1": {algo.train_freq: 1, algo.gradient_steps: 1}
      "4x4": {algo.train_freq: 4, algo.gradient_steps: 4}
      "16x8": {algo.train_freq: 16, algo.gradient_steps: 8}
  algo.target_update_interval:
    type: categorical
    choices: {episode: episode, "250": 250, "1000": 1000}
