"""Thin ipywidgets views over lib.model documents and lib.solvers results."""
