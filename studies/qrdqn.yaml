# sb3-contrib QR-DQN around rl-zoo3's tuned CartPole settings.
method: qrdqn
base: qrdqn-zoo
zoo: qrdqn-zoo  # the zoo row the tuned row is compared with
enqueue: [qrdqn-tuned]  # tried first: the validated configuration this recipe found
trial:
  # Half the zoo row's 50,000 steps, stopped by the validated rule (three evaluations in a row of 10
  # greedy episodes at 500); a run that never stops keeps its best-evaluated parameters.
  budget:
    timesteps: 25000
    eval_stop: {every: 1000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
  eval_every: 2500            # 10 evaluations per trial: the median pruner has steps to act on
  eval_episodes: 5
  test: {batch: 10}           # the evaluations' episodes side by side, one predict a step
  # 3 training seeds a trial (100000-100002), scored by the worst: one lucky seed no longer carries a
  # configuration (1-seed studies picked rows that solved 1-2 of 5 new seeds).
  seeds: 3
  aggregate: worst
pruner: {n_startup_trials: 5, n_warmup_steps: 2}
space:
  algo.learning_rate: {type: float, low: 3.0e-4, high: 5.0e-3, log: true}
  algo.gamma: {type: float, low: 0.95, high: 0.999}
  algo.batch_size: {type: categorical, choices: [32, 64, 128]}
  algo.target_update_interval: {type: categorical, choices: [1, 10, 100, 1000]}
  algo.exploration_fraction: {type: float, low: 0.05, high: 0.3}
  algo.exploration_final_eps: {type: float, low: 0.01, high: 0.1}
  policy.n_quantiles: {type: categorical, choices: [10, 25, 50]}
  train_freq:
    type: categorical
    choices:
      "256x128": {algo.train_freq: 256, algo.gradient_steps: 128}
      "64x64": {algo.train_freq: 64, algo.gradient_steps: 64}
      "4x1": {algo.train_freq: 4, algo.gradient_steps: 1}
