# SB3 PPO with a CNN policy on stacked binarised frames: the pixel agent that should learn.
# Not in the paper. Frames are the paper's binarised CartPole render (SPEC.md, "Pixel observations")
# subsampled to 60 x 150 (downsample 4 from the 400 x 600 render), 8 frames stacked so that
# velocities are visible (the pole tip moves about 0.3 px per step at this resolution). Seed 0:
# test 161.5; a 4-frame, 2e5-step run: 105.7, with about the same learning per step. Settings follow
# rl-zoo3's Atari PPO (n_steps 128, 4 epochs, batch 256) with CartPole's horizon (gamma 0.99,
# GAE 0.95) and the paper's PPO reward (0 on termination).
description: SB3 PPO, NatureCNN on 8 stacked 60x150 binarised frames, 8 envs, 3e5 steps
method: sb3-ppo
paper_score: null
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: pixels
  downsample: 4               # 60 x 150
  frame_stack: 8              # oldest to newest on the channel axis
  n_envs: 8
policy:
  extractor: nature           # SB3's NatureCNN: 8x8/4, 4x4/2, 3x3/1 convolutions, dense 512
  net_arch: []                # actor and critic heads straight on the CNN features, as SB3's CnnPolicy
algo:
  n_steps: 128
  batch_size: 256
  n_epochs: 4
  learning_rate: lin_5e-4
  clip_range: lin_0.2
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
budget:
  timesteps: 300000
test:
  episodes: 100
