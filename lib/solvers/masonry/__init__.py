"""Masonry: rigid-block equilibrium, torque infeasibility, structural gradient and reshaping.

After Whiting, Shin, Wang, Ochsendorf and Durand, *Structural Optimization of 3D Masonry
Buildings*, ACM TOG 31(6), 2012, doi:10.1145/2366145.2366178. Modules follow the paper:
``interfaces`` (§3.1), ``equilibrium`` (§3), ``infeasibility`` (§4), ``gradient`` (§5–6),
``cables`` (§7), ``reshape`` (§8), ``generators`` (the models of its figures).

>>> from lib.solvers.masonry import analyze
>>> from lib.solvers.masonry.generators import t_shape
>>> analyze(t_shape(bar_left_m=-2.0)).feasible
False
"""
from .analysis import AnalysisResult, AssemblyError, analyze
from .gradient import GradientResult, face_parameter_derivatives, gradient
from .reshape import OptimizeResult, optimize

__all__ = ["AnalysisResult", "AssemblyError", "GradientResult", "OptimizeResult", "analyze",
           "face_parameter_derivatives", "gradient", "optimize"]
