"""The Masonry tab driven headless: one state, one render, jobs that cancel, clicks, keys, the 3D view.

A click in the browser's WebGL view reaches Python as the triangle it hit
(``View3D.pick_triangle``), a key pressed on it as the view's key message (``View3D.press_key``):
the tests send those, as the browser does.
"""
import base64
import re

import numpy as np
import pytest

from lib.model import Assembly
from lib.solvers.masonry.generators import arch_on_columns, half_torus, semicircular_arch, shell, t_shape
from lib.views import scene3d as s3
from lib.widgets.masonry_page import MasonryPage
from lib.widgets.page import FakeApp
from tests.masonry.masonry_helpers import HeldApp


@pytest.fixture
def page():
    app = FakeApp()
    p = MasonryPage(app)
    p.wait_idle()
    return p


def _shown_y(page):
    m = re.search(r"archistat-masonry-y'>([^<]+)<", page.info.value)
    return float(m.group(1)) if m else None


def _plot_values(page):
    from lib.views.masonry import plot_values
    s = page.state
    return plot_values(s.iterations, s.analysis, s.metric)


def test_opens_shows_analysis_and_refuses_other_documents(page):
    assert page.state.analysis is not None and not page.state.analysis.feasible
    assert "does not stand" in page.info.value
    with pytest.raises(ValueError, match="assembly"):
        page.set_document("not an assembly")
    broken = Assembly(tuple(b.__class__(b.id, b.vertices, b.faces, False) for b in t_shape().blocks))
    with pytest.raises(ValueError, match="no support"):
        page.set_document(broken)
    assert page.document().name.startswith("T")
    assert page.state.analysis is not None and "does not stand" in page.info.value   # as it was


def test_new_example_clears_plot_and_info_at_once():
    """Finding 5: the previous model's plot and info never stand for the new one."""
    app = HeldApp()
    p = MasonryPage(app)
    app.run(0)
    p.optimize_button.click()
    app.run(1)
    assert len(p.state.iterations) >= 2 and "T (Fig. 3)" in p.info.value
    p.set_document(shell())                   # its analysis is held: look before it ends
    assert p.state.analysis is None and p.state.iterations == () and _plot_values(p) == ()
    assert "shell" in p.info.value and "analysing" in p.info.value and "T (Fig. 3)" not in p.info.value
    assert _shown_y(p) is None
    app.run(2)
    assert "shell" in p.info.value and _plot_values(p) == (pytest.approx(_shown_y(p), rel=1e-3),)


def test_a_stale_result_is_never_shown():
    app = HeldApp()
    p = MasonryPage(app)
    p.set_document(shell())                    # job 1: the shell
    p.set_document(arch_on_columns())          # job 2: the arch
    app.run(1)                                 # the shell's analysis ends late
    assert p.state.analysis is None and "arch" in p.info.value.lower() and "analysing" in p.info.value
    app.run(2)
    assert p.state.analysis is not None and len(p.state.analysis.blocks) == len(arch_on_columns().blocks)


def test_plot_last_value_is_the_reported_y(page):
    """Finding 5: after Optimize on the shell the plot ended at 0.175 while the info said 0.151."""
    page.set_document(shell())
    page.wait_idle()
    page.optimize_button.click()
    page.wait_idle()
    values = _plot_values(page)
    assert len(values) >= 3
    assert values[-1] == page.state.analysis.infeasibility
    assert values[-1] == pytest.approx(_shown_y(page), rel=1e-3)


def test_optimize_that_stops_early_says_why(page):
    page.set_document(shell())
    page.wait_idle()
    page.optimize_button.click()
    page.wait_idle()
    text = page.message.value
    assert "stopped after 2 of 10 iterations" in text and "1%" in text
    assert any("stopped after 2 of 10" in m for _, m in page.app.messages)


def test_switching_example_during_an_analysis_cancels_it_and_starts_the_new_one(page):
    """Finding 5: was refused with "another computation is still running"."""
    page.set_document(half_torus(232))
    page.set_document(shell())
    page.wait_idle(60)
    assert not any("still running" in m for _, m in page.app.messages)
    assert page.state.analysis is not None and "shell" in page.info.value
    assert len(page.state.analysis.blocks) == len(shell().blocks)


def _triangle_of(page, block_id):
    """A triangle of ``block_id`` in the mesh the 3D view shows (what a click on it reports)."""
    mesh = page.view3d.mesh
    k = next(i for i, p in enumerate(mesh.parts) if p.id == block_id)
    return int(np.flatnonzero(mesh.owner == k)[0])


def _click(page, block_id):
    page.view3d.pick_triangle(_triangle_of(page, block_id))


def _key(page, key, ctrl=False):
    page.view3d.press_key(key, ctrl=ctrl)


def test_click_on_block_sets_and_clears_a_constraint(page):
    page.set_document(arch_on_columns())
    page.wait_idle()
    page.mode.value = "fix"
    _click(page, "v2")
    assert page.state.view.groups()["fix"] == ["v2"] and page.state.view.selection == "v2"
    # the view shows it: the block's vertices in the fix colour, tinted toward the selection blue
    k = [b.id for b in page.state.assembly.blocks].index("v2")
    shown = set(page.view3d.mesh.colours[page.view3d.mesh.vertex_owner == k].tolist())
    fixed = s3.block_colours(page.state.assembly, page.state.view.constraints)[k]
    assert shown == {s3.mix_int(int(fixed), s3.rgb_int(s3.SELECTION_COLOUR), 0.55)}
    _click(page, "v2")
    assert page.state.view.groups()["fix"] == []


def test_escape_clears_the_selection_and_delete_removes_the_constraint(page):
    page.set_document(arch_on_columns())
    page.wait_idle()
    page.mode.value = "thickness"
    _click(page, "v3")
    assert page.state.view.constraint_of("v3") == "thickness"
    _key(page, "Delete")
    assert page.state.view.constraint_of("v3") is None and "removed" in page.message.value
    assert page.state.view.selection == "v3"
    _key(page, "Escape")
    assert page.state.view.selection is None


def test_ctrl_z_undoes_a_step(page):
    page.set_document(arch_on_columns())
    page.wait_idle()
    before = page.state.assembly
    page.step_button.click()
    page.wait_idle()
    assert page.state.assembly is not before
    _key(page, "z", ctrl=True)
    assert page.state.assembly is before and page.state.analysis is not None


def test_zoom_buttons_move_the_camera_and_fit_shows_the_whole_model(page):
    # the wheel zooms in the browser alone (tests/browser/test_view3d_browser.py); the buttons
    # move the camera the browser last sent toward its target, and Fit brings back the fitted one
    fitted = page.view3d.camera
    eye, target = np.array(fitted[:3]), np.array(fitted[3:6])
    page.zoom_in.click()
    cam = page.view3d.camera
    assert np.linalg.norm(np.array(cam[:3]) - target) == pytest.approx(np.linalg.norm(eye - target) / 1.25)
    assert cam[3:6] == pytest.approx(fitted[3:6])
    page.zoom_out.click()
    page.zoom_out.click()
    assert np.linalg.norm(np.array(page.view3d.camera[:3]) - target) == pytest.approx(
        np.linalg.norm(eye - target) / 1.25 / 0.8 / 0.8)
    page.fit_button.click()
    assert page.view3d.camera == pytest.approx(fitted)


def test_an_orbit_in_the_browser_is_kept_through_a_step_and_a_new_model_is_fitted(page):
    """The browser orbits and sends its camera on release; the page's renders (a click, a Step's
    result) keep it, and only a new document fits the camera to the model again."""
    page.set_document(arch_on_columns())
    page.wait_idle()
    fitted = page.view3d.camera
    orbited = [fitted[0] + 3.0, fitted[1] - 2.0, fitted[2] + 1.0, *fitted[3:]]
    page.view3d.plot.camera = orbited                # what the browser sends after a drag
    _click(page, "v3")
    page.step_button.click()
    page.wait_idle()
    assert page.state.assembly is not arch_on_columns() and page.view3d.sent_geometry >= 2
    assert page.view3d.camera == pytest.approx(orbited)
    page.set_document(shell())
    page.wait_idle()
    lo, hi = page.view3d.mesh.bounds()
    assert page.view3d.camera == pytest.approx(s3.fit_camera((lo, hi), 45.0))


def test_optimize_makes_the_arch_stand_and_undo_goes_back(page):
    page.set_document(arch_on_columns())
    page.wait_idle()
    before = page.state.assembly
    page.optimize_button.click()
    page.wait_idle()
    assert page.state.assembly is not before
    assert page.state.analysis is not None and page.state.analysis.feasible
    assert "stands after" in page.message.value
    page.undo_button.click()
    assert page.state.assembly is before


def test_fixed_block_stays_put_through_step(page):
    page.set_document(arch_on_columns())
    page.wait_idle()
    page.mode.value = "fix"
    for bid in ("colL0", "colR0"):
        _click(page, bid)
    page.step_button.click()
    page.wait_idle()
    a0 = arch_on_columns()
    for b0, b1 in zip(a0.blocks, page.state.assembly.blocks):
        if b0.id in ("colL0", "colR0"):
            assert b1.vertices == b0.vertices


def test_project_parts_round_trip(page):
    assert MasonryPage.project_keys == ("assembly",)
    parts = page.project_parts()
    assert set(parts) == {"assembly"} and parts["assembly"] is page.state.assembly
    page.set_project_parts({"assembly": shell()})
    page.wait_idle()
    assert page.document().name == shell().name
    page.set_project_parts({})
    assert page.document().name == shell().name


def test_svg_and_png_export_the_scene(page):
    svg = page.svg()
    assert svg.startswith("<svg") and svg.count("<polygon") >= 3
    assert page.png()[:8] == b"\x89PNG\r\n\x1a\n"


def test_png_button_asks_the_browser_and_export_then_gives_its_picture(page):
    """PNG asks the browser for the WebGL canvas; when it comes, a download link shows and the
    shell's Export (``png()``, which must answer at once) gives that picture instead of the 2D one."""
    import io

    from PIL import Image
    drawn_2d = page.png()
    asked = []
    page.view3d.plot.fetch_screenshot = lambda only_canvas=False: asked.append(only_canvas)
    page.png_button.click()
    assert asked == [True] and "Asking the browser" in page.message.value and page.png_link.value == ""
    buf = io.BytesIO()
    Image.new("RGB", (720, 480), (200, 10, 10)).save(buf, format="PNG")
    page.view3d.plot.screenshot = base64.b64encode(buf.getvalue()).decode()      # the browser's answer
    assert "archistat-masonry-png" in page.png_link.value and "t_fig_3_3d.png" in page.png_link.value
    assert "PNG of the 3D view ready" in page.message.value
    assert page.png() == buf.getvalue() != drawn_2d
    page.png_button.click()
    page.view3d.plot.screenshot = base64.b64encode(b"not a picture").decode()
    assert "sent no PNG" in page.message.value and page.state.message_is_error


def test_canvas_redraws_when_a_browser_connects(page):
    sent = []
    mgr = page.plot._canvas_manager
    orig = mgr._send_custom
    mgr._send_custom = lambda *a, **k: (sent.append(a), orig(*a, **k))
    try:
        page.plot._handle_custom_msg({"event": "client_ready"}, [])
    finally:
        mgr._send_custom = orig
    assert sent


def test_step_during_the_analysis_still_leaves_a_result(page):
    """Step cancels the running analysis of the same model; the model still ends with one."""
    page.set_document(semicircular_arch())       # stands: the step does nothing
    page.step_button.click()
    page.wait_idle()
    assert page.state.analysis is not None and page.state.analysis.feasible
    assert "already stands" in page.message.value


def test_exports_offer_the_assembly_as_dxf(page):
    (label, name, mime, make), = page.exports()
    assert label == "DXF" and name.endswith(".dxf") and mime == "image/vnd.dxf"
    assert b"SECTION" in make()


def test_optimize_on_the_cable_bridge_keeps_the_best_iterate_and_says_so(page):
    """Issue 20 #9: the steps fell to 2.72 with the input's contacts, the last one measured 4.57 as
    a document and was kept without a word. With 5 iterations the 4th is better on its own
    contacts; the tab keeps it, shows its y, and says why the last point is above the steps'."""
    import pathlib
    from lib.solvers.masonry import analyze
    path = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies" / "12_cable_bridge.json"
    page.set_document(Assembly.from_json(path.read_text()))
    page.wait_idle()
    page.max_iter.value = 5
    page.optimize_button.click()
    page.wait_idle()
    import html
    text = html.unescape(page.message.value)
    assert "iteration 4 is kept" in text and "input's contacts" in text
    y = analyze(page.state.assembly).infeasibility
    assert _shown_y(page) == pytest.approx(y, rel=1e-3)
    assert y < 4.6


def test_info_counts_in_words_and_new_is_plainly_named(page):
    """Issue 20 #13: "1 blocks on 1 support(s)"; New made a model named like Fig. 3's example."""
    page.set_document(Assembly(tuple(t_shape().blocks), name="single"))
    page.wait_idle()
    page.set_document(Assembly((t_shape().blocks[1], t_shape().blocks[0]), name="one bar"))
    page.wait_idle()
    assert "1 block on 1 support" in page.info.value
    assert "blocks on" not in page.info.value and "(s)" not in page.info.value
    page.set_document(semicircular_arch())
    page.wait_idle()
    assert "12 blocks on 1 support" in page.info.value
    new = page.new_document()
    assert "Fig" not in new.name and new.name == "new model"
    page.set_document(new)
    page.wait_idle()
    assert page.state.analysis.feasible and "new model" in page.info.value


def test_replacing_the_document_is_one_undoable_step(page):
    """Issue 20 #5: after set_document (Open, Examples, Send) Undo or Ctrl+Z brings back the model
    that was shown, with its result; a second Undo the one before that."""
    first = page.document()
    y_first = page.state.analysis.infeasibility
    arch = semicircular_arch()
    page.set_document(arch)
    page.wait_idle()
    assert not page.undo_button.disabled
    page.set_document(shell())
    page.wait_idle()
    _key(page, "z", ctrl=True)                               # Ctrl+Z on the view
    page.wait_idle()
    assert page.document() is arch and page.state.analysis.feasible
    assert "back to arch of 12 voussoirs" in page.message.value
    page.undo_button.click()
    page.wait_idle()
    assert page.document() is first and page.state.analysis.infeasibility == y_first
    assert page.undo_button.disabled


def test_selected_block_lists_its_joints_and_an_infeasible_model_names_what_holds_it_back(page):
    """Issue 16 §3: a click on a voussoir of the thin arch lists its two joints with normal force,
    friction and the tension the crown joint would need; the info names the joints at fault."""
    import html
    from lib.solvers.masonry.make import make
    page.set_document(make("arch", {"voussoirs": 12, "thickness_ratio": 0.09}))
    page.wait_idle()
    info = html.unescape(page.info.value)
    assert "Needs tension at" in info and "v5–v6" in info
    _click(page, "v5")
    info = html.unescape(page.info.value)
    assert "archistat-masonry-joints" in info
    assert "with v4: normal" in info and "with v6: normal" in info and "of tension at" in info
    assert "balance the weight" in info


def test_the_verdict_shows_before_the_gradient_is_computed(page):
    """Issue 20 #11: the analysis as seen in the tab ends with the verdict and forces; the
    gradient (only the arrows and Step's direction) follows in the same job."""
    seen = []
    original = page.render

    def record(state):
        seen.append((state.analysis is not None, state.gradient is not None, state.message))
        original(state)

    page.render = record
    page.set_document(arch_on_columns())
    page.wait_idle()
    first = next(i for i, (a, _g, _m) in enumerate(seen) if a)
    assert seen[first][1] is False and "computing the gradient" in seen[first][2]
    assert seen[-1][0] and seen[-1][1] and page.state.gradient is not None
    from lib.solvers.masonry.gradient import analyze_and_gradient
    early = []
    res, grad = analyze_and_gradient(arch_on_columns(), on_result=early.append)
    assert early == [res] and grad is not None


def test_the_torus_shows_its_joint_colours_and_a_click_sends_no_geometry_or_overlays_again(page, monkeypatch):
    """Issue 20 #11 and issue 17 §3: the orbit is the browser's (no kernel frame, no backlog);
    the kernel sends the torus once with its joints' colours, and a selection or a constraint
    afterwards sends colours and an outline only: no vertices, no overlays rebuilt."""
    import pathlib
    from lib.widgets import masonry_page
    path = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies" / "10_half_torus_576.json"
    page.set_document(Assembly.from_json(path.read_text()))
    page.wait_idle(120)
    view = page.view3d
    assert view.mesh.n_triangles == sum(len(f) - 2 for b in page.state.assembly.blocks for f in b.faces)
    inter = view._extra["interfaces"]
    joints = set(np.asarray(inter.colors).tolist())
    assert joints & {s3.rgb_int(s3.COMPRESSION_COLOUR), s3.rgb_int(s3.TENSION_COLOUR)}
    assert len(view._overlays.interfaces.parts) == sum(len(i.points) >= 3 for i in page.state.analysis.interfaces)
    built = []
    real = masonry_page.s3.assembly_overlays
    monkeypatch.setattr(masonry_page.s3, "assembly_overlays", lambda *a, **k: built.append(1) or real(*a, **k))
    geometry, colours = view.sent_geometry, view.sent_colours
    _click(page, "t3_4")
    page.mode.value = "fix"
    _click(page, "t3_5")
    assert page.state.view.selection == "t3_5" and page.state.view.constraint_of("t3_5") == "fix"
    assert view.sent_geometry == geometry and view.sent_colours == colours + 2 and built == []
    page.show_forces.value = False                   # a box changes the overlays: rebuilt, joints hidden
    assert built == [1] and not view._extra["interfaces"].visible


def test_tilt_shows_the_angle_the_mode_and_the_blocks_and_draws_gravity_leaning(page):
    """Issue 17 §2 in the tab: a 1 × 1 × 3 m block toward +y topples at atan(1/3) = 18.4°."""
    import html
    from lib.solvers.masonry.generators import box_block
    from lib.views.masonry import TILT_COLOUR
    ground = box_block("ground", (-3, -3, -1), (6, 6, 1), support=True)
    page.set_document(Assembly((ground, box_block("pillar", (0, 0, 0), (1, 1, 3))), name="pillar"))
    page.wait_idle()
    page.tilt_azimuth.value = 90.0
    page.tilt_button.click()
    page.wait_idle()
    text = html.unescape(page.message.value)
    assert "pillar leans 18.4° toward 90° (+y; 0.33 g) before pillar topples" in text
    assert page.state.view.tilt[0] == 90.0 and page.state.view.tilt[2] == ("pillar",)
    prims = page.scene()
    assert any(getattr(p, "stroke", None) == TILT_COLOUR for p in prims)
    assert any(getattr(p, "text", "").startswith("g leans 18.4") for p in prims)
    # in 3D: gravity leans 18.4° from the vertical toward +y, and the pillar is outlined in orange
    arrows = page.view3d._extra["arrows:gravity"]
    (v,) = np.asarray(arrows.vectors, float)
    assert arrows.visible and np.degrees(np.arctan2(np.hypot(v[0], v[1]), -v[2])) == pytest.approx(18.4, abs=0.06)
    assert v[1] > 0 and abs(v[0]) < 1e-6 * np.linalg.norm(v)
    # it ends at the pillar's centre, 1.5 m up: inside the view fitted to the blocks
    assert np.asarray(arrows.origins, float)[0] + v == pytest.approx([0.5, 0.5, 1.5], abs=1e-5)
    assert set(np.asarray(arrows.colors).tolist()) == {s3.rgb_int(TILT_COLOUR)}
    edges = page.view3d._extra["lines:tilt"]
    assert edges.visible and len(edges.vertices) == 24              # the pillar's 12 edges
    page.set_document(semicircular_arch())                # a new model drops the old tilt
    page.wait_idle()
    assert page.state.view.tilt == ()
    assert not page.view3d._extra["arrows:gravity"].visible and not page.view3d._extra["lines:tilt"].visible


def test_contacts_are_found_in_the_background_and_a_loose_block_is_refused_then():
    """The torus's contacts took the kernel 0.96 CPU-s inside set_document, so a click meanwhile
    waited (an example chosen while the torus opened). Now set_document checks the blocks only;
    a block that touches nothing is refused by the job, and the model before it comes back."""
    from lib.solvers.masonry.generators import box_block
    app = HeldApp()
    page = MasonryPage(app)
    app.run(0)
    first = page.document()
    page.set_document(semicircular_arch())
    assert page.document().name.startswith("arch") and page.state.prepared is None   # shown, contacts pending
    app.run(len(app.jobs) - 1)
    assert page.state.analysis.feasible and page.state.prepared is not None
    loose = Assembly((box_block("ground", (0, 0, -1), (4, 4, 1), support=True),
                      box_block("float", (0, 0, 2), (1, 1, 1))), name="loose")
    page.set_document(loose)
    app.run(len(app.jobs) - 1)
    assert page.document().name.startswith("arch") and page.state.analysis.feasible
    import html
    text = html.unescape(page.message.value)
    assert "loose was not opened: block 'float' touches no other block" in text
    assert "arch of 12 voussoirs is back" in text
    page.undo()
    assert page.document() is first                 # the refused model left no undo step


def test_another_count_of_arrows_is_a_new_object_in_the_view(page):
    """k3d's browser side applies an update's arrays one by one and refused the arch's 13
    resultants sent as an update of the T's one ("vectors and origins should have the same
    length", over the whole page): another count is a new object, the old one removed."""
    view = page.view3d
    old = view._extra["arrows:forces"]
    assert len(old.origins) == len(page.state.analysis.interfaces) == 1
    page.set_document(semicircular_arch())
    page.wait_idle()
    new = view._extra["arrows:forces"]
    assert new is not old and len(new.origins) == len(new.vectors) == 13
    assert old not in view.plot.objects and new in view.plot.objects
    page.set_document(semicircular_arch())              # the same count again: updated in place
    page.wait_idle()
    assert view._extra["arrows:forces"] is new


def test_redo_is_a_button_beside_undo(page):
    """Redo was Ctrl+Y on the view alone: a button now, enabled exactly while there is a step undone."""
    first = page.state.assembly
    page.set_document(semicircular_arch(n=12, thickness_m=0.8))
    page.wait_idle()
    second = page.state.assembly
    assert page.redo_button.disabled
    page.undo_button.click()
    page.wait_idle()
    assert page.state.assembly is first and not page.redo_button.disabled
    page.redo_button.click()
    page.wait_idle()
    assert page.state.assembly is second and page.redo_button.disabled


def test_one_contact_face_is_said_in_the_singular(page):
    """The T of Fig. 3 (a bar on a stem) has one contact face: the info said "1 contact faces"."""
    page.set_document(t_shape())
    page.wait_idle()
    assert "1 contact face, analysed" in page.info.value, page.info.value
    page.set_document(semicircular_arch())
    page.wait_idle()
    assert "13 contact faces, analysed" in page.info.value
