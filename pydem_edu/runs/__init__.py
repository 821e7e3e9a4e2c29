"""Runs: a prepared scenario taken to its outputs (files, figures), one run or a table of them.

A driver goes here; the set-up it runs goes in :mod:`pydem_edu.scenarios`.  ``driver`` is the
loop every kind's run shares after release (observers, stop rules, Ctrl-C checkpoint and
resume); ``rest`` the at-rest rule; ``outputs`` the files every run writes (log line, frames,
final state, VTK, machine metadata); ``failure`` what a failed run leaves.  One driver per kind:
``avalanche`` (Figure 2 and profiles), ``chute``, ``repose`` (heaps, studies, the phi_m
calibration), ``demo``; and the tables: ``table2``, ``table2_ensemble``, ``section4``.
"""
