"""The class gallery (one static HTML page) and the grades CSV (filled in below)."""
from __future__ import annotations


def load_class(class_dir):
    raise NotImplementedError


def gallery_html(class_dir) -> str:
    raise NotImplementedError


def grades_csv(class_dir) -> str:
    raise NotImplementedError
