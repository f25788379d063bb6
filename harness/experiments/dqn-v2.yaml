# The paper's second DQN architecture (SPEC.md: row dqn-v2).
description: DQN, no target network, 4-512-256-128-64-32-2, Adam lr 2.5e-4 eps 0.01, 1000 episodes
method: dqn                 # no target network: Y = r + gamma * max_a Q(s', a) (target_mode online)
paper_score: 137.41
group: paper
estimate_s: 90          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: -100
policy:
  net_arch: [512, 256, 128, 64, 32]
  activation: relu
  init: he_uniform
  optimizer: adam
  optimizer_kwargs: {eps: 0.01}   # betas 0.9, 0.999 (Keras and torch defaults)
algo:
  learning_rate: 2.5e-4
  gamma: 0.95
  buffer_size: 2000
  learning_starts: 999
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse            # Keras MSE on the 2-wide target vector: mean (Q(s,a) - y)^2 / 2
  max_grad_norm: null
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999
budget:
  episodes: 1000
  stop_score: 500             # the paper stopped at about episode 160
test:
  episodes: 100
provenance:
  source: "SPEC.md row dqn-v2"
