"""Region detection (Hua 2016 §2.2.2; SRM of Nock & Nielsen 2004) on images of known regions."""
import numpy as np
import pytest

from lib.solvers.irregular import ImageError, segment_image, statistical_region_merging
from lib.solvers.irregular.segment import mask_polygon, merge_regions
from lib.solvers.irregular.synthetic import blobs_image, framed, grid_image, mondrian_image


def best_iou(truth_mask: np.ndarray, labels: np.ndarray) -> float:
    """IoU of a true region with the detected region that overlaps it most."""
    hit = labels[truth_mask]
    hit = hit[hit >= 0]
    if len(hit) == 0:
        return 0.0
    k = np.bincount(hit).argmax()
    det = labels == k
    return float((det & truth_mask).sum() / (det | truth_mask).sum())


def test_srm_two_flat_halves_are_two_regions():
    img = np.zeros((6, 10, 3), np.uint8)
    img[:, 5:] = (200, 40, 40)
    lab = statistical_region_merging(img)
    assert lab.max() == 1
    assert (lab[:, :5] == 0).all() and (lab[:, 5:] == 1).all()


def test_srm_merges_noise_inside_one_colour_but_not_across_a_step():
    """Nock & Nielsen's predicate: fluctuations of ±10 grey levels around 100 are one region,
    a step of 100 levels is not (b(R) shrinks like 1/sqrt(|R|))."""
    rng = np.random.default_rng(1)
    img = np.full((40, 60, 3), 100, np.int16)
    img[:, 30:] = 200
    img += rng.integers(-10, 11, size=img.shape, dtype=np.int16)
    lab = statistical_region_merging(img.astype(np.uint8), q=32)
    left, right = np.bincount(lab[:, :30].ravel()).argmax(), np.bincount(lab[:, 30:].ravel()).argmax()
    assert left != right
    assert (lab[:, :30] == left).mean() > 0.95
    assert (lab[:, 30:] == right).mean() > 0.95


def test_larger_q_gives_at_least_as_many_regions():
    img, _ = blobs_image(120, 80, count=10, seed=2)
    noisy = np.clip(img.astype(int) + np.random.default_rng(0).integers(-30, 31, img.shape), 0, 255).astype(np.uint8)
    counts = [statistical_region_merging(noisy, q=q).max() + 1 for q in (8, 64, 512)]
    assert counts == sorted(counts) and counts[0] < counts[-1]


def test_mondrian_rectangles_are_recovered_by_srm():
    img, truth = mondrian_image(240, 160, splits=7, line_px=4, seed=4)
    seg = segment_image(img, regions=50, scale_m_per_px=0.05, method="srm")
    k = truth.max() + 1
    assert len(seg.regions) == k  # the black line network touches the border and is removed
    for r in range(k):
        assert best_iou(truth == r, seg.labels) > 0.9


def test_graph_segmentation_recovers_most_rectangles():
    """Felzenszwalb–Huttenlocher over-segments the blurred line edges; after merging, all but
    at most one rectangle (lost to the border network) come back."""
    img, truth = mondrian_image(240, 160, splits=7, line_px=4, seed=4)
    seg = segment_image(img, regions=50, scale_m_per_px=0.05, method="graph")
    k = truth.max() + 1
    ious = [best_iou(truth == r, seg.labels) for r in range(k)]
    assert k - 1 <= len(seg.regions) <= k
    assert sum(iou > 0.85 for iou in ious) >= k - 1


def test_grid_cells_are_regions_and_lines_are_walls():
    img, truth = framed(*grid_image(200, 120, cols=4, rows=3, line_px=3, seed=0))
    seg = segment_image(img, regions=30, scale_m_per_px=0.05)
    assert len(seg.regions) == 12  # the lines (0.3 m thick) are not rooms; the frame touches the border
    for r in range(12):
        assert best_iou(truth == r, seg.labels) > 0.9


def test_region_count_is_steered_down_to_the_request():
    img, truth = framed(*grid_image(200, 120, cols=4, rows=3, line_px=3, seed=0))
    seg = segment_image(img, regions=5, scale_m_per_px=0.05)
    assert 1 <= len(seg.regions) <= 5


def test_border_regions_are_removed():
    img, truth = blobs_image(160, 100, count=8, seed=3)
    seg = segment_image(img, regions=30, scale_m_per_px=0.05)
    lab = seg.labels
    edge = np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]])
    assert (edge == -1).all()


def test_areas_are_in_square_metres_and_polygons_match_them():
    img, truth = mondrian_image(240, 160, splits=5, line_px=4, seed=1)
    s = 0.05
    seg = segment_image(img, regions=50, scale_m_per_px=s)
    for r in seg.regions:
        assert r.area_m2 == pytest.approx(r.pixels * s * s)
        assert r.polygon.is_valid
        assert r.polygon.area == pytest.approx(r.area_m2, rel=0.05)  # smoothing rounds corners only


def test_downscaling_keeps_areas():
    img, truth = framed(*mondrian_image(400, 300, splits=5, line_px=6, seed=1), margin_px=16, colour=(15, 15, 15))
    full = segment_image(img, regions=50, scale_m_per_px=0.05, max_pixels=432 * 332)
    small = segment_image(img, regions=50, scale_m_per_px=0.05, max_pixels=216 * 166)
    assert small.labels.shape == (166, 216)
    assert small.scale_m_per_px == pytest.approx(0.05 * 432 / 216)
    assert len(small.regions) == len(full.regions)
    a_full = sorted(r.area_m2 for r in full.regions)
    a_small = sorted(r.area_m2 for r in small.regions)
    assert np.allclose(a_full, a_small, rtol=0.1)


def test_mask_polygon_of_a_rectangle_is_the_rectangle_in_metres_y_up():
    m = np.zeros((20, 30), bool)
    m[2:8, 5:15] = True  # rows 2..7, columns 5..14
    poly = mask_polygon(m, 0.1, smooth_px=0)
    assert poly.area == pytest.approx(1.0 * 0.6)
    x0, y0, x1, y1 = poly.bounds
    assert (x0, x1) == pytest.approx((0.5, 1.5))
    assert (y0, y1) == pytest.approx((1.2, 1.8))  # 20 rows: y = (20 - row) * 0.1


def test_merge_regions_merges_small_first():
    lab = np.zeros((20, 20), np.int32)
    lab[5:15, 5:15] = 1
    lab[9:11, 9:11] = 2  # a 4-pixel speck inside region 1
    rgb = np.zeros((20, 20, 3), np.uint8)
    rgb[lab == 1] = 100
    rgb[lab == 2] = 250
    out = merge_regions(lab, rgb, max_interior=10, min_region_px=10, min_thickness_px=0)
    assert out.max() == 1
    assert (out[9:11, 9:11] == out[7, 7]).all()


@pytest.mark.parametrize("bad, words", [
    (np.zeros((4, 4, 3), np.uint8), "too small"),
    (np.zeros((20, 20), np.uint8), "RGB"),
    (np.zeros((20, 20, 3), np.float32), "RGB"),
])
def test_bad_images_are_refused(bad, words):
    with pytest.raises(ImageError, match=words):
        segment_image(bad)


def test_bad_region_count_is_refused():
    with pytest.raises(ValueError, match="region count"):
        segment_image(np.zeros((20, 20, 3), np.uint8), regions=0)


def test_sort_based_set_operations_agree_with_numpy():
    from lib.solvers.irregular.segment import dense_labels, unique_values
    x = np.random.default_rng(3).integers(-5, 40, 500)
    assert np.array_equal(unique_values(x), np.unique(x))
    assert np.array_equal(dense_labels(x), np.unique(x, return_inverse=True)[1])
    assert len(unique_values(np.zeros(0, int))) == 0
