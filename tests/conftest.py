import os

os.environ.setdefault("LETTERSIM_FAST", "1")
