# The pixel agent: SB3 PPO on 4 stacked binarised frames drawn by the fast renderer (not in the paper).
# Frames: the paper's binarised CartPole render (SPEC.md, "Pixel observations"), every 8th pixel of
# the 400 x 600 render (30 x 75), drawn from the state by harness.envs.fast_render: pixel for pixel
# pygame's frames, at ~60x the frames/s. Its test is also played on pygame's frames (test-pygame.json;
# harness.evaluate --renderer pygame).
description: SB3 PPO, keypoint CNN on 4 stacked 30x75 binarised frames (fast renderer), 16 envs
method: sb3-ppo
paper_score: null
group: comparison
estimate_s: 720           # seconds a run on 2 torch threads of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: pixels
  renderer: fast
  downsample: 8               # 30 x 75
  frame_stack: 4              # oldest to newest on the channel axis
  n_envs: 16
policy:
  # KeypointCNN (custom_policies/extractors.py): a small CNN over the stacked frames and a spatial
  # soft-argmax, so that the features are where things are; actor and critic share it (separate trunks
  # learned nothing in 50k steps). Its maps are computed only where the frames have something drawn
  # (KeypointCNN's window, the same function), so 15 minutes train 4.5e5 steps instead of 2.8e5.
  extractor: keypoints        # conv 16 3x3/2, conv 32 3x3, spatial soft-argmax: 64 features
  net_arch: [64, 64]
algo:
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_1e-3
  clip_range: lin_0.2
  gamma: 0.98
  gae_lambda: 0.8
  ent_coef: 0.01
  vf_coef: 0.5
budget:
  timesteps: 450000
  # Stops after three evaluations in a row of 10 greedy episodes at 500, else keeps its best-evaluated
  # parameters; an evaluation that would be the best first plays 30 more episodes and competes with its
  # 40-episode mean (confirm: the best of 45 noisy 10-episode means is biased up; without it, seed 0 kept
  # a 489.8 that tested 393.81).
  eval_stop: {every: 10000, episodes: 10, score: 500, consecutive: 3, keep_best: true, confirm: 30}
test:
  episodes: 100
  batch: 25                   # 25 test episodes side by side
provenance:
  source: >-
    rl-zoo3 hyperparams/ppo.yml CartPole-v1 (gamma 0.98, GAE 0.8, lr lin_1e-3, clip lin_0.2) with 16 envs x 32
    steps and 10 epochs of batch 256 (zoo: 8 x 32, 20 epochs), and the paper's PPO reward (0 on termination)
