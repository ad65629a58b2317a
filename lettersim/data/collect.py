"""Compatibility alias of ``lettersim.collect`` (notebook 03 imports it from here).

Collection drives teleoperation (``lettersim.operator``), which sits above ``lettersim.data``;
the code lives in ``lettersim.collect``. New code should import from there.
"""

from lettersim.collect import PAPER_HEIGHTS_MM, collect

__all__ = ["collect", "PAPER_HEIGHTS_MM"]
