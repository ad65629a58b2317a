"""The studies: questions about the models asked over training seeds x evaluation seeds x heights.

- ``verdicts``: the rules (writes / fails / neither, the permutation test's threshold).
- ``protocol``: train every model per training seed, let each write at every height x evaluation
  seed, pool with Wilson intervals.
- ``claims`` (the paper's C1-C6), ``benchmark`` (the successors), ``conditions`` (device x operator
  x input noise), ``extrapolation`` (how far a height lies outside the trained poses), ``recipes``
  (a training recipe against the shipped one), ``sweep`` (the sampling-period grid).
- ``results`` (the README's generated section), ``reproduce`` (every stage).

Each study is a module; import what you need from it (``from lettersim.studies.protocol import
Protocol``). Studies import the library and ``verdicts`` / ``protocol``, never another study's
private names; the library imports no study.
"""
