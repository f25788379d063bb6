"""A reproducible harness for the paper's CartPole comparison, as a thin layer over Stable-Baselines3."""

__version__ = "0.1.0"
