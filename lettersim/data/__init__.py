"""Demonstrations and datasets: collecting, storing, resampling, normalising."""

from lettersim.data.dataset import Dataset, DatasetError
from lettersim.data.demo import CHANNELS, Demo
from lettersim.data.export import export_lerobot
from lettersim.data.preprocess import MinMax, band_split, g_low_rad_s, resample

__all__ = [
    "CHANNELS",
    "Dataset",
    "DatasetError",
    "Demo",
    "MinMax",
    "band_split",
    "export_lerobot",
    "g_low_rad_s",
    "resample",
]
