# The paper's Double DQN with its "initial" settings (SPEC.md: shared settings, row ddqn-initial).
description: Double DQN, hard target update per episode, 4-512-256-64-2, RMSprop, 100 episodes
method: ddqn                # Double DQN: Y = r + gamma * Q'(s', argmax_a Q(s', a)) (target_mode double)
paper_score: 102.6
group: paper
estimate_s: 30          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch: [512, 256, 64]
  activation: relu
  init: he_uniform
  optimizer: rmsprop
  optimizer_kwargs: {alpha: 0.95, eps: 0.01}
algo:
  target_update_interval: episode
  tau: 1.0                    # theta' <- (1 - tau) theta' + tau theta: a hard update
  learning_rate: 2.5e-4
  gamma: 0.95
  buffer_size: 2000
  learning_starts: 999        # first gradient step with 1000 transitions stored
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse            # Keras MSE on the 2-wide target vector: mean (Q(s,a) - y)^2 / 2
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
budget:
  episodes: 100
  stop_score: 500
test:
  episodes: 100
provenance:
  source: "SPEC.md row ddqn-initial and the DQN family's shared settings"
