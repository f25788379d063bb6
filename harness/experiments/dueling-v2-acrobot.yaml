# The paper's Dueling Double DQN with the v2 settings of its best Double DQN (SPEC.md: rows
# dueling-initial and ddqn-v2): the comparison of ddqn-v2 with this row is the head alone.
# On Acrobot-v1: the same settings, the task's own rewards, the budget adapted.
description: Dueling Double DQN (V and A heads), ddqn-v2's settings, 512-256-64 hidden, Adam lr 1e-3, hard target update per episode, on Acrobot-v1
method: dueling-ddqn        # ddqn-v2's settings with Q = V + A - mean(A): only the head differs
paper_score: null
group: paper        # the paper's method and settings; only the budget is the task's
estimate_s: 160          # seconds a run on one torch thread of a 2-core CPU
env:
  id: Acrobot-v1
  terminal_reward: null       # the paper's shaping is CartPole's; Acrobot-v1 keeps its own rewards
policy:
  net_arch: [512, 256, 64]
  activation: relu
  init: he_uniform
  optimizer: adam
  # SPEC gives lr 1e-3, beta1 0.9, beta2 0.999, no AMSGrad; eps is Keras's default 1e-7 (torch's is 1e-8).
  optimizer_kwargs: {betas: [0.9, 0.999], eps: 1.0e-7, amsgrad: false}
algo:
  target_update_interval: episode
  tau: 1.0
  learning_rate: 1.0e-3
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
  timesteps: 100000          # adapted: rl-zoo3's DQN budget on Acrobot-v1, the same for the paper's
                              # four methods, with no stop rule (CartPole's episode budget and its
                              # stop at a 500-step episode have no meaning here)
test:
  episodes: 100
provenance:
  source: "SPEC.md rows dueling-initial (the head) and ddqn-v2 (the settings), on Acrobot-v1 with the budget adapted"
