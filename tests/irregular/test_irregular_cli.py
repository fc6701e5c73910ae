"""The command-line contract of issue 6 (python -m lib.solvers.irregular VERB ...)."""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from lib.solvers.irregular.__main__ import main
from lib.solvers.irregular.synthetic import framed, grid_image, png_bytes

ROOT = pathlib.Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "irregular"


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def grid_png(tmp_path_factory):
    path = tmp_path_factory.mktemp("img") / "grid.png"
    img, _ = framed(*grid_image(240, 150, cols=4, rows=3, line_px=2, seed=1))
    path.write_bytes(png_bytes(img))
    return path


@pytest.fixture(scope="module")
def small_program(tmp_path_factory):
    path = tmp_path_factory.mktemp("prog") / "p.json"
    path.write_text(json.dumps({"schema": 1, "rooms": [{"name": "C", "area_m2": 9}, {"name": "A", "area_m2": 6},
                                                       {"name": "B", "area_m2": 6}],
                                "adjacency": [["C", "A"], ["C", "B"]], "scale_m_per_px": 0.06}))
    return path


def test_segment_prints_regions_in_metres(capsys, grid_png):
    code, out, err = run(capsys, "segment", grid_png, "--regions", "20", "--scale", "0.06")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert len(data["regions"]) == 12
    for r in data["regions"]:
        assert r["area_m2"] == pytest.approx(r["pixels"] * 0.06 ** 2, rel=1e-3)
        assert len(r["polygon"]) >= 4


def test_raster_prints_the_contract(capsys, grid_png, small_program):
    code, out, err = run(capsys, "raster", small_program, grid_png, "--seed", "2", "--iterations", "500",
                         "--time-limit", "20")
    assert code == 0, err
    data = json.loads(out)
    assert {"rooms", "topology_error", "geometric_cost", "iterations", "seconds"} <= set(data)
    assert data["topology_error"] == 0 and data["status"] == "ok"
    assert [r["name"] for r in data["rooms"]] == ["C", "A", "B"]
    for r in data["rooms"]:
        assert {"name", "region", "area_m2", "cost", "polygon"} <= set(r)
    assert data["geometric_cost"] == pytest.approx(sum(r["cost"] for r in data["rooms"]), abs=1e-3)
    for r in data["rooms"]:
        assert r["area_error"] == pytest.approx((r["area_m2"] - r["desired_area_m2"]) / r["desired_area_m2"], abs=1e-3)
        assert 0 <= r["shape_cost"] <= r["cost"] + 1e-6
    assert data["mean_area_error"] == pytest.approx(sum(abs(r["area_error"]) for r in data["rooms"]) / 3, abs=1e-3)


def test_match_prints_a_verified_mapping(capsys, tmp_path):
    P = [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
    Q = [[0, 1, 0, 0], [1, 0, 1, 1], [0, 1, 0, 0], [0, 1, 0, 0]]
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"P": P, "Q": Q}))
    code, out, _ = run(capsys, "match", path)
    data = json.loads(out)
    assert code == 0 and data["valid"] is True
    t = data["mapping"]
    assert len(set(t)) == 3 and t[1] == 1
    assert all(Q[t[i]][t[j]] for i in range(3) for j in range(3) if P[i][j])


def test_vector_prints_rooms_with_m_over_a(capsys):
    code, out, err = run(capsys, "vector", EX / "02_program_II.json", EX / "03_components_bars_T_L.json",
                         "--seed", "0", "--time-limit", "3")
    assert code == 0, err
    data = json.loads(out)
    assert len(data["rooms"]) == 7
    for r in data["rooms"]:
        assert 0 < r["m_over_A"] <= 1 and len(r["polygon"]) >= 3 and len(r["template"]) == 4


@pytest.mark.parametrize("make, words", [
    (lambda d: (d / "missing.png", None), "cannot read"),
    (lambda d: (d / "text.png", b"not an image"), "not a PNG or JPEG"),
    (lambda d: (d / "empty.png", b""), "empty"),
])
def test_bad_image_exits_2_with_one_line(capsys, tmp_path, small_program, make, words):
    path, data = make(tmp_path)
    if data is not None:
        path.write_bytes(data)
    code, out, err = run(capsys, "raster", small_program, path)
    assert code == 2 and out == ""
    assert words in err and err.count("\n") == 1


def test_bad_program_exits_2_naming_the_field(capsys, tmp_path, grid_png):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"schema": 1, "rooms": [{"name": "A", "area_m2": -3}]}))
    code, out, err = run(capsys, "raster", path, grid_png)
    assert code == 2 and "rooms[0].area_m2" in err and err.count("\n") == 1


def test_impossible_program_exits_2(capsys, tmp_path, grid_png):
    path = tmp_path / "k5.json"
    names = [f"R{i}" for i in range(5)]
    path.write_text(json.dumps({"schema": 1, "rooms": [{"name": n, "area_m2": 5} for n in names],
                                "adjacency": [[a, b] for i, a in enumerate(names) for b in names[i + 1:]],
                                "scale_m_per_px": 0.06}))
    code, _, err = run(capsys, "raster", path, grid_png)
    assert code == 2 and "not planar" in err


@pytest.mark.parametrize("args", [["segment"], ["frobnicate"], ["segment", "x.png", "--regions", "0"],
                                  ["raster", "p.json", "i.png", "--time-limit", "nan"]])
def test_bad_arguments_exit_2_with_one_line(capsys, args):
    code, out, err = run(capsys, *args)
    assert code == 2 and out == "" and err.count("\n") == 1


def test_match_with_bad_matrix_exits_2(capsys, tmp_path):
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"P": [[0, 1], [0, 0]], "Q": [[0]]}))
    code, _, err = run(capsys, "match", path)
    assert code == 2 and "symmetric" in err


def test_module_runs_as_a_program():
    out = subprocess.run([sys.executable, "-m", "lib.solvers.irregular", "segment", "/nonexistent.png"],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.startswith("error: cannot read") and "Traceback" not in out.stderr


def test_raster_reads_the_example_sketch_as_a_plan(capsys):
    """The hand-drawn example: strokes read as walls, every connection through a drawn door,
    contacts and doors in the JSON."""
    code, out, _ = run(capsys, "raster", EX / "07_program_sketch.json", ROOT / "examples" / "images" / "05_sketch.png")
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "ok" and data["method"] == "sketch" and data["topology_error"] == 0
    assert any("hand-drawn" in n for n in data["notes"])
    assert len(data["doors"]) == len(data["contacts"]) == 4
    assert all(0.85 <= d["width_m"] <= 1.15 for d in data["doors"])
    assert all(c["shared_m"] >= 0.9 for c in data["contacts"])


def test_segment_lists_the_doors_of_a_sketch(capsys):
    code, out, _ = run(capsys, "segment", ROOT / "examples" / "images" / "05_sketch.png", "--scale", "0.025",
                       "--regions", "12")
    assert code == 0
    data = json.loads(out)
    assert data["method"] == "sketch" and len(data["regions"]) == 5 and len(data["doors"]) == 5
    assert sum(-1 in d["regions"] for d in data["doors"]) == 1  # the entrance, from the outside
