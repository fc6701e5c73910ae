"""Synthetic pattern images with known regions: the examples and the segmentation tests.

Each generator returns ``(rgb, truth)``: an H x W x 3 uint8 image and H x W int32 labels of
the colour regions it painted (-1 on painted wall lines), drawn from a seeded generator.
"""
from __future__ import annotations

import numpy as np


def _palette(rng: np.random.Generator, k: int) -> np.ndarray:
    """k well-separated colours: hues spread round the circle, alternating lightness."""
    import colorsys
    hues = (np.arange(k) / max(k, 1) + rng.uniform()) % 1.0
    rng.shuffle(hues)
    cols = [colorsys.hls_to_rgb(hh, 0.45 + 0.2 * (i % 2), 0.75) for i, hh in enumerate(hues)]
    return (np.array(cols) * 255).round().astype(np.uint8)


def grid_image(width_px: int = 300, height_px: int = 200, cols: int = 5, rows: int = 4, line_px: int = 3,
               seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A regular grid of coloured cells separated by dark lines (Fig. 8a's regular pattern)."""
    rng = np.random.default_rng(seed)
    xs = np.linspace(0, width_px, cols + 1).round().astype(int)
    ys = np.linspace(0, height_px, rows + 1).round().astype(int)
    truth = np.full((height_px, width_px), -1, np.int32)
    pal = _palette(rng, rows * cols)
    img = np.full((height_px, width_px, 3), 40, np.uint8)
    for r in range(rows):
        for c in range(cols):
            y0, y1 = ys[r] + line_px, ys[r + 1] - line_px
            x0, x1 = xs[c] + line_px, xs[c + 1] - line_px
            truth[y0:y1, x0:x1] = r * cols + c
            img[y0:y1, x0:x1] = pal[r * cols + c]
    return img, truth


def blobs_image(width_px: int = 300, height_px: int = 200, count: int = 14, seed: int = 0,
                warp_px: float = 12.0) -> tuple[np.ndarray, np.ndarray]:
    """Organic blobs: a Voronoi diagram of random seeds with smoothly warped boundaries."""
    import cv2
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height_px, 0:width_px].astype(np.float64)
    noise = rng.normal(size=(2, height_px // 40 + 3, width_px // 40 + 3))
    wx = cv2.resize(noise[0], (width_px, height_px), interpolation=cv2.INTER_CUBIC) * warp_px
    wy = cv2.resize(noise[1], (width_px, height_px), interpolation=cv2.INTER_CUBIC) * warp_px
    px, py = xx + wx, yy + wy
    sx = rng.uniform(0, width_px, count)
    sy = rng.uniform(0, height_px, count)
    d = (px[None] - sx[:, None, None]) ** 2 + (py[None] - sy[:, None, None]) ** 2
    truth = d.argmin(axis=0).astype(np.int32)
    img = _palette(rng, count)[truth]
    return img, truth


def mondrian_image(width_px: int = 300, height_px: int = 200, splits: int = 9, line_px: int = 4,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A Mondrian-like pattern: recursive axis-parallel splits, black lines, primary colours."""
    rng = np.random.default_rng(seed)
    rects = [(0, 0, width_px, height_px)]
    for _ in range(splits):
        areas = [(x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in rects]
        i = int(np.argmax(np.array(areas) * rng.uniform(0.6, 1.0, len(areas))))
        x0, y0, x1, y1 = rects.pop(i)
        if (x1 - x0) >= (y1 - y0):
            cut = int(rng.uniform(0.3, 0.7) * (x1 - x0)) + x0
            rects += [(x0, y0, cut, y1), (cut, y0, x1, y1)]
        else:
            cut = int(rng.uniform(0.3, 0.7) * (y1 - y0)) + y0
            rects += [(x0, y0, x1, cut), (x0, cut, x1, y1)]
    colours = np.array([[230, 30, 35], [245, 205, 30], [30, 70, 170], [245, 245, 240], [200, 200, 195]], np.uint8)
    img = np.full((height_px, width_px, 3), 15, np.uint8)
    truth = np.full((height_px, width_px), -1, np.int32)
    half = line_px // 2
    prev = -1
    for k, (x0, y0, x1, y1) in enumerate(rects):
        c = int(rng.integers(len(colours)))
        if c == prev:
            c = (c + 1) % len(colours)
        prev = c
        img[y0 + half:y1 - half, x0 + half:x1 - half] = colours[c]
        truth[y0 + half:y1 - half, x0 + half:x1 - half] = k
    return img, truth


def noise_image(width_px: int = 300, height_px: int = 200, levels: int = 5, cell_px: int = 40,
                seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A noise texture: smooth random field quantised into colour bands, plus fine grain."""
    import cv2
    rng = np.random.default_rng(seed)
    coarse = rng.normal(size=(height_px // cell_px + 2, width_px // cell_px + 2))
    field = cv2.resize(coarse, (width_px, height_px), interpolation=cv2.INTER_CUBIC)
    edges = np.quantile(field, np.linspace(0, 1, levels + 1)[1:-1])
    band = np.digitize(field, edges).astype(np.int32)
    img = _palette(rng, levels)[band].astype(np.int16)
    img += rng.integers(-12, 13, size=img.shape, dtype=np.int16)
    from scipy import ndimage
    truth = np.full(band.shape, -1, np.int32)
    nxt = 0
    for v in range(levels):
        lab, n = ndimage.label(band == v)
        truth[lab > 0] = lab[lab > 0] - 1 + nxt
        nxt += n
    return np.clip(img, 0, 255).astype(np.uint8), truth


def tiles_image(cols: int = 3, rows: int = 2, tile_px: int = 60, margin_px: int = 20, seed: int = 0,
                margin_colour: tuple[int, int, int] = (255, 255, 255)) -> tuple[np.ndarray, np.ndarray]:
    """Abutting flat colour tiles on a plain margin, no lines between them (labels 0..rows·cols-1
    row by row from the top, -1 on the margin)."""
    rng = np.random.default_rng(seed)
    pal = _palette(rng, rows * cols)
    h, w = rows * tile_px + 2 * margin_px, cols * tile_px + 2 * margin_px
    img = np.empty((h, w, 3), np.uint8)
    img[:] = margin_colour
    truth = np.full((h, w), -1, np.int32)
    for r in range(rows):
        for c in range(cols):
            y0, x0 = margin_px + r * tile_px, margin_px + c * tile_px
            img[y0:y0 + tile_px, x0:x0 + tile_px] = pal[r * cols + c]
            truth[y0:y0 + tile_px, x0:x0 + tile_px] = r * cols + c
    return img, truth


def png_bytes(rgb: np.ndarray) -> bytes:
    """PNG encoding of an RGB image."""
    import cv2
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(rgb[:, :, ::-1]))
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


def framed(rgb: np.ndarray, truth: np.ndarray, margin_px: int = 12,
           colour: tuple[int, int, int] = (250, 250, 250)) -> tuple[np.ndarray, np.ndarray]:
    """Pad an image with a plain margin (the site around the plan): every painted region then
    lies inside the picture and survives the removal of border regions (Fig. 4)."""
    h, w = truth.shape
    img = np.empty((h + 2 * margin_px, w + 2 * margin_px, 3), np.uint8)
    img[:] = colour
    img[margin_px:margin_px + h, margin_px:margin_px + w] = rgb
    lab = np.full((h + 2 * margin_px, w + 2 * margin_px), -1, np.int32)
    lab[margin_px:margin_px + h, margin_px:margin_px + w] = truth
    return img, lab


EXAMPLE_IMAGES = {
    "01_grid.png": lambda: framed(*grid_image(276, 176, cols=5, rows=3, line_px=2, seed=3)),
    "02_blobs.png": lambda: framed(*blobs_image(276, 176, count=18, seed=5)),
    "03_mondrian.png": lambda: framed(*mondrian_image(276, 176, splits=13, line_px=4, seed=2), colour=(15, 15, 15)),
    "04_noise.png": lambda: framed(*noise_image(276, 176, levels=4, cell_px=45, seed=1)),
}
