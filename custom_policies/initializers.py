"""Weight initialisation schemes named as Keras names them (the paper's code was Keras)."""

from __future__ import annotations

from torch import nn

INIT_SCHEMES = ("sb3", "he_uniform", "glorot_uniform")


def init_weights(module: nn.Module, scheme: str) -> None:
    """Re-initialise every ``nn.Linear``/``nn.Conv2d`` below ``module`` in place, biases to zero.

    ``he_uniform`` is Keras's U(-sqrt(6/fan_in), +sqrt(6/fan_in)); ``glorot_uniform`` is
    U(-sqrt(6/(fan_in+fan_out)), +...). ``sb3`` leaves SB3's (torch's) defaults alone.
    """
    if scheme == "sb3":
        return
    if scheme not in INIT_SCHEMES:
        raise ValueError(f"unknown init scheme {scheme!r}; expected one of {INIT_SCHEMES}")
    for layer in module.modules():
        if isinstance(layer, (nn.Linear, nn.Conv2d)):
            if scheme == "he_uniform":
                nn.init.kaiming_uniform_(layer.weight, a=0.0, nonlinearity="relu")
            else:
                nn.init.xavier_uniform_(layer.weight)
            if layer.bias is not None:
                nn.init.zeros_(layer.bias)
