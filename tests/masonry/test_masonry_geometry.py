"""Property tests of block geometry and interface detection (hypothesis)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lib.solvers.masonry.generators import _assembly, box_block, hexahedron
from lib.solvers.masonry.geometry import block_shapes, volume_centroid, volume_centroid_jacobian
from lib.solvers.masonry.interfaces import detect_interfaces, contact_points

size = st.floats(0.1, 5.0)
coord = st.floats(-10, 10)


@settings(max_examples=40, deadline=None)
@given(coord, coord, coord, size, size, size)
def test_box_volume_and_centroid(x, y, z, dx, dy, dz):
    b = box_block("b", (x, y, z), (dx, dy, dz))
    v, c = volume_centroid(np.array(b.vertices), b.faces)
    assert v == pytest.approx(dx * dy * dz, rel=1e-7)  # generators write coordinates to 1e-9 m
    assert c == pytest.approx([x + dx / 2, y + dy / 2, z + dz / 2], abs=1e-8)


@settings(max_examples=30, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5), size, size, size)
def test_rotation_keeps_volume_and_moves_centroid_with_the_block(yaw, pitch, dx, dy, dz):
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    R = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    b = box_block("b", (0, 0, 0), (dx, dy, dz))
    V = np.array(b.vertices) @ R.T
    v, c = volume_centroid(V, b.faces)
    assert v == pytest.approx(dx * dy * dz, rel=1e-7)  # generators write coordinates to 1e-9 m
    assert c == pytest.approx(R @ np.array([dx, dy, dz]) / 2, abs=1e-8)


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-0.2, 0.2), min_size=24, max_size=24), st.integers(0, 7), st.integers(0, 2))
def test_volume_and_centroid_derivatives_match_differences(noise, v, d):
    """Also for vertices moved off their face planes (the fan-triangulation extension)."""
    V = np.array(box_block("b", (0, 0, 0), (1, 2, 1.5)).vertices) + np.array(noise).reshape(8, 3)
    faces = box_block("b", (0, 0, 0), (1, 1, 1)).faces
    _, _, dvol, dc = volume_centroid_jacobian(V, faces)
    h = 1e-6
    Vp, Vm = V.copy(), V.copy()
    Vp[v, d] += h
    Vm[v, d] -= h
    (vp, cp), (vm, cm) = volume_centroid(Vp, faces), volume_centroid(Vm, faces)
    assert dvol[v, d] == pytest.approx((vp - vm) / (2 * h), abs=1e-6)
    assert dc[v][:, d] == pytest.approx((cp - cm) / (2 * h), abs=1e-6)


@settings(max_examples=30, deadline=None)
@given(st.floats(-0.9, 0.9), st.floats(-0.9, 0.9), st.floats(0.2, 1.5), st.floats(0.2, 1.5))
def test_contact_polygon_is_the_overlap_of_two_boxes(ox, oy, w, d):
    """A box on a 1 × 1 base: the contact polygon is the intersection rectangle."""
    a = _assembly([box_block("base", (0, 0, 0), (1, 1, 1), support=True),
                   box_block("top", (ox, oy, 1), (w, d, 0.5))], "pair")
    lo_x, hi_x = max(0, ox), min(1, ox + w)
    lo_y, hi_y = max(0, oy), min(1, oy + d)
    shapes = block_shapes(a)
    ifs = detect_interfaces(shapes)
    if hi_x - lo_x <= 1e-6 or hi_y - lo_y <= 1e-6:
        assert ifs == []
        return
    (f,) = ifs
    P, _ = contact_points(shapes, f)
    assert P[:, 2] == pytest.approx(np.ones(len(P)))
    # vertex copies closer than 1e-3 of the block size count as one shared vertex (the
    # tolerance that lets reshaped models load again), so allow that much
    tol = 1e-3 * 1.0
    assert P[:, 0].min() == pytest.approx(lo_x, abs=tol) and P[:, 0].max() == pytest.approx(hi_x, abs=tol)
    assert P[:, 1].min() == pytest.approx(lo_y, abs=tol) and P[:, 1].max() == pytest.approx(hi_y, abs=tol)
    assert len(P) == 4


def test_hexahedron_fixes_orientation():
    b = box_block("b", (0, 0, 0), (1, 1, 1))
    flipped = hexahedron("f", list(b.vertices[4:]) + list(b.vertices[:4]))
    v, _ = volume_centroid(np.array(flipped.vertices), flipped.faces)
    assert v == pytest.approx(1.0)
