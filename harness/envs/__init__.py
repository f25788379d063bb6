"""Environments: CartPole with the paper's shaping and vectorised envs (make), pixel observations
(pixels, fast_render), state CartPole in arrays (cartpole_batch) and greedy episodes on held-out
seeds (episodes).
"""
