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
  - 64
  - 64
  activation: relu
  init: he_uniform
  optimizer: adam
  optimizer_kwargs:
    eps: 1.0e-07
algo:
  target_update_interval: episode
  tau: 0.9
  learning_rate: 0.0029122461553776394
  gamma: 0.9792245600078638
  buffer_size: 10000
  learning_starts: 675
  batch_size: 64
  train_freq: 64
  gradient_steps: 64
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.02
  exploration_decay: null
  exploration_fraction: 0.1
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
