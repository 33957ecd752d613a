"""Goods-to-person env (TA-RWARE dynamics): array core ``GtpEnv``; see ``env.py``."""

from warehouse.envs.gtp.env import GtpEnv

__all__ = ["GtpEnv"]
