# A pixel DQN meant to learn, from the same binarised frames as cnn-dqn (not in the paper).
# What it changes from cnn-dqn, and why:
# - 4 stacked frames (oldest to newest): velocities become visible, which one frame cannot show;
# - 60 x 150 frames (every 4th pixel of the 400 x 600 render; every 2nd of the paper's 120 x 300)
#   and SB3's NatureCNN (strided 8x8/4, 4x4/2, 3x3/1 convolutions, dense 512): ~1.7M parameters;
# - Double DQN with a target network updated every 1,000 env steps, Huber loss, Adam, gamma 0.99;
# - a 50,000-transition uint8 buffer that stores each frame stack once (optimize_memory_usage);
# - 4 envs, one gradient step per 4 transitions, SB3's linear epsilon schedule, 100,000 steps.
# Reward shaping is the DQN family's (-100 on termination), as for state observations.
description: Double DQN, NatureCNN on 4 stacked 60x150 binarised frames, 4 envs, 1e5 steps
method: ddqn                # Double DQN: Y = r + gamma * Q'(s', argmax_a Q(s', a)) (target_mode double)
paper_score: null
group: extra               # kept for reference, not in the default matrix: python -m harness.reproduce --only cnn-dqn-stack
estimate_s: 2100          # seconds a run on one torch thread of a 2-core CPU
env:
  id: CartPole-v1
  terminal_reward: -100
  observation: pixels
  downsample: 4               # 60 x 150
  frame_stack: 4
  n_envs: 4
policy:
  extractor: nature
  net_arch: []                # Q-values straight from NatureCNN's 512 features
  optimizer: adam
algo:
  learning_rate: 1.0e-4
  gamma: 0.99
  buffer_size: 50000
  optimize_memory_usage: true
  # SB3 needs the next line with the one above: the cut at 500 steps is then stored as terminal
  # (no bootstrap there), unlike the state experiments; it only concerns episodes that succeed.
  replay_buffer_kwargs: {handle_timeout_termination: false}
  learning_starts: 2000
  batch_size: 32
  train_freq: 1               # every vec-env step, i.e. every 4 transitions
  gradient_steps: 1
  target_update_interval: 1000
  tau: 1.0
  loss: huber
  max_grad_norm: 10
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.02
  exploration_fraction: 0.2
  precision: auto             # bf16 autocast for the CNN where the hardware has it
budget:
  timesteps: 100000
test:
  episodes: 100
  batch: 25                   # 25 test episodes side by side: one forward a step reads the weights once
