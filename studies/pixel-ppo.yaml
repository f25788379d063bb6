# The pixel agent (pixel-ppo): PPO on 4 stacked 30x75 fast-renderer frames. A trial is one run of
# the row's own budget (4.5e5 steps, about 12 min on 2 threads), so a study costs hours: run it in
# the background with --storage docs/studies/pixel-ppo/journal.log, and resume it when stopped.
# The space is what moves the row most in exploratory runs: the entropy bonus, the learning rate and
# the size and reuse of each update.
method: sb3-ppo
base: pixel-ppo
trial:
  budget:
    timesteps: 450000
    eval_stop: {every: 10000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
  eval_every: 20000
  eval_episodes: 10
  test: {batch: 10}
pruner: {n_startup_trials: 3, n_warmup_steps: 3}
space:
  algo.learning_rate: {type: float, low: 2.0e-4, high: 2.0e-3, log: true}
  algo.ent_coef: {type: float, low: 1.0e-3, high: 3.0e-2, log: true}
  algo.clip_range: {type: float, low: 0.1, high: 0.3}
  algo.n_epochs: {type: int, low: 4, high: 16}
  algo.gae_lambda: {type: float, low: 0.8, high: 0.95}
  rollout:
    type: categorical
    choices:
      "16x32": {env.n_envs: 16, algo.n_steps: 32}
      "16x64": {env.n_envs: 16, algo.n_steps: 64}
      "32x32": {env.n_envs: 32, algo.n_steps: 32}
