"""rlff: on-policy reinforcement learning from failure under sparse rewards."""

__version__ = "0.1.0"
