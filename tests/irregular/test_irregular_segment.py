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


def srm_sequential(rgb: np.ndarray, q: float = 64.0) -> np.ndarray:
    """Nock & Nielsen's loop, one pixel pair at a time in order of difference (the reference)."""
    import math
    from lib.solvers.irregular.segment import _relabel_raster_order, dense_labels
    h, w, c = rgb.shape
    n = h * w
    pix = rgb.reshape(n, c).astype(np.float64)
    idx = np.arange(n).reshape(h, w)
    a = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    b = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    diff = np.abs(pix[a] - pix[b]).max(axis=1)
    order = np.argsort(diff, kind="stable")
    parent = list(range(n))
    size = [1.0] * n
    sums = [list(p) for p in pix.tolist()]
    log_delta = math.log(6.0 * n * n)

    def b2(s):
        return 256.0 ** 2 / (2 * q * s) * (min(256.0, s) * math.log1p(s) + log_delta)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for e in order.tolist():
        x, y = find(int(a[e])), find(int(b[e]))
        if x == y:
            continue
        bound = b2(size[x]) + b2(size[y])
        if any((sums[x][k] / size[x] - sums[y][k] / size[y]) ** 2 > bound for k in range(c)):
            continue
        if size[x] < size[y]:
            x, y = y, x
        parent[y] = x
        size[x] += size[y]
        sums[x] = [p + q_ for p, q_ in zip(sums[x], sums[y])]
    root = np.array([find(i) for i in range(n)])
    return _relabel_raster_order(dense_labels(root).reshape(h, w).astype(np.int32))


def pixel_agreement(a: np.ndarray, b: np.ndarray) -> float:
    """Share of pixels lying in the region of b that overlaps their region of a most."""
    k = int(b.max()) + 1
    counts = np.bincount((a.astype(np.int64) * k + b).ravel())
    best = np.zeros(int(a.max()) + 1)
    np.maximum.at(best, np.arange(len(counts)) // k, counts)
    return float(best.sum() / a.size)


@pytest.mark.parametrize("seed", [0, 1])
def test_batched_srm_agrees_with_the_sequential_loop_on_a_noisy_image(seed):
    from lib.solvers.irregular.synthetic import noise_image
    import cv2
    img, _ = noise_image(120, 80, levels=4, cell_px=20, seed=seed)
    pre = cv2.GaussianBlur(img, (0, 0), sigmaX=1.0)
    ref = srm_sequential(pre)
    got = statistical_region_merging(pre)
    assert abs(int(got.max()) - int(ref.max())) <= 0.05 * (ref.max() + 1) + 1
    assert pixel_agreement(ref, got) > 0.99 and pixel_agreement(got, ref) > 0.99


def test_batched_srm_equals_the_sequential_loop_on_flat_colours():
    img, _ = mondrian_image(90, 60, splits=5, line_px=3, seed=1)
    assert (statistical_region_merging(img) == srm_sequential(img)).all()


def test_pairs_of_the_largest_difference_are_tested_too():
    """Black and white stripes differ by 255: with a tiny Q (huge bounds) SRM merges them all,
    as the sequential loop does; with the default Q they stay apart."""
    img = np.zeros((3, 6, 3), np.uint8)
    img[:, 1::2] = 255
    for q in (1e-3, 64.0):
        assert (statistical_region_merging(img, q=q) == srm_sequential(img, q=q)).all()
    assert statistical_region_merging(img, q=1e-3).max() == 0
    assert statistical_region_merging(img).max() == 5
