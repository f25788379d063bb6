# The paper's PPO (SPEC.md: section PPO), after the keras.io PPO example it follows.
# On Acrobot-v1: the same settings, the task's own rewards, the budget adapted.
description: PPO, separate 64-64 tanh actor and critic, two Adams, 80/80 full-batch iterations, on Acrobot-v1
method: ppo
paper_score: null
group: paper        # the paper's method and settings; only the budget is the task's
estimate_s: 60          # seconds a run on one torch thread of a 2-core CPU
env:
  id: Acrobot-v1
  terminal_reward: null       # the paper's shaping is CartPole's; Acrobot-v1 keeps its own rewards
policy:
  net_arch: {pi: [64, 64], vf: [64, 64]}   # two separate networks (no shared layers)
  activation: tanh
  init: glorot_uniform        # Keras Dense default, zero biases
  optimizer: adam
  optimizer_kwargs: {eps: 1.0e-7}          # Keras's Adam epsilon (SB3's PPO default is 1e-5)
algo:
  learning_rate: 3.0e-4       # the actor's Adam
  vf_learning_rate: 1.0e-3    # the critic's Adam
  n_steps: 400                # steps per epoch (rollout)
  gamma: 0.99
  gae_lambda: 0.97
  normalize_advantage: true   # over the whole rollout, as the reference code
  clip_range: 0.2
  n_epochs: 80                # actor iterations per epoch, full batch
  target_kl: 0.01             # actor iterations stop once approx KL > 1.5 * 0.01
  vf_n_epochs: 80             # critic iterations per epoch, always all of them
  ent_coef: 0.0               # no entropy bonus
budget:
  timesteps: 100000          # adapted: rl-zoo3's DQN budget on Acrobot-v1, the same for the paper's
                              # four methods, with no stop rule (CartPole's episode budget and its
                              # stop at a 500-step episode have no meaning here)
test:
  episodes: 100
provenance:
  source: "SPEC.md section PPO, after the keras.io PPO example it follows, on Acrobot-v1 with the budget adapted"
