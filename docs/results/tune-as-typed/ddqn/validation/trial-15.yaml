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
  target_update_interval: 100
  tau: 1.0
  learning_rate: 0.0006481339682991501
  gamma: 0.9951857061717467
  buffer_size: 50000
  learning_starts: 620
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.04
  exploration_decay: null
  exploration_fraction: 0.16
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
