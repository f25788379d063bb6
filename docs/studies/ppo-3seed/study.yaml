# The paper's PPO: both learning rates, steps per epoch, gamma, lambda, clip, iterations, target_kl.
method: ppo
base: ppo
zoo: ppo-zoo  # the zoo row the tuned row is compared with
trial:
  # Three evaluations in a row of 10 greedy episodes at 500 stop a trial; a run that never stops keeps
  # its best-evaluated parameters.
  budget:
    timesteps: 40000
    eval_stop: {every: 2000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
  eval_every: 4000
  eval_episodes: 5
  # 3 training seeds a trial (100000-100002), scored by the worst: one lucky seed no longer carries a
  # configuration (the 1-seed studies of 2026-12-12 picked rows that solved 1-2 of 5 new seeds).
  seeds: 3
  aggregate: worst
pruner: {n_startup_trials: 5, n_warmup_steps: 2}
space:
  algo.learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
  algo.vf_learning_rate: {type: float, low: 3.0e-4, high: 3.0e-3, log: true}
  algo.n_steps: {type: categorical, choices: [200, 400, 800, 1600]}
  algo.gamma: {type: float, low: 0.95, high: 0.999}
  algo.gae_lambda: {type: float, low: 0.8, high: 0.99}
  algo.clip_range: {type: float, low: 0.1, high: 0.3}
  algo.n_epochs: {type: int, low: 10, high: 80, log: true}
  algo.vf_n_epochs: {type: int, low: 10, high: 80, log: true}
  algo.target_kl: {type: float, low: 0.005, high: 0.05, log: true}
