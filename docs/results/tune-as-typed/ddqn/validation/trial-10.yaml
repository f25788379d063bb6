description: Double DQN, 4-512-256-64-2, Adam lr 1e-3, hard target update per episode,
  100 episodes
method: ddqn
paper_score: 500.0
group: paper
estimate_s: 35
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch:
  - 256
  - 256
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95
    eps: 0.01
algo:
  target_update_interval: 10
  tau: 0.99
  learning_rate: 0.0004089462097108729
  gamma: 0.959822195515968
  buffer_size: 50000
  learning_starts: 597
  batch_size: 32
  train_freq: 4
  gradient_steps: 2
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
budget:
  timesteps: 25000
  stop_score: null
  eval_stop:
    every: 1000
    episodes: 10
    score: 500
    consecutive: 3
    keep_best: true
  episodes: null
test:
  episodes: 100
  batch: 10
provenance:
  source: SPEC.md row ddqn-v2
