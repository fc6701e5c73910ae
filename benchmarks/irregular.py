"""Speed and quality of the Irregular tool beside Hua 2016's figures (§3.1.3, §3.2.3, Tables 3-4).

Run from the repository root: ``python benchmarks/irregular.py`` (about three minutes).
The paper's machine: Java on a 2.4 GHz Intel Core i5; ours: Python on a shared 2-core box.
"""
from __future__ import annotations

import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from lib.model import ComponentSet, Program  # noqa: E402
from lib.solvers.irregular import (build_units, load_image, match_graphs, segment_image,  # noqa: E402
                                   synthesize_raster, synthesize_vector)
from lib.solvers.irregular.synthetic import (blobs_image, framed, grid_image, mondrian_image,  # noqa: E402
                                             noise_image)

EX = ROOT / "examples"
SINGLE_RUNS = 5


def table(title, header, rows):
    print(f"\n{title}")
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    print("  ".join(str(h).ljust(w) for h, w in zip(header, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths)))


def bench_upload_safety():
    import struct
    import tracemalloc
    import zlib
    from lib.solvers.irregular import ImageError, decode_image
    from lib.solvers.irregular.synthetic import png_bytes
    data = bytearray(png_bytes(np.zeros((4, 4, 3), np.uint8)))
    data[16:24] = struct.pack(">II", 20000, 20000)
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])) & 0xFFFFFFFF)
    ok, jpg = __import__("cv2").imencode(".jpg", np.zeros((8, 8, 3), np.uint8))
    jpeg = bytearray(jpg.tobytes())
    bomb = bytearray(jpeg)
    sof = bomb.find(b"\xff\xc0")
    bomb[sof + 5:sof + 9] = struct.pack(">HH", 30000, 30000)
    try:
        decode_image(bytes(jpeg[:40]))  # warm up: Pillow's first import is not the check's cost
    except ImageError:
        pass
    rows = []
    for name, blob in (("PNG claiming 20000 x 20000", bytes(data)), ("JPEG claiming 30000 x 30000", bytes(bomb)),
                       ("truncated JPEG", bytes(jpeg[:40])),
                       ("empty", b""), ("text", b"hello world")):
        tracemalloc.start()
        t = time.perf_counter()
        try:
            decode_image(blob)
            verdict = "accepted"
        except ImageError as exc:
            verdict = str(exc)[:48]
        dt = time.perf_counter() - t
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        rows.append((name, f"{dt * 1000:.2f}", f"{peak / 2**20:.2f}", verdict))
    table("Upload safety (issue: reject in under 50 ms with under 50 MB)", ["input", "ms", "peak MB", "result"], rows)


def bench_segmentation():
    import cv2
    from lib.solvers.irregular import statistical_region_merging
    gens = {"grid": lambda: framed(*grid_image(576, 376, cols=6, rows=4, line_px=3, seed=3)),
            "blobs": lambda: framed(*blobs_image(576, 376, count=24, seed=5)),
            "mondrian": lambda: framed(*mondrian_image(576, 376, splits=14, seed=2), colour=(15, 15, 15)),
            "noise": lambda: framed(*noise_image(576, 376, levels=4, cell_px=80, seed=1))}
    rows = []
    for name, make in gens.items():
        img, _ = make()
        pre = cv2.GaussianBlur(img, (0, 0), sigmaX=1.0)
        srm_times = []
        for _ in range(3):
            t = time.perf_counter()
            statistical_region_merging(pre)
            srm_times.append(time.perf_counter() - t)
        for method in ("srm", "graph"):
            times, count = [], 0
            for _ in range(3):
                t = time.perf_counter()
                seg = segment_image(img, regions=25, scale_m_per_px=0.03, method=method)
                times.append(time.perf_counter() - t)
                count = len(seg.regions)
            rows.append((name, f"{img.shape[1]}x{img.shape[0]}", method, count, f"{statistics.median(times):.3f}",
                         f"{statistics.median(srm_times):.3f}" if method == "srm" else ""))
    table("Segmentation, 600 x 400 px (paper: typical input 600 x 400; no time given). SRM alone: the "
          "batched union-find (the one-pair-at-a-time loop took 1.1-1.4 s on noise); target under 0.5 s",
          ["image", "size", "method", "regions", "median s (all)", "SRM s"], rows)


def bench_annealing():
    progs = {"I (10 rooms)": Program.from_json((EX / "irregular" / "01_program_I.json").read_text()),
             "II (7 rooms)": Program.from_json((EX / "irregular" / "02_program_II.json").read_text())}
    rows, successes = [], []
    for img_name in ("01_grid", "02_blobs", "03_mondrian", "04_noise"):
        img = load_image(EX / "images" / f"{img_name}.png")
        for pname, prog in progs.items():
            seg = segment_image(img, regions=int(round(2.5 * len(prog.rooms))), scale_m_per_px=prog.scale_m_per_px)
            t = time.perf_counter()
            units = build_units(seg)
            t_units = time.perf_counter() - t
            singles = [synthesize_raster(seg, prog, units=units, seed=s, iterations=1000, results=1, restarts=1,
                                         init="random") for s in range(SINGLE_RUNS)]
            wins = sum(r.status == "ok" for r in singles)
            successes.append(wins)
            single_s = statistics.median(r.seconds for r in singles)
            single_rate = statistics.median(r.iterations_per_s for r in singles)
            full = synthesize_raster(seg, prog, units=units, seed=0, results=4)
            err = (f"{full.best.shape_cost:.2f} ({100 * full.best.mean_area_error:.0f}% area)"
                   if full.status == "ok" else "-")
            rows.append((img_name, pname, len(seg.regions), units.count, f"{t_units:.2f}",
                         f"{single_s:.3f}", f"{single_rate:,.0f}", f"{wins}/{SINGLE_RUNS}",
                         full.status, len(full.layouts), full.iterations, f"{full.seconds:.2f}", err))
    table("Annealing (eqs. 7-8). Paper, Table 3: 840-1740 iterations in 0.87-1.70 s (~1 ms each), "
          "error sums 5.1-7.3 for program I (Gaussian cost). Target: 1000 iterations under 0.25 s.\n"
          "best err sum: Σ eq. 5 shape costs of the best layout (symmetric reading); mean area error beside it.\n"
          f"Single runs: {SINGLE_RUNS} seeds x 1000 iterations from a random start (median s with the quench, "
          "share reaching T = 0); total: up to 12 runs of 4000 (default), stopping at 4 layouts, matched starts "
          "after 6 failed runs",
          ["image", "program", "regions", "units", "units s", "s / 1000 it", "it / s", "T=0 runs", "status", "layouts",
           "iterations", "total s", "best err sum"], rows)
    print(f"single 1000-iteration runs reaching topology error 0: {sum(successes)} of {SINGLE_RUNS * len(rows)} "
          f"(before the heat-bath and ejection moves and W_t = 10: 11 of 40)")


# Hua 2016, Table 1 (program I: desired and actual m²) and Table 3 (per-room g, mean of its 10 rows)
TABLE1_ACTUAL = {"Foyer": 5.5, "Bath": 2.5, "Bedroom": 8.0, "Corridor": 13.7, "Kitchen": 11.0, "Living": 25.0,
                 "Dining": 12.4, "MBedroom": 6.7, "Storage": 1.5, "Porch": 3.5}
TABLE3_MEAN_G = {"Foyer": 0.703, "Bath": 0.650, "Bedroom": 0.573, "Corridor": 0.579, "Kitchen": 0.654,
                 "Living": 0.513, "Dining": 0.553, "MBedroom": 0.575, "Storage": 0.764, "Porch": 0.714}


def bench_room_sizes():
    prog = Program.from_json((EX / "irregular" / "01_program_I.json").read_text())
    images = ("01_grid", "02_blobs", "03_mondrian", "04_noise")
    best, printed = {}, {}
    for img_name in images:
        img = load_image(EX / "images" / f"{img_name}.png")
        seg = segment_image(img, regions=int(round(2.5 * len(prog.rooms))), scale_m_per_px=prog.scale_m_per_px)
        units = build_units(seg)
        best[img_name] = synthesize_raster(seg, prog, units=units, seed=0, results=4).best
        printed[img_name] = synthesize_raster(seg, prog, units=units, seed=0, results=4, cost="gaussian_printed",
                                              w_area=0.0).best
    rows = []
    for k, room in enumerate(prog.rooms):
        paper = TABLE1_ACTUAL[room.name]
        row = [room.name, f"{room.area_m2:g}", f"{paper:g} ({100 * (paper - room.area_m2) / room.area_m2:+.0f}%)",
               f"{TABLE3_MEAN_G[room.name]:.2f}"]
        for img_name in images:
            r = best[img_name].rooms[k]
            row.append(f"{r.area_m2:.1f} ({100 * r.area_error:+.0f}%) g={r.shape_cost:.2f}")
        rows.append(row)
    paper_err = statistics.mean(abs(TABLE1_ACTUAL[r.name] - r.area_m2) / r.area_m2 for r in prog.rooms)
    rows.append(["mean |area error|", "", f"{100 * paper_err:.0f}%", f"{sum(TABLE3_MEAN_G.values()):.2f} (sum)"]
                + [f"{100 * best[i].mean_area_error:.0f}%, G_shape={best[i].shape_cost:.2f}" for i in images])
    rows.append(["as printed eq. 5, no area term", "", "", ""]
                + [f"{100 * printed[i].mean_area_error:.0f}% "
                   f"(worst {max(abs(r.area_error) for r in printed[i].rooms):.0%})" for i in images])
    table("Room sizes, program I, best of 4 layouts (seed 0) beside Hua 2016 Table 1 (desired / actual m²) and "
          "Table 3 (per-room g, mean of its 10 tests).\nOurs: actual m² (area error) and the eq. 5 shape cost g "
          "(symmetric reading; G adds |a - A| / (a + A) per room)",
          ["room", "desired m2", "paper m2 (Table 1)", "paper g"] + list(images), rows)


def bench_area_errors():
    """Issue 18 §5: mean area error of the best of four layouts on every shipped image, before the
    trim (rooms keep whole units, as the annealing chose them) and after; target <= 15 % with T = 0."""
    cases = [(img, prog) for img in ("01_grid", "02_blobs", "03_mondrian", "04_noise")
             for prog in ("01_program_I", "02_program_II")] + [("05_sketch", "07_program_sketch")]
    rows = []
    for img_name, pf in cases:
        prog = Program.from_json((EX / "irregular" / f"{pf}.json").read_text())
        seg = segment_image(load_image(EX / "images" / f"{img_name}.png"),
                            regions=int(round(2.5 * len(prog.rooms))), program=prog)
        units = build_units(seg)
        out = []
        for trim in (False, None):
            t = time.perf_counter()
            res = synthesize_raster(seg, prog, units=units, seed=0, results=4, trim=trim)
            out.append((res, time.perf_counter() - t))
        (old, t_old), (new, t_new) = out
        worst = max(new.best.rooms, key=lambda r: abs(r.area_error))
        rows.append((img_name, pf.split("_", 1)[1], seg.method, len(seg.regions),
                     f"{100 * old.best.mean_area_error:.1f}%", old.best.topology_error, f"{old.best.shape_cost:.2f}",
                     f"{100 * new.best.mean_area_error:.1f}%", new.best.topology_error, f"{new.best.shape_cost:.2f}",
                     f"{worst.name} {100 * worst.area_error:+.0f}%",
                     sum(1 for r in new.best.rooms if r.trimmed_m2 > 0.05), f"{t_old:.1f}", f"{t_new:.1f}"))
    table("Area error on the shipped images, best of 4 layouts (seed 0, 2.5 regions a room). Issue 18 §5: "
          "13-25 % before (44-45 % on noise); target <= 15 % with T = 0. 'whole units': the annealing's units "
          "as chosen (trim=False, w_area 1); 'trimmed': the default, rooms over 5 % too large trimmed to their "
          "area, the annealing told that (oversize counts 1/4, a shortfall (A - a) / A, w_area 1.5)",
          ["image", "program", "read as", "regions", "whole units err", "T", "G", "trimmed err", "T", "G",
           "worst room", "rooms trimmed", "s whole", "s trimmed"], rows)


def planted(n, m, seed):
    rng = np.random.default_rng(seed)
    edges = {(i, int(rng.integers(i))) for i in range(1, n)}
    for i in range(n):
        for j in range(i + 1, n):
            if rng.random() < 0.15:
                edges.add((j, i))
    P = np.zeros((n, n), int)
    for i, j in edges:
        P[i, j] = P[j, i] = 1
    perm = rng.permutation(m)
    Q = np.zeros((m, m), int)
    a, b = np.nonzero(P)
    Q[perm[a], perm[b]] = 1
    noise = np.triu(rng.random((m, m)) < 0.08, 1)
    return P, np.maximum(Q, noise | noise.T).astype(int)


def bench_matching():
    rows = []
    for n, m in ((8, 20), (10, 25), (12, 30)):
        one, eight, final, times = 0, 0, 0, []
        k = 20
        for s in range(k):
            P, Q = planted(n, m, 1000 * n + s)
            one += match_graphs(P, Q, seed=s, restarts=1, exact="never").valid
            eight += match_graphs(P, Q, seed=s, restarts=8, exact="never").valid
            t = time.perf_counter()
            res = match_graphs(P, Q, seed=s)
            times.append(time.perf_counter() - t)
            final += res.valid
        rows.append((n, m, k, f"{one / k:.0%}", f"{eight / k:.0%}", f"{final / k:.0%}",
                     f"{statistics.mean(times) * 1000:.1f}", f"{max(times) * 1000:.1f}"))
    table("Graduated assignment on planted subgraphs (Algorithm 2; paper: 'guaranteed to yield a valid "
          "subgraph if one exists')", ["N", "M", "instances", "GA 1 start", "GA 8 starts", "with exact",
                                       "mean ms", "max ms"], rows)


def bench_vector():
    cases = [("II (7)", "02_program_II", "03_components_bars_T_L"),
             ("II + study (8)", "05_program_8_rooms", "03_components_bars_T_L"),
             ("I (10)", "01_program_I", "04_components_program_I"),
             ("II (7), crosses", "02_program_II", "06_components_crosses")]
    rows = []
    for label, pf, cf in cases:
        prog = Program.from_json((EX / "irregular" / f"{pf}.json").read_text())
        cs = ComponentSet.from_json((EX / "irregular" / f"{cf}.json").read_text())
        for seed in (0, 1):
            res = synthesize_vector(prog, cs, seed=seed, time_limit_s=5.0)
            q = [f"{r.quality:.2f}" for r in res.rooms]
            rows.append((label, cf[:2], seed, res.status, res.rounds, res.iterations, f"{res.seconds:.2f}",
                         f"{res.mean_quality:.3f}" if res.rooms else "-", f"{min(r.quality for r in res.rooms):.2f}"
                         if res.rooms else "-", " ".join(q)))
    table("Vector mode (Algorithm 1, eqs. 9-10). Paper, Table 4: 8-11 rooms, 2317-14897 iterations, "
          "1.3-45.6 s, m/A about 0.85. Target: under 5 s for 8 rooms, m/A >= 0.85",
          ["program", "set", "seed", "status", "rounds", "iterations", "s", "mean m/A", "min m/A", "m/A per room"],
          rows)
    prog = Program.from_json((EX / "irregular" / "02_program_II.json").read_text())
    cs = ComponentSet.from_json((EX / "irregular" / "06_components_crosses.json").read_text())
    runs = [synthesize_vector(prog, cs, seed=s, time_limit_s=5.0) for s in range(2, 6)]
    print(f"crosses set, program II, seeds 2-5: status ok in {sum(r.status == 'ok' for r in runs)} of {len(runs)}, "
          f"matched in {sum(bool(r.rooms) for r in runs)}, mean m/A "
          f"{statistics.mean(r.mean_quality for r in runs):.3f}, "
          f"median {statistics.median(r.seconds for r in runs):.2f} s "
          f"(before the steered walk, seeds 0-9: ok in 6 of 10, mean m/A 0.83)")


def _tiles_program(scale):
    return Program.from_dict({"schema": 1, "type": "program", "scale_m_per_px": scale,
                              "rooms": [{"name": n, "area_m2": 9.0} for n in "ABCD"],
                              "adjacency": [["A", "B"], ["B", "C"], ["C", "D"], ["D", "A"]]})


def bench_tiles():
    """Six abutting tiles (3 x 2, no lines, white margin): regions against the true rectangles and
    the 4-cycle's topology recounted from the returned outlines."""
    from shapely.geometry import box
    from lib.solvers.irregular.synthetic import tiles_image
    from lib.solvers.irregular.topology import shared_edge_m
    s = 0.05
    img, truth = tiles_image()
    H = truth.shape[0]
    rects = []
    for k in range(6):
        rows, cols = np.nonzero(truth == k)
        rects.append(box(cols.min() * s, (H - rows.max() - 1) * s, (cols.max() + 1) * s, (H - rows.min()) * s))
    prog = _tiles_program(s)
    rows = []
    for method in ("srm", "graph"):
        t = time.perf_counter()
        seg = segment_image(img, regions=12, program=prog, method=method)
        t_seg = time.perf_counter() - t
        worst = max(min(r.polygon.hausdorff_distance(rc) for r in seg.regions) for rc in rects) / s
        area_err = max(abs(max(r.polygon.intersection(rc).area for r in seg.regions) - rc.area) / rc.area
                       for rc in rects)
        t = time.perf_counter()
        res = synthesize_raster(seg, prog, seed=0)
        t_syn = time.perf_counter() - t
        # topology recounted independently on the returned outlines (corner touches count 0)
        recount = [sum(1 for a, b in prog.adjacency
                       if shared_edge_m(*(next(r.polygon for r in lay.rooms if r.name == n) for n in (a, b)),
                                        tol_m=2 * s) < prog.door_m[0]) for lay in res.layouts]
        rows.append((method, len(seg.regions), f"{worst:.1f}", f"{100 * area_err:.1f}%", res.status,
                     ",".join(str(lay.topology_error) for lay in res.layouts), ",".join(map(str, recount)),
                     f"{t_seg:.2f}", f"{t_syn:.2f}"))
    table("Six abutting tiles, 220 x 160 px (before: tendrils, one region spanning four tiles, a 4-cycle "
          "reported T = 0 with two corner-only contacts)",
          ["method", "regions", "worst Hausdorff px", "worst area err", "status", "T reported", "T recounted",
           "segment s", "synthesis s"], rows)


def bench_sketches():
    """Generated hand-drawn plans (wobbly strokes, 1 m door gaps, a label, specks): rooms found,
    area errors per room against the drawn net areas, doors, topology from the returned outlines."""
    from lib.solvers.irregular.sketches import sketch_image
    rows, per_room = [], {}
    for seed in range(5):
        sk = sketch_image(seed)
        prog = Program.from_dict(sk.program_dict())
        for method in ("srm", "graph"):
            t = time.perf_counter()
            seg = segment_image(np.array(sk.rgb), regions=12, program=prog, method=method)
            t_seg = time.perf_counter() - t
            t = time.perf_counter()
            res = synthesize_raster(seg, prog, seed=0)
            t_syn = time.perf_counter() - t
            lay = res.best
            on_room, errs = 0, []
            for r in lay.rooms:
                p = r.polygon.representative_point()
                room = next((x for x in sk.rooms if x.cell_m[0] < p.x < x.cell_m[2] and x.cell_m[1] < p.y < x.cell_m[3]),
                            None)
                if room is not None and room.name == r.name:
                    on_room += 1
                    e = (r.area_m2 - room.area_m2) / room.area_m2
                    errs.append(e)
                    if method == "srm":
                        per_room.setdefault(r.name, []).append(e)
            via = sum(1 for _, _, w in lay.doors if w > 0)
            rows.append((seed, method, seg.method, f"{len(seg.regions)}/{len(sk.rooms)}", f"{len(seg.doors)}/{len(sk.doors)}",
                         res.status, lay.topology_error, f"{via}/{len(prog.adjacency)}", f"{on_room}/{len(sk.rooms)}",
                         f"{100 * max(abs(e) for e in errs):.1f}%" if errs else "-", f"{t_seg:.2f}", f"{t_syn:.2f}"))
    table("Hand-drawn plans, about 530 x 400 px at 0.025 m a pixel (before: 0 regions with SRM and Graph, the "
          "entrance gap joined every room to the outside paper; the issue's sketch: SRM 1 region, Graph a 71 m² "
          "'Corridor' of strokes)",
          ["seed", "asked", "read as", "rooms", "doors", "status", "T (outlines)", "via doors", "on its room",
           "worst area err", "segment s", "synthesis s"], rows)
    table("Sketch area error per room, SRM asked, seeds 0-4 (actual against the drawn net area)",
          ["room", "mean", "worst"],
          [(n, f"{100 * statistics.mean(v):+.1f}%", f"{100 * max(v, key=abs):+.1f}%") for n, v in per_room.items()])


def bench_photographs():
    """The shipped sketch photographed (generated: turned, a shadow, blur, JPEG), from 0.2 to 12 MP:
    time to decode and read it, time to synthesize, and the rooms against the flat scan's."""
    from lib.solvers.irregular import decode_image
    from lib.solvers.irregular.sketches import photograph
    prog = Program.from_json((EX / "irregular" / "07_program_sketch.json").read_text())
    scan = load_image(EX / "images" / "05_sketch.png")
    flat = synthesize_raster(segment_image(scan, regions=12, program=prog), prog, seed=0).best
    rows = []
    for mp, angle, shadow, blur, q in ((0.21, 3.0, 0.55, 1.0, 70), (2.0, -5.0, 0.6, 2.0, 60), (6.0, 4.0, 0.5, 4.0, 80),
                                       (12.0, -4.0, 0.5, 6.0, 60), (12.0, 5.0, 0.65, 3.0, 70)):
        ph = photograph(scan, prog.scale_m_per_px, angle_deg=angle, megapixels=mp, shadow=shadow, blur_px=blur,
                        jpeg_quality=q, seed=3)
        p2 = Program.from_dict(dict(prog.to_dict(), scale_m_per_px=ph.scale_m_per_px))
        reads = []
        for _ in range(3):
            t = time.perf_counter()
            seg = segment_image(decode_image(ph.jpeg), regions=12, program=p2)
            reads.append(time.perf_counter() - t)
        t = time.perf_counter()
        res = synthesize_raster(seg, p2, seed=0)
        t_syn = time.perf_counter() - t
        got = {r.name: r.polygon for r in res.best.rooms}
        ious = [ph.scan_to_photo_m(r.polygon, scan.shape[0]).intersection(got[r.name]).area
                / ph.scan_to_photo_m(r.polygon, scan.shape[0]).union(got[r.name]).area for r in flat.rooms]
        rows.append((f"{ph.size_px[0]}x{ph.size_px[1]}", f"{angle:+g}", f"{shadow:g}", f"{blur:g}", q,
                     f"{len(ph.jpeg) / 1e6:.2f}", seg.method, f"{len(seg.regions)}/5", f"{len(seg.doors)}/5",
                     res.status, res.best.topology_error, f"{min(ious):.3f}", f"{statistics.median(reads):.2f}",
                     f"{t_syn:.2f}"))
    table("Photographed sketch (examples/images/05_sketch.png photographed by sketches.photograph; "
          "target: a 12 MP photo decoded and read in under 5 s; before: the shadowed photographs were "
          "not taken for drawings, 3 of 4 test photographs lost rooms)",
          ["photo px", "turn °", "shadow", "blur px", "JPEG q", "MB", "read as", "rooms", "doors", "status", "T",
           "min IoU vs scan", "decode+read s", "synthesis s"], rows)


if __name__ == "__main__":
    t0 = time.perf_counter()
    bench_upload_safety()
    bench_tiles()
    bench_sketches()
    bench_photographs()
    bench_segmentation()
    bench_annealing()
    bench_room_sizes()
    bench_area_errors()
    bench_matching()
    bench_vector()
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")
