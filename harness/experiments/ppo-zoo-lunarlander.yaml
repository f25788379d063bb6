# RL Baselines3 Zoo's tuned PPO for LunarLander-v2, copied as data.
description: rl-zoo3's SB3 PPO on LunarLander-v3 (16 envs, 1e6 steps, n_steps 1024, ent_coef 0.01)
method: sb3-ppo
paper_score: null
group: zoo
estimate_s: 250          # seconds a run on one torch thread of a 2-core CPU
env:
  id: LunarLander-v3
  terminal_reward: null
  n_envs: 16
algo:
  n_steps: 1024
  batch_size: 64
  gae_lambda: 0.98
  gamma: 0.999
  n_epochs: 4
  ent_coef: 0.01
budget:
  timesteps: 1000000
test:
  episodes: 100
provenance:
  source: "rl-zoo3 (DLR-RM/rl-baselines3-zoo) hyperparams/ppo.yml, key LunarLander-v2"
  benchmark: "rl-zoo3 benchmark.md, ppo LunarLander-v2: 242.119 +- 31.823 (one trained agent)"
  note: "gymnasium 1.x registers LunarLander-v3 only (v2 with its bugs fixed); the zoo's key is v2."
