# The paper's DQN with its "initial" settings (SPEC.md: DQN family shared settings, row dqn-initial).
description: DQN, no target network, 4-512-256-64-2, RMSprop, 100 episodes
method: dqn                 # no target network: Y = r + gamma * max_a Q(s', a) (target_mode online)
paper_score: 113.54
group: paper
estimate_s: 25          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: -100       # on the terminating step only; truncation at 500 keeps +1 and bootstraps
policy:
  net_arch: [512, 256, 64]
  activation: relu
  init: he_uniform            # Keras he_uniform weights, zero biases (output layer too)
  optimizer: rmsprop
  optimizer_kwargs: {alpha: 0.95, eps: 0.01}   # torch's alpha is Keras's rho; momentum 0
algo:
  learning_rate: 2.5e-4
  gamma: 0.95
  buffer_size: 2000           # FIFO replay memory
  learning_starts: 999        # SB3 trains once num_timesteps > learning_starts: first step with 1000 stored
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse            # Keras MSE on the 2-wide target vector: mean (Q(s,a) - y)^2 / 2
  max_grad_norm: null         # no gradient clipping
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999    # epsilon *= 0.999 per gradient step
budget:
  episodes: 100
  stop_score: 500             # training stops at the first episode that scores 500
test:
  episodes: 100
provenance:
  source: "SPEC.md row dqn-initial and the DQN family's shared settings"
