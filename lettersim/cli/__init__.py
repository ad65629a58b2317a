"""The command line's commands, one module per group: ``library`` (sysid, collect, train, evaluate,
score, bench, export, course, reproduce) and ``study`` (the studies). ``lettersim.__main__`` imports
a group only when one of its commands runs, so ``--help`` starts without torch or MuJoCo."""
