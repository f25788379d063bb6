# SB3 PPO with a CNN policy on stacked binarised frames (not in the paper).
# Frames are the paper's binarised CartPole render (SPEC.md, "Pixel observations") subsampled to
# 60 x 150 (downsample 4 from the 400 x 600 render), 4 frames stacked so that velocities are visible.
description: SB3 PPO, NatureCNN on 4 stacked 60x150 binarised frames, 8 envs, 5e5 steps
method: sb3-ppo
paper_score: null
group: extra               # kept for reference, not in the default matrix: python -m harness.reproduce --only cnn-ppo
estimate_s: 3100          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: pixels
  downsample: 4               # 60 x 150
  frame_stack: 4              # oldest to newest on the channel axis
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
  timesteps: 500000
test:
  episodes: 100
  batch: 25                   # 25 test episodes side by side: one forward a step reads the weights once
provenance:
  source: >-
    rl-zoo3's Atari PPO (n_steps 128, 4 epochs, batch 256) with CartPole's horizon (gamma 0.99, GAE 0.95) and
    the paper's PPO reward (0 on termination)
  measured: >-
    seed 0 on 2 threads alone: test 220.6 in 50 min; 8 frames x 3e5 steps test 161.5 and 4 frames x 2e5 steps
    105.7 (learning per step is the same, the budget decides)
  note: "A pixel PPO on NatureCNN, kept for reference outside the default matrix."
