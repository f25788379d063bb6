description: pixel-ppo with the trunk in bf16 (channels_last) and 4.5e5 steps
method: sb3-ppo
paper_score: null
group: comparison
estimate_s: 900           # seconds a run, 2 torch threads, this 2-core machine
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: pixels
  renderer: fast
  downsample: 8               # 30 x 75
  frame_stack: 4              # oldest to newest on the channel axis
  n_envs: 16
policy:
  extractor: keypoints
  extractor_kwargs: {precision: bf16}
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
  eval_stop: {every: 10000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
test:
  episodes: 100
  batch: 25                   # 25 test episodes side by side
