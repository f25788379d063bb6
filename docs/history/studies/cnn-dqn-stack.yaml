# The pixel Double DQN (cnn-dqn-stack). Each trial costs minutes on a 2-core CPU (rendering alone is
# ~2 ms a frame), so the budget is small and the space is the few knobs that matter most for pixel
# DQN: learning rate, target update period, replay ratio, exploration and the frame stack.
method: ddqn
base: cnn-dqn-stack
trial:
  budget: {timesteps: 50000, eval_stop: {every: 5000, episodes: 5, score: 500}}
  eval_every: 5000            # 10 evaluations per trial
  eval_episodes: 5
pruner: {n_startup_trials: 3, n_warmup_steps: 3}
space:
  algo.learning_rate: {type: float, low: 3.0e-5, high: 1.0e-3, log: true}
  algo.target_update_interval: {type: categorical, choices: [500, 1000, 4000]}
  algo.gamma: {type: categorical, choices: [0.98, 0.99, 0.995]}
  algo.exploration_fraction: {type: float, low: 0.05, high: 0.3}
  algo.batch_size: {type: categorical, choices: [32, 64]}
  replay:
    type: categorical
    choices:
      "1 step / 4 transitions": {algo.train_freq: 1, algo.gradient_steps: 1}
      "1 step / 8 transitions": {algo.train_freq: 2, algo.gradient_steps: 1}
      "2 steps / 4 transitions": {algo.train_freq: 1, algo.gradient_steps: 2}
  env.frame_stack: {type: categorical, choices: [2, 4]}
