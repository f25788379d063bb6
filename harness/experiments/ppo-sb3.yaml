# Plain SB3 PPO with the paper's PPO settings mapped as closely as SB3 allows.
# Not mappable in SB3's PPO, so this row differs from `ppo` in exactly these ways:
#  - one Adam for actor and critic together (SB3 optimises policy + vf_coef * value loss in one step),
#    so a single learning rate (the actor's 3e-4) instead of 3e-4 / 1e-3;
#  - the KL early stop ends the whole update, critic included (the paper's critic always runs 80);
#    SB3 also measures KL before each step with the (ratio - 1) - log(ratio) estimator;
#  - value targets are SB3's TD(lambda) returns, not the discounted reward-to-go;
#  - gradient-norm clipping at max_grad_norm (set very large here to switch it off in effect);
#  - SB3's orthogonal init instead of Keras glorot_uniform; Adam eps 1e-7 is mapped.
description: SB3 PPO with the paper's settings mapped (one optimizer, joint KL stop, TD(lambda) targets)
method: sb3-ppo
paper_score: null
group: comparison
estimate_s: 45          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: 0
policy:
  net_arch: {pi: [64, 64], vf: [64, 64]}
  activation: tanh
  optimizer: adam
  optimizer_kwargs: {eps: 1.0e-7}
algo:
  learning_rate: 3.0e-4
  n_steps: 400
  batch_size: 400             # full batch
  n_epochs: 80
  gamma: 0.99
  gae_lambda: 0.97
  clip_range: 0.2
  normalize_advantage: true
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 1.0e+6
  target_kl: 0.01
budget:
  timesteps: 40000
test:
  episodes: 100
