# Every trial of this study diverges: plain SGD with steps this large blows the network up to inf/NaN.
method: ddqn
base: ddqn-initial
trial:
  budget: {timesteps: 1200, stop_score: 500}
  eval_every: 300
  eval_episodes: 2
space:
  algo.learning_rate: {type: float, low: 10.0, high: 100.0, log: true}
  algo.learning_starts: {type: int, low: 100, high: 150}
  policy.net_arch: {type: categorical, choices: {"16": [16]}}
  optimizer:
    type: categorical
    choices: {sgd: {policy.optimizer: sgd, policy.optimizer_kwargs: {}}}
