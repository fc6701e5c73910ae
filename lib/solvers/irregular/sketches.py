"""Generated hand-drawn floor plans with known rooms and doors: the sketch tests and example.

:func:`sketch_image` draws what a user photographs or scans: dark wobbly strokes for walls
(varying thickness, overshooting at corners) on off-white paper with uneven light and grain,
door gaps of about a metre in the inner walls (one beside a wall it meets, one in the outer
wall for the entrance), a text label and specks. Seeded, so tests can rely on it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SketchRoom:
    """A sketched room: its cell between wall centre lines (m, y up) and its net area: the
    paper inside the cell that the drawn wall strokes leave (m²)."""

    name: str
    cell_m: tuple[float, float, float, float]  # x0, y0, x1, y1
    area_m2: float


@dataclass(frozen=True)
class SketchDoor:
    """A door gap: the two rooms it joins ("" for outside), its centre (m) and clear width (m)."""

    rooms: tuple[str, str]
    centre_m: tuple[float, float]
    width_m: float


@dataclass(frozen=True)
class Sketch:
    rgb: np.ndarray
    scale_m_per_px: float
    rooms: tuple[SketchRoom, ...]
    doors: tuple[SketchDoor, ...]
    stroke_m: float
    walls: np.ndarray  # H x W bool: the wall strokes as drawn (not the label or the specks)

    def program_dict(self, name: str = "Sketched plan") -> dict:
        """A program whose rooms are the sketch's (its net areas) and whose connections are its doors."""
        return {"schema": 1, "type": "program", "name": name,
                "rooms": [{"name": r.name, "area_m2": round(r.area_m2, 2)} for r in self.rooms],
                "adjacency": [list(d.rooms) for d in self.doors if "" not in d.rooms],
                "door_m": [0.9, 2.1], "scale_m_per_px": self.scale_m_per_px}


def _wobbly(rng: np.random.Generator, p0, p1, amp_px: float) -> np.ndarray:
    """Points along p0 → p1 with a smooth sideways wobble (pixels)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.hypot(*(p1 - p0)))
    n = max(2, int(length / 3))
    t = np.linspace(0, 1, n)
    normal = np.array([-(p1 - p0)[1], (p1 - p0)[0]]) / max(length, 1e-9)
    k = rng.normal(size=4)
    off = amp_px * (k[0] * np.sin(math.pi * t * (1 + k[2] ** 2)) + 0.5 * k[1] * np.sin(3 * math.pi * t + k[3]))
    off *= np.minimum(1.0, 4 * np.minimum(t, 1 - t) + 0.3)
    return p0 + t[:, None] * (p1 - p0) + off[:, None] * normal


def sketch_image(seed: int = 0, scale_m_per_px: float = 0.025, door_m: float = 1.0, margin_m: float = 1.5,
                 stroke_px: int = 5, wobble_px: float = 2.0, noise: float = 6.0, label: str = "LIVING") -> Sketch:
    """A hand-drawn plan of five rooms in a 10 m x 7 m outline (sizes jittered by the seed).

    Rooms: three along the top (Living, Kitchen, Bedroom), two below (Hall, Bath); doors of
    ``door_m`` clear width: Hall–Living, Hall–Kitchen, Kitchen–Bedroom (beside the outer
    wall: the gap ends on that wall, not on a facing stroke), Hall–Bath, and the entrance from
    outside into the Hall.

    Returns
    -------
    Sketch
        The RGB image and the true rooms (net areas inside the strokes) and doors.
    """
    import cv2
    rng = np.random.default_rng(seed)
    s = scale_m_per_px
    w_m, h_m = 10.0 + rng.uniform(-0.6, 0.6), 7.0 + rng.uniform(-0.4, 0.4)
    y_mid = 3.0 + rng.uniform(-0.3, 0.3)          # wall between the bottom row and the top row
    xa = 4.2 + rng.uniform(-0.3, 0.3)              # Living | Kitchen
    xb = 6.9 + rng.uniform(-0.2, 0.3)              # Kitchen | Bedroom
    xc = w_m - 3.2 + rng.uniform(-0.3, 0.3)        # Hall | Bath: the Bath stays smaller than the Living
    W = int(round((w_m + 2 * margin_m) / s))
    H = int(round((h_m + 2 * margin_m) / s))

    def px(x, y):  # metres (y up, origin at the outline's corner) to pixel (column, row)
        return ((x + margin_m) / s, H - (y + margin_m) / s)

    # wall centre lines as (start, end) in metres, door gaps cut out of them
    half = door_m / 2 + stroke_px * s / 2           # centre-line gap for a clear width of door_m
    hall_living_x = 0.5 * xa + rng.uniform(-0.4, 0.4)
    hall_kitchen_x = 0.5 * (xa + min(xb, xc)) + rng.uniform(-0.1, 0.1)
    bath_y = 0.5 * y_mid + rng.uniform(-0.2, 0.2)
    entrance_x = 0.4 * xc + rng.uniform(-0.3, 0.3)
    kb_y = h_m - half - 0.02                        # Kitchen–Bedroom door against the outer wall
    segs = []

    def wall(a, b, gaps=()):
        """Wall from a to b (m) with gaps at the given positions along it (m from a)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        length = float(np.hypot(*(b - a)))
        u = (b - a) / length
        cuts = [0.0]
        for g in sorted(gaps):
            cuts += [g - half, g + half]
        cuts.append(length)
        for k in range(0, len(cuts), 2):
            lo, hi = cuts[k], cuts[k + 1]
            if hi - lo > 1e-6:
                segs.append((a + lo * u, a + hi * u))

    over = 0.15  # strokes overshoot corners a little, as drawn by hand
    wall((-over, 0), (w_m + over, 0), gaps=[entrance_x + over])
    wall((w_m, -over), (w_m, h_m + over))
    wall((w_m + over, h_m), (-over, h_m))
    wall((0, h_m + over), (0, -over))
    wall((0, y_mid), (w_m, y_mid), gaps=[hall_living_x, hall_kitchen_x])
    wall((xa, y_mid), (xa, h_m))
    wall((xb, y_mid), (xb, kb_y - half))            # ends a door's width short of the outer wall
    wall((xc, 0), (xc, y_mid), gaps=[bath_y])

    paper = np.array([246, 242, 232], np.float64) + rng.uniform(-6, 4, 3)
    yy, xx = np.mgrid[0:H, 0:W]
    light = 1.0 - 0.07 * (xx / W) - 0.05 * (yy / H) + 0.02 * np.sin(xx / 57.0)
    img = paper[None, None, :] * light[:, :, None]
    ink = np.zeros((H, W), np.uint8)
    for a, b in segs:
        pts = _wobbly(rng, px(*a), px(*b), wobble_px)
        thick = int(max(2, stroke_px + rng.integers(-1, 2)))
        cv2.polylines(ink, [np.round(pts * 4).astype(np.int32)], False, 255, thickness=thick,
                      lineType=cv2.LINE_AA, shift=2)
    walls = ink > 127
    # the label, in the Living room, and specks over the paper
    if label:
        org = px(0.5 + rng.uniform(0, 0.5), y_mid + 1.0 + rng.uniform(0, 1.0))
        cv2.putText(ink, label, (int(org[0]), int(org[1])), cv2.FONT_HERSHEY_SIMPLEX, 0.3 / (s * 20),
                    255, 1, cv2.LINE_AA)
    for _ in range(25):
        c = (int(rng.integers(0, W)), int(rng.integers(0, H)))
        cv2.circle(ink, c, int(rng.integers(0, 2)), int(rng.integers(120, 255)), -1, cv2.LINE_AA)
    alpha = (ink.astype(np.float64) / 255.0)[:, :, None]
    pen = np.array([45, 45, 60], np.float64) + rng.uniform(-10, 10)
    img = img * (1 - alpha) + pen * alpha
    img += rng.normal(0, noise, img.shape)
    rgb = np.clip(img, 0, 255).astype(np.uint8)

    cells = {"Living": (0, y_mid, xa, h_m), "Kitchen": (xa, y_mid, xb, h_m), "Bedroom": (xb, y_mid, w_m, h_m),
             "Hall": (0, 0, xc, y_mid), "Bath": (xc, 0, w_m, y_mid)}

    def net_m2(c) -> float:
        """The paper inside the cell's centre lines that the wall strokes leave (as drawn)."""
        (c0, r1), (c1, r0) = px(c[0], c[1]), px(c[2], c[3])
        sub = walls[int(round(r0)):int(round(r1)), int(round(c0)):int(round(c1))]
        return float((~sub).sum()) * s * s

    rooms = tuple(SketchRoom(n, c, net_m2(c)) for n, c in cells.items())
    doors = (SketchDoor(("Hall", "Living"), (hall_living_x, y_mid), door_m),
             SketchDoor(("Hall", "Kitchen"), (hall_kitchen_x, y_mid), door_m),
             SketchDoor(("Kitchen", "Bedroom"), (xb, kb_y), door_m),
             SketchDoor(("Hall", "Bath"), (xc, bath_y), door_m),
             SketchDoor(("Hall", ""), (entrance_x, 0.0), door_m))
    # the image's coordinates: origin at its bottom-left pixel, so shift by the margin
    shift = lambda c: (c[0] + margin_m, c[1] + margin_m, c[2] + margin_m, c[3] + margin_m)  # noqa: E731
    rooms = tuple(SketchRoom(r.name, shift(r.cell_m), r.area_m2) for r in rooms)
    doors = tuple(SketchDoor(d.rooms, (d.centre_m[0] + margin_m, d.centre_m[1] + margin_m), d.width_m) for d in doors)
    rgb.setflags(write=False)
    walls.setflags(write=False)
    return Sketch(rgb, s, rooms, doors, stroke_px * s, walls)


@dataclass(frozen=True)
class Photograph:
    """A sketch as a phone photographs it: ``jpeg`` bytes, and ``matrix`` (2 x 3), the affine map
    from the flat scan's pixel centres (column, row) to the photograph's; ``scale_m_per_px`` is
    the photograph's size of a pixel when the scan's is ``scan_scale_m_per_px``."""

    jpeg: bytes
    matrix: np.ndarray
    size_px: tuple[int, int]   # width, height
    scale_m_per_px: float
    scan_scale_m_per_px: float

    def scan_to_photo_m(self, geom, scan_height_px: int):
        """A shapely geometry in the scan's metres (origin at its bottom-left pixel, y up) mapped
        into the photograph's metres, the same frame as the scan's."""
        import shapely
        s0, s1 = self.scan_scale_m_per_px, self.scale_m_per_px
        (a, b, c), (d, e, f) = self.matrix
        w1, h1 = self.size_px

        def move(xy):
            u, v = xy[:, 0] / s0 - 0.5, scan_height_px - xy[:, 1] / s0 - 0.5    # pixel centre coordinates
            u1, v1 = a * u + b * v + c, d * u + e * v + f
            return np.stack([(u1 + 0.5) * s1, (h1 - v1 - 0.5) * s1], axis=1)
        return shapely.transform(geom, move)


def photograph(rgb: np.ndarray, scan_scale_m_per_px: float, angle_deg: float = 3.0, megapixels: float = 2.0,
               shadow: float = 0.45, blur_px: float = 1.5, jpeg_quality: int = 70, noise: float = 4.0,
               seed: int = 0) -> Photograph:
    """A phone photograph of a flat scan: enlarged to ``megapixels``, turned by ``angle_deg``
    (counter-clockwise as seen), a soft shadow across the sheet darkening the paper by up to
    ``shadow`` (and light falling off towards one corner), defocus blur of ``blur_px`` (σ, in the
    photograph's pixels), sensor noise and JPEG compression at ``jpeg_quality``.

    The tests read these as a person's photographs are read and compare with the scan's result
    mapped by :attr:`Photograph.matrix`.
    """
    import cv2
    h, w = rgb.shape[:2]
    f = math.sqrt(megapixels * 1e6 / (w * h))
    w1, h1 = int(round(w * f)), int(round(h * f))
    big = cv2.resize(np.ascontiguousarray(rgb), (w1, h1), interpolation=cv2.INTER_CUBIC)
    scale_fx, scale_fy = w1 / w, h1 / h
    S = np.array([[scale_fx, 0, 0.5 * scale_fx - 0.5], [0, scale_fy, 0.5 * scale_fy - 0.5], [0, 0, 1]])
    R = np.vstack([cv2.getRotationMatrix2D(((w1 - 1) / 2.0, (h1 - 1) / 2.0), angle_deg, 1.0), [0, 0, 1]])
    paper = tuple(int(v) for v in np.median(rgb.reshape(-1, 3), axis=0))
    img = cv2.warpAffine(big, R[:2], (w1, h1), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=paper).astype(np.float32)
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h1, 0:w1].astype(np.float32)
    # a shadow with a soft edge, across the sheet at a slant (a hand or a phone over the page)
    t = rng.uniform(0.35, 0.65)
    d = ((xx / w1 - t) * math.cos(0.6) + (yy / h1 - 0.5) * math.sin(0.6))
    light = 1.0 - shadow / (1.0 + np.exp(-d / 0.03))
    light *= 1.0 - 0.25 * np.hypot(xx / w1 - 0.1, yy / h1 - 0.1) / math.hypot(0.9, 0.9)   # light falls off
    img *= light[:, :, None]
    if blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_px)
    img += rng.normal(0.0, noise, img.shape).astype(np.float32)
    img = np.clip(img, 0, 255).astype(np.uint8)
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
    M = (R @ S)[:2]
    # the scan's metres fill the photograph as they filled the scan: same width in metres
    return Photograph(data.tobytes(), M, (w1, h1), scan_scale_m_per_px * w / w1, scan_scale_m_per_px)
