"""sb3-contrib's TRPO on the harness's lean rollout path: :class:`LeanTRPO`, in SB3's per-algorithm layout."""

from custom_policies.trpo.trpo import LeanTRPO

__all__ = ["LeanTRPO"]
