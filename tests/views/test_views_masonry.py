"""lib/views/masonry.py: projection, culling, painter's order, picking priority, overlays, plot."""
import math
from dataclasses import replace

import numpy as np
import pytest

from lib.views.interaction import ViewTransform
from lib.solvers.masonry.gradient import analyze_and_gradient
from lib.solvers.masonry.generators import box_block, semicircular_arch, t_shape
from lib.model import Assembly
from lib.views.draw import Poly, to_svg
from lib.views.masonry import (BLOCK_COLOUR, COMPRESSION_COLOUR, CONSTRAINT_COLOURS, GRADIENT_COLOUR, PIXELS,
                               SELECTION_COLOUR, TENSION_COLOUR, Analysed, Camera, MasonryView, pick, plot_scene,
                               plot_values, scene, visible_faces)

SIDE = MasonryView(camera=Camera(yaw=0.0, pitch=0.0, center=(0, 0, 1)),
                   transform=ViewTransform(100.0, 400.0, 300.0), width_px=800, height_px=600)


def _cube():
    return Assembly((box_block("ground", (-2, -2, -1), (4, 4, 1), support=True),
                     box_block("c", (0, 0, 0), (1, 1, 1))), name="cube")


def test_camera_projects_and_orbits():
    cam = Camera(yaw=0.0, pitch=0.0)
    # looking along +y: x stays right, z stays up, y is depth
    assert cam.project([[1.0, 2.0, 3.0]]).tolist() == [[1.0, 2.0, 3.0]]
    turned = Camera(yaw=math.pi / 2, pitch=0.0)
    assert turned.project([[1.0, 0.0, 0.0]])[0] == pytest.approx([0.0, 1.0, 0.0])
    assert cam.orbit(100, 0).yaw == pytest.approx(1.0) and cam.orbit(0, 1000).pitch == 1.5


def test_a_cube_in_a_general_view_shows_three_faces():
    v = MasonryView(camera=Camera(yaw=0.4, pitch=0.3, center=(0.5, 0.5, 0.5)),
                    transform=ViewTransform(100.0, 400.0, 300.0))
    faces, cols = visible_faces(_cube(), v)
    assert sum(f.block == 1 for f in faces) == 3
    assert all(c.startswith("#") and len(c) == 7 for c in cols)


def test_painter_order_and_pick_priority_nearest_face_first():
    """Seen from the side, the T's bar (x −1…1.2 m, z 1…1.3 m) sits on the stem (x 0…0.6 m):
    the front faces are drawn last, and a pixel over the bar picks the bar."""
    a = t_shape()
    faces, _ = visible_faces(a, SIDE)
    depths = [f.depth for f in faces]
    assert depths == sorted(depths, reverse=True)
    assert pick(a, SIDE, 400 - 50, 300 - 15) == 1
    assert pick(a, SIDE, 400 + 30, 300 + 50) == 0
    assert pick(a, SIDE, 10, 10) is None


def test_pick_prefers_the_nearer_of_two_overlapping_blocks():
    near = box_block("near", (0, 0, 0), (1, 1, 1))
    far = box_block("far", (0, 3, 0), (1, 1, 1))       # straight behind along +y
    a = Assembly((box_block("g", (-1, -1, -1), (3, 6, 1), support=True), near, far))
    v = MasonryView(camera=Camera(0.0, 0.0, (0.5, 2.0, 0.5)), transform=ViewTransform(100.0, 400.0, 300.0))
    x, y = v.transform.to_screen(0.0, 0.0)              # projected (x', z') of the blocks' middle
    assert pick(a, v, x, y) == 1


def test_scene_colours_constraints_selection_and_background():
    a = t_shape()
    v = SIDE.with_constraint("bar", "fix")
    v = v.__class__(**{**v.__dict__, "selection": "bar"})
    prims = scene(a, None, v)
    assert isinstance(prims[0], Poly) and prims[0].fill == "#fbfcfe"
    fills = {p.fill for p in prims if isinstance(p, Poly) and p.fill}
    r, g, b = (int(CONSTRAINT_COLOURS["fix"][i:i + 2], 16) for i in (1, 3, 5))
    assert any(abs(int(f[1:3], 16) - r * 0.55) < r * 0.46 and int(f[1:3], 16) > int(f[3:5], 16) for f in fills)
    assert any(p.stroke == SELECTION_COLOUR for p in prims if isinstance(p, Poly))
    assert not any(p.fill in (TENSION_COLOUR, COMPRESSION_COLOUR) for p in prims if isinstance(p, Poly))


def test_with_constraint_keeps_one_constraint_per_block():
    v = MasonryView().with_constraint("b", "fix").with_constraint("b", "volume").with_constraint("c", "fix")
    assert v.constraint_of("b") == "volume" and v.groups()["fix"] == ["c"]
    assert v.with_constraint("b", None).constraint_of("b") is None
    with pytest.raises(ValueError, match="constraint"):
        v.with_constraint("b", "glue")


def test_overlays_of_an_infeasible_model():
    """The leaning T: the joint pulls (blue) and the gradient arrows show (yellow)."""
    a = t_shape(bar_left_m=-2.0)
    r, g = analyze_and_gradient(a)
    prims = scene(a, Analysed(r, g), SIDE)
    polys = [p for p in prims if isinstance(p, Poly)]
    assert any(p.fill == TENSION_COLOUR and p.alpha < 1 for p in polys)
    assert any(p.stroke == GRADIENT_COLOUR for p in polys)
    assert not any(p.fill == COMPRESSION_COLOUR for p in polys)


def test_a_standing_model_shows_compression_and_no_gradient():
    a = semicircular_arch()
    r, g = analyze_and_gradient(a)
    assert r.feasible
    v = MasonryView().fitted(a)
    polys = [p for p in scene(a, Analysed(r, g), v) if isinstance(p, Poly)]
    assert sum(p.fill == COMPRESSION_COLOUR for p in polys) == len(r.interfaces)
    assert not any(p.stroke == GRADIENT_COLOUR for p in polys)
    hidden = MasonryView(show_forces=False).fitted(a)
    assert not any(p.fill == COMPRESSION_COLOUR for p in scene(a, Analysed(r, g), hidden) if isinstance(p, Poly))


def test_fitted_view_shows_the_whole_model_inside_the_canvas():
    a = semicircular_arch()
    v = MasonryView().fitted(a)
    pts = np.concatenate([f.points for f in visible_faces(a, v)[0]])
    assert pts[:, 0].min() >= 0 and pts[:, 0].max() <= v.width_px
    assert pts[:, 1].min() >= 0 and pts[:, 1].max() <= v.height_px


def test_the_scene_exports_through_the_one_backend():
    a = t_shape()
    svg = to_svg(scene(a, None, SIDE), PIXELS, 800, 600)
    assert svg.startswith("<svg") and svg.count("<polygon") == 3   # background and the two front faces
    assert BLOCK_COLOUR not in svg        # faces are shaded, never the flat base colour


class _R:
    status = "optimal"

    def __init__(self, y, e):
        self.y, self.e = y, e

    def value(self, metric):
        return self.y if metric == "torque" else self.e


def test_plot_values_end_with_the_reported_y():
    assert plot_values((), None) == ()
    assert plot_values((), _R(2.0, 5.0)) == (2.0,)
    assert plot_values((27.0, 7.1, 0.175), _R(0.151, 1.0)) == (27.0, 7.1, 0.151)
    assert plot_values((27.0, 0.5), _R(0.151, 1.0), "tension") == (27.0, 1.0)


def test_plot_scene_labels_the_last_value():
    texts = [p.text for p in plot_scene((27.0, 7.09, 0.151)) if hasattr(p, "text")]
    assert "0.151" in texts and "27" in texts
    assert [p.text for p in plot_scene(()) if hasattr(p, "text")] == ["no result yet"]


def test_selected_voussoir_joints_balance_its_weight_in_force_and_moment():
    """Issue 16 §3, statics: on the 12-voussoir arch every voussoir's joint forces (normal and
    friction, as listed for the selection) balance its weight in force and in moment, and a
    standing arch needs no tension anywhere."""
    import numpy as np
    from lib.solvers.masonry import analyze
    from lib.solvers.masonry.make import make
    from lib.views.masonry import block_forces, describe_block, holding_back
    a = make("arch", {"voussoirs": 12, "thickness_ratio": 0.15})
    r = analyze(a)
    for k in range(12):
        bf = block_forces(r, f"v{k}", a.friction)
        assert len(bf.joints) == 2
        assert np.linalg.norm(bf.residual_kN) < 1e-6 * bf.weight_kN
        assert np.linalg.norm(bf.residual_moment_kNm) < 1e-6 * bf.weight_kN * 5.0
        assert all(j.normal_kN > 0 and not j.tension_points and j.friction_use < 1 for j in bf.joints)
        # vertical equilibrium by hand: the z-components of the joint forces carry the weight
        assert sum(j.force_kN[2] for j in bf.joints) == pytest.approx(bf.weight_kN, rel=1e-9)
    # the springing: its joint with the ground takes half the arch's weight vertically
    v0 = block_forces(r, "v0", a.friction)
    ground = next(j for j in v0.joints if j.other == "ground")
    assert ground.force_kN[2] == pytest.approx(6 * v0.weight_kN, rel=1e-6)
    assert holding_back(r, a.friction).joints == ()
    assert "balance the weight" in describe_block(v0)[-1]


def test_the_selected_ground_carries_the_whole_weight_and_has_none_of_its_own():
    """A selected support listed its own weight (3.61e+03 kN for a sent building's ground) and
    said its forces balance it: the ground is nobody's load. It now says what rests on it, which
    on the standing 12-voussoir arch is the arch's whole weight (vertical equilibrium)."""
    from lib.solvers.masonry import analyze
    from lib.solvers.masonry.make import make
    from lib.views.masonry import MasonryState, block_sentence, selected_html
    a = make("arch", {"voussoirs": 12, "thickness_ratio": 0.15})
    r = analyze(a)
    k = next(i for i, b in enumerate(a.blocks) if b.support)
    ground = a.blocks[k].id
    weight = sum(b.weight_kN for b in r.blocks if not b.support)
    s = MasonryState(a, analysis=r)
    s = replace(s, view=replace(s.view, selection=ground))
    text = selected_html(s)
    assert f"carries {weight:.4g} kN of what rests on it" in text, text
    assert "balance the weight" not in text and "weight" not in block_sentence(s, k)
    assert block_sentence(s, k) == f"Block {ground} (support)"


def test_thin_arch_names_the_joints_and_blocks_that_hold_it_back():
    """At t/R = 0.09 the 12-voussoir arch cannot stand: the hinges of its collapse (crown,
    haunches, springings) need tension; the joints are named with it, symmetric pairs alike."""
    from lib.solvers.masonry import analyze
    from lib.solvers.masonry.make import make
    from lib.views.masonry import block_forces, describe_holding_back, holding_back
    a = make("arch", {"voussoirs": 12, "thickness_ratio": 0.09})
    r = analyze(a)
    h = holding_back(r, a.friction)
    names = {frozenset(j) for j, _ in h.joints}
    assert frozenset(("v5", "v6")) in names                      # the crown joint
    assert {frozenset(("v1", "v2")), frozenset(("v9", "v10"))} <= names   # the haunches, both sides
    t = dict((frozenset(j), x) for j, x in h.joints)
    assert t[frozenset(("v1", "v2"))] == pytest.approx(t[frozenset(("v9", "v10"))], rel=1e-4)
    assert "v5–v6" in describe_holding_back(h)
    crown = block_forces(r, "v5", a.friction)
    j = next(j for j in crown.joints if j.other == "v6")
    assert j.tension_kN > 0.1 and j.tension_points


def test_the_ground_plate_is_painted_before_the_blocks_that_stand_on_it():
    """Issue 20 #11: the 576-block torus's far half is farther from the camera than the plate's
    centre, so by centre depth the plate's top was painted over it. Seen from above, the plate's
    top is painted first; seen from below, its bottom hides the blocks and is painted last."""
    import pathlib
    from lib.views.masonry import Camera, MasonryView, visible_faces
    path = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies" / "10_half_torus_576.json"
    a = Assembly.from_json(path.read_text())
    ground = [b.id for b in a.blocks].index("ground")
    view = MasonryView().fitted(a)

    def widest_plate_face(faces):        # the top (from above) or the bottom (from below)
        def area(f):
            x, y = f.points[:, 0], f.points[:, 1]
            return abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))) / 2
        return max((i for i, f in enumerate(faces) if f.block == ground), key=lambda i: area(faces[i]))

    faces, _ = visible_faces(a, view)
    free = [i for i, f in enumerate(faces) if f.block != ground]
    assert widest_plate_face(faces) < min(free)
    below = replace(view, camera=Camera(view.camera.yaw, -0.4, view.camera.center))
    faces, _ = visible_faces(a, below)
    free = [i for i, f in enumerate(faces) if f.block != ground]
    assert widest_plate_face(faces) > max(free)


# -- the tab's state, pure (issue 19): clicks, Undo's view, the settings kept for a reload --------------
def _state():
    from lib.views.masonry import MasonryState
    from lib.solvers.masonry.generators import arch_on_columns
    a = arch_on_columns()
    return MasonryState(a, view=MasonryView().fitted(a))


def test_a_click_selects_and_toggles_the_modes_constraint_and_a_support_takes_none():
    from lib.views.masonry import clicked, constraint_removed
    s = replace(_state(), mode="fix")
    k = [b.id for b in s.assembly.blocks].index("v2")
    s1, text = clicked(s, k)
    assert s1.view.selection == "v2" and s1.view.constraint_of("v2") == "fix" and text == "Block v2: fix constraint set"
    s2, text = clicked(s1, k)
    assert s2.view.constraint_of("v2") is None and text.endswith("fix constraint removed")
    ground = next(i for i, b in enumerate(s.assembly.blocks) if b.support)
    s3_, text = clicked(s, ground)
    assert s3_.view.constraints == frozenset() and "takes no constraint" in text
    s4, text = constraint_removed(s1)
    assert s4.view.constraint_of("v2") is None and text == "Block v2: fix constraint removed"
    assert constraint_removed(s4)[1] == "Block v2 has no constraint to remove"
    assert clicked(s1, None)[0].view.selection is None


def test_undo_brings_back_the_model_and_keeps_the_settings():
    from lib.views.masonry import is_another_model, opened, restored
    from lib.solvers.masonry.generators import shell
    past = replace(_state(), running="Analysis", job=3, live=(1.0,))
    current = replace(past, mode="volume", gamma=2.0, tilt_azimuth_deg=90.0,
                      view=past.view.with_constraint("v2", "rigid").with_constraint("nope", "fix"))
    back = restored(past, current)
    assert back.assembly is past.assembly and back.running == "" and back.job == 0 and back.live == ()
    assert (back.mode, back.gamma, back.tilt_azimuth_deg) == ("volume", 2.0, 90.0)
    assert back.view.constraints == frozenset({("v2", "rigid")})       # a block the model has
    assert not is_another_model(past, current)
    other = opened(current, shell())
    assert is_another_model(other, current) and other.view.constraints == frozenset()
    assert other.mode == "volume" and other.analysis is None and other.message.startswith("Analysing shell")
    # another metric since: the result of the old one is not shown for it
    assert restored(replace(past, analysis="old"), replace(current, metric="tension")).analysis is None


def test_the_settings_round_trip_and_untrusted_ones_are_checked():
    from lib.solvers.masonry.make import MAKERS
    from lib.views.masonry import settings_of, with_settings
    s = replace(_state(), mode="thickness", metric="tension", gamma=0.5, max_iter=7, tilt_azimuth_deg=270.0,
                make=("dome", (("meridians", 8),)))
    s = replace(s, view=replace(s.view.with_constraint("v1", "fix"), show_gradient=False))
    blank = _state()
    back = with_settings(blank, settings_of(s), MAKERS)
    assert settings_of(back)["make"]["name"] == "dome" and dict(back.make[1])["meridians"] == 8
    assert {k: v for k, v in settings_of(back).items() if k != "make"} == \
        {k: v for k, v in settings_of(s).items() if k != "make"}
    for bad in ({"mode": "glue"}, {"max_iter": 0}, {"max_iter": 1.5}, {"gamma": True}, {"tilt_azimuth_deg": -1},
                {"make": {"name": "dome", "params": {"meridians": 1000}}}, {"make": {"name": "x", "params": {}}},
                {"show_forces": 1}, {"constraints": [["v1", "glue"]]}):
        assert settings_of(with_settings(blank, bad, MAKERS)) == settings_of(blank), bad


def test_tilted_gravity_leans_by_the_angle_and_ends_at_the_centre():
    from lib.views.masonry import model_radius, tilted_gravity
    a = Assembly((box_block("ground", (-3, -3, -1), (6, 6, 1), support=True), box_block("p", (0, 0, 0), (1, 1, 3))))
    start, v = tilted_gravity(a, (90.0, 30.0, ("p",)))
    centre, radius = model_radius(a)
    assert start + v == pytest.approx(centre) and np.linalg.norm(v) == pytest.approx(0.6 * radius)
    assert math.degrees(math.atan2(math.hypot(v[0], v[1]), -v[2])) == pytest.approx(30.0)
    assert v[1] > 0 and abs(v[0]) < 1e-12


def test_docstring_examples_of_the_view_are_exact():
    import doctest

    import lib.views.masonry as module
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 3 and result.failed == 0


def test_the_selection_colour_is_none_of_the_legends_colours():
    """A selected block was tinted #1f6feb, a blue 22 apart (RGB distance) from the tension blue
    #285ae6: a student read the selected ground as a support in tension. Every colour the legend
    gives a meaning is far (over 120 in RGB) from the selection's."""
    from lib.views import masonry as M

    def rgb(h):
        return np.array([int(h[i:i + 2], 16) for i in (1, 3, 5)], dtype=float)
    meaning = {"tension": M.TENSION_COLOUR, "compression": M.COMPRESSION_COLOUR, "gradient": M.GRADIENT_COLOUR,
               "tilt": M.TILT_COLOUR, "block": M.BLOCK_COLOUR, "support": M.SUPPORT_COLOUR, **M.CONSTRAINT_COLOURS}
    near = {k: round(float(np.linalg.norm(rgb(c) - rgb(M.SELECTION_COLOUR)))) for k, c in meaning.items()}
    assert min(near.values()) > 120, near
