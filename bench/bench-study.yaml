# The study the tuning benchmark runs: ddqn's space on a 6,000-step budget (about 10 s a trial).
method: ddqn
base: ddqn-v2
trial:
  budget: {timesteps: 6000, stop_score: 500}
  eval_every: 600
  eval_episodes: 3
pruner: {n_startup_trials: 3, n_warmup_steps: 1}
space:
  optimizer:
    type: categorical
    choices:
      rmsprop: {policy.optimizer: rmsprop, policy.optimizer_kwargs: {alpha: 0.95, eps: 0.01}}
      adam: {policy.optimizer: adam, policy.optimizer_kwargs: {eps: 1.0e-7}}
  algo.learning_rate: {type: float, low: 1.0e-5, high: 3.0e-3, log: true}
  algo.learning_starts: {type: int, low: 200, high: 3000, log: true}
  policy.net_arch: {type: categorical, choices: {"64-64": [64, 64], "256-256": [256, 256]}}
