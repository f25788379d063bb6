description: prototype pixel PPO
method: sb3-ppo
paper_score: null
group: comparison
estimate_s: 900
env:
  id: CartPole-v1
  terminal_reward: 0
  observation: pixels
  renderer: fast
  downsample: 4
  frame_stack: 4
  n_envs: 16
policy:
  extractor: keypoints
  extractor_kwargs: {stride: 4}
  net_arch: [64, 64]
algo:
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_1e-3
  clip_range: lin_0.2
  gamma: 0.98
  gae_lambda: 0.8
  ent_coef: 0.0
  vf_coef: 0.5
budget:
  timesteps: 250000
  eval_stop: {every: 10000, episodes: 10, score: 500, consecutive: 3, keep_best: true}
test:
  episodes: 100
  batch: 25
