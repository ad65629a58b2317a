"""Demonstrations and datasets."""

from lettersim.data.demo import CHANNELS, Demo

__all__ = ["CHANNELS", "Demo"]
