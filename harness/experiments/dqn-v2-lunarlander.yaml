# The paper's second DQN architecture (SPEC.md: row dqn-v2).
# On LunarLander-v3: the same settings, the task's own rewards, the budget adapted.
description: DQN, no target network, 512-256-128-64-32 hidden, Adam lr 2.5e-4 eps 0.01, on LunarLander-v3
method: dqn                 # no target network: Y = r + gamma * max_a Q(s', a) (target_mode online)
paper_score: null
group: paper        # the paper's method and settings; only the budget is the task's
estimate_s: 170          # seconds a run on one torch thread of a 2-core CPU
env:
  id: LunarLander-v3
  terminal_reward: null       # the paper's shaping is CartPole's; LunarLander-v3 keeps its own rewards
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
  timesteps: 100000          # adapted: rl-zoo3's DQN budget on LunarLander-v3, the same for the paper's
                              # four methods, with no stop rule (CartPole's episode budget and its
                              # stop at a 500-step episode have no meaning here)
test:
  episodes: 100
provenance:
  source: "SPEC.md row dqn-v2, on LunarLander-v3 with the budget adapted"
