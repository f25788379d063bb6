# rl-zoo3's DQN settings for CartPole-v1 (harness/experiments/dqn-zoo.yaml) on the harness's Double DQN,
# in studies/ddqn-wide.yaml's terms: the study's first trial (--enqueue docs/studies/ddqn-wide/zoo-like.yaml).
description: rl-zoo3's DQN settings as a Double DQN (ddqn-wide's enqueued first trial)
method: ddqn
group: tuned
env: {id: CartPole-v1, terminal_reward: null}
policy:
  net_arch: [256, 256]
  activation: relu
  optimizer: adam
  optimizer_kwargs: {eps: 1.0e-7}
algo:
  target_update_interval: 10
  tau: 1.0
  learning_rate: 2.3e-3
  gamma: 0.99
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 64
  train_freq: 256
  gradient_steps: 128
  loss: huber
  max_grad_norm: 10
  exploration_decay: null
  exploration_fraction: 0.16
  exploration_final_eps: 0.04
budget:
  timesteps: 25000
test:
  episodes: 100
