# The paper's PPO: both learning rates, the rollout, gamma, lambda, clip, iterations, target_kl.
# The rollout widens to vectorised envs (n_envs x n_steps per env; 1x400 is the paper's): SB3 collects
# from n_envs envs with one predict a step, so a rollout of the same size costs a fraction of the wall
# time (the 1x400 pick of study ppo-3seed trains 24 s a run, 0.94x ppo-zoo's).
method: ppo
base: ppo
zoo: ppo-zoo  # the zoo row the tuned row is compared with
enqueue: [ppo-tuned]  # tried first: the validated configuration this recipe found
trial:
  # Three evaluations in a row of 10 greedy episodes at 500 stop a trial; a run that never stops keeps
  # its best-evaluated parameters.
  budget:
    timesteps: 40000
    eval_stop: {every: 2000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
  eval_every: 4000
  eval_episodes: 5
  # The evaluations' 10 (or 5) episodes side by side, one predict a step (harness.envs.episodes).
  test: {batch: 10}
  # 3 training seeds a trial (100000-100002), scored by the worst: one lucky seed no longer carries a
  # configuration (1-seed studies picked rows that solved 1-2 of 5 new seeds).
  seeds: 3
  aggregate: worst
pruner: {n_startup_trials: 5, n_warmup_steps: 2}
space:
  algo.learning_rate: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
  algo.vf_learning_rate: {type: float, low: 3.0e-4, high: 3.0e-3, log: true}
  rollout:
    type: categorical
    choices:
      "1x400": {env.n_envs: 1, algo.n_steps: 400}
      "1x800": {env.n_envs: 1, algo.n_steps: 800}
      "4x100": {env.n_envs: 4, algo.n_steps: 100}
      "4x200": {env.n_envs: 4, algo.n_steps: 200}
      "8x50": {env.n_envs: 8, algo.n_steps: 50}
      "8x100": {env.n_envs: 8, algo.n_steps: 100}
      "8x200": {env.n_envs: 8, algo.n_steps: 200}
      "16x25": {env.n_envs: 16, algo.n_steps: 25}
      "16x50": {env.n_envs: 16, algo.n_steps: 50}
  algo.gamma: {type: float, low: 0.95, high: 0.999}
  algo.gae_lambda: {type: float, low: 0.8, high: 0.99}
  algo.clip_range: {type: float, low: 0.1, high: 0.3}
  algo.n_epochs: {type: int, low: 10, high: 80, log: true}
  algo.vf_n_epochs: {type: int, low: 10, high: 80, log: true}
  algo.target_kl: {type: float, low: 0.005, high: 0.05, log: true}
