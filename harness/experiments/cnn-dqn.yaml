# The paper's CNN DQN (SPEC.md: row cnn-dqn, "Pixel observations", and the DQN family's shared
# settings): one binarised 120 x 300 frame per observation, no target network, MSE, RMSprop.
description: CNN DQN on single 120x300 binarised frames, the paper's 134M-parameter CNN, 100 episodes
method: dqn                 # no target network: Y = r + gamma * max_a Q(s', a) (target_mode online)
paper_score: 9.31
group: paper
estimate_s: 2000          # seconds a run on one torch thread of a 2-core CPU (training takes 1502-2004 s)
env:
  id: CartPole-v1
  terminal_reward: -100       # on the terminating step only; truncation at 500 keeps +1 and bootstraps
  observation: pixels         # render, drop the top 160 rows, every 2nd row and column, white -> 1
  downsample: 2               # 120 x 300
  frame_stack: 1              # the paper fed one frame: no velocities
policy:
  extractor: paper            # conv 64 3x3, maxpool 2, conv 128 3x3, maxpool 2, flatten (261,632)
  extractor_kwargs:
    background: 1.0           # speed only: the trunk computed near drawn pixels, white's value elsewhere
                              # (the same function: values and gradients to fp32 rounding)
  net_arch: [512, 64]         # dense 512 ReLU, dense 64 ReLU, then 2 linear outputs
  activation: relu
  init: he_uniform            # the shared settings' Keras he_uniform weights, zero biases
  optimizer: rmsprop
  optimizer_kwargs:
    alpha: 0.95               # torch's alpha is Keras's rho; momentum 0
    eps: 0.01
    fuse_large: true          # speed only: the 134M-weight layer's update in one compiled pass
                              # (torch's RMSprop to fp32 rounding; eager chunks where compile can't run)
algo:
  learning_rate: 2.5e-4
  gamma: 0.95
  buffer_size: 2000           # FIFO replay memory
  learning_starts: 999        # first gradient step with 1000 stored transitions
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  loss: keras_mse            # Keras MSE on the 2-wide target vector: mean (Q(s,a) - y)^2 / 2
  max_grad_norm: null         # no gradient clipping
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  exploration_decay: 0.999    # epsilon *= 0.999 per gradient step
  precision: fp32             # the background trunk leaves bf16 autocast little to speed up (bench_pixels)
budget:
  episodes: 100
  stop_score: 500
test:
  episodes: 100
  batch: 25                   # 25 test episodes side by side: one forward a step reads the weights once
provenance:
  source: "SPEC.md row cnn-dqn, \"Pixel observations\" and the DQN family's shared settings"
