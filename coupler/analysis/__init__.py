"""Floc analysis of LAMMPS dump trajectories (paper section 4; docs/analysis.md).

``open_dumps`` reads dumps into an MDAnalysis Universe; ``find_flocs`` detects the flocs of
one frame; the MDAnalysis analyses ``FlocStatistics``, ``FlocTransitions``,
``BigFlocGrowth``, ``FlocAlignment`` and the one-pass ``FlocAnalysis`` compute the paper's
statistics; :mod:`.stages` holds the stage detection, fit and size distribution.
"""
from .alignment import FlocAlignment
from .collection import FlocAnalysis
from .dump import DumpFormatError, FlocDumpReader, open_dumps
from .flocs import Flocs, find_flocs
from .statistics import FlocFinder, FlocStatistics, frame_summary
from .transitions import BigFlocGrowth, FlocTransitions, classify, fractions

__all__ = ["BigFlocGrowth", "DumpFormatError", "FlocAlignment", "FlocAnalysis",
           "FlocDumpReader", "FlocFinder", "FlocStatistics", "FlocTransitions", "Flocs",
           "classify", "find_flocs", "fractions", "frame_summary", "open_dumps"]
