"""Masonry: rigid-block equilibrium, torque infeasibility, structural gradient and reshaping.

After Whiting, Shin, Wang, Ochsendorf and Durand, *Structural Optimization of 3D Masonry
Buildings*, ACM TOG 31(6), 2012, doi:10.1145/2366145.2366178.

>>> from lib.solvers.masonry import analyze
>>> from lib.solvers.masonry.generators import t_shape
>>> analyze(t_shape(bar_left_m=-2.0)).feasible
False
"""
from .analysis import AnalysisResult, AssemblyError, analyze

__all__ = ["AnalysisResult", "AssemblyError", "analyze"]
