"""Read an exported dataset with LeRobot's own ``LeRobotDataset`` and print what it saw as one JSON line.

Run by tests/test_export.py in the LeRobot environment (requirements-lerobot.txt), not collected by
pytest: ``python tests/lerobot_read.py DATASET_ROOT INDEX [INDEX ...]``. Imports only LeRobot.
"""

from __future__ import annotations

import json
import sys
from importlib.metadata import version


def read(root: str, indices: list[int]) -> dict:
    """LeRobot's view of the dataset at ``root``: its size, and the frames at ``indices``."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/lettersim", root=root)
    frames = []
    for i in indices:
        item = ds[i]
        frames.append({k: (v if isinstance(v, str) else v.tolist()) for k, v in item.items()})
    return {
        "lerobot": version("lerobot"),
        "torch": version("torch"),
        "len": len(ds),
        "num_episodes": ds.num_episodes,
        "fps": ds.fps,
        "features": sorted(ds.features),
        "frames": frames,
    }


if __name__ == "__main__":
    print(json.dumps(read(sys.argv[1], [int(i) for i in sys.argv[2:]])))
