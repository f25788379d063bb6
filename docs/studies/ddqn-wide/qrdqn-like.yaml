# qrdqn-tuned's settings (harness/experiments/qrdqn-tuned.yaml, the quantiles aside) on the harness's Double DQN,
# in studies/ddqn-wide.yaml's terms: the study's second trial (--enqueue docs/studies/ddqn-wide/qrdqn-like.yaml).
description: qrdqn-tuned's settings as a Double DQN (ddqn-wide's second enqueued trial)
method: ddqn
group: tuned
env: {id: CartPole-v1, terminal_reward: null}
policy:
  net_arch: [256, 256]
  activation: relu
  optimizer: adam
  optimizer_kwargs: {eps: 1.0e-7}
algo:
  target_update_interval: 1
  tau: 1.0
  learning_rate: 9.5e-4
  gamma: 0.992
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 64
  train_freq: 64
  gradient_steps: 64
  loss: huber
  max_grad_norm: 10
  exploration_decay: null
  exploration_fraction: 0.16
  exploration_final_eps: 0.04
budget:
  timesteps: 25000
test:
  episodes: 100
