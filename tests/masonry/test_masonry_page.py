"""The Masonry tab driven headless: documents, clicks on blocks, orbit, Step/Optimize/Undo."""
import pytest

from lib.model import Assembly
from lib.solvers.masonry.generators import arch_on_columns, shell, t_shape
from lib.widgets.masonry_page import MasonryPage
from lib.widgets.masonry_view import Camera, build_scene, pick
from lib.widgets.page import FakeApp


@pytest.fixture
def page():
    app = FakeApp()
    p = MasonryPage(app)
    app.wait()
    return p


def test_opens_shows_analysis_and_refuses_other_documents(page):
    assert page.analysis is not None and not page.analysis.feasible
    assert "infeasible" in page.info.value
    with pytest.raises(ValueError, match="assembly"):
        page.set_document("not an assembly")
    broken = Assembly(tuple(b.__class__(b.id, b.vertices, b.faces, False) for b in t_shape().blocks))
    with pytest.raises(ValueError, match="no support"):
        page.set_document(broken)
    assert page.document().name.startswith("T")


def _block_pixel(page, block_id):
    scene = page._scene()
    k = [b.id for b in page.assembly.blocks].index(block_id)
    for scr, _, kk in reversed(scene.polygons):
        if kk == k:
            c = scr.mean(0)
            if pick(scene, *c) == k:
                return c
    raise AssertionError("block not visible")


def test_click_on_block_sets_and_clears_a_constraint(page):
    page.set_document(arch_on_columns())
    page.app.wait()
    page.mode.value = "fix"
    x, y = _block_pixel(page, "v2")
    page.view.simulate("mouse_down", x, y)
    page.view.simulate("mouse_up", x, y)
    assert page.constraints["fix"] == {"v2"}
    page.view.simulate("mouse_down", x, y)
    page.view.simulate("mouse_up", x, y)
    assert page.constraints["fix"] == set()


def test_drag_orbits_the_camera(page):
    yaw = page.camera.yaw
    page.view.simulate("mouse_down", 300, 200)
    for dx in (10, 40, 80):
        page.view.simulate("mouse_move", 300 + dx, 200)
    page.view.simulate("mouse_up", 380, 200)
    assert page.camera.yaw != yaw


def test_optimize_makes_the_arch_stand_and_undo_goes_back(page):
    page.set_document(arch_on_columns())
    page.app.wait()
    before = page.assembly
    page.optimize_button.click()
    page.app.wait(120)
    page.app.wait(120)
    assert page.assembly is not before
    assert page.analysis is not None and page.analysis.feasible
    assert len(page.iterations) >= 2 and page.iterations[-1] < page.iterations[0]
    page.undo_button.click()
    page.app.wait()
    assert page.assembly is before


def test_fixed_block_stays_put_through_step(page):
    page.set_document(arch_on_columns())
    page.app.wait()
    page.constraints["fix"] = {"colL0", "colR0"}
    page.step_button.click()
    page.app.wait(120)
    page.app.wait(120)
    a0 = arch_on_columns()
    for b0, b1 in zip(a0.blocks, page.assembly.blocks):
        if b0.id in ("colL0", "colR0"):
            assert b1.vertices == b0.vertices


def test_scene_painter_order_and_pick():
    """Two stacked boxes seen from the side: the near face is picked, far faces come first."""
    a = t_shape()
    cam = Camera(yaw=0.0, pitch=0.0, center=(0, 0, 1))
    sc = build_scene(a, cam, lambda x, z: (400 + 100 * x, 300 - 100 * z))
    assert len(sc.polygons) >= 2
    # the bar (block 1, x in [-1, 1.2] m, z in [1, 1.3] m) sits on the stem (x in [0, 0.6] m)
    assert pick(sc, 400 - 50, 300 - 15) == 1
    assert pick(sc, 400 + 30, 300 + 50) == 0
    assert pick(sc, 10, 10) is None


def test_svg_export(page):
    svg = page.svg()
    assert svg.startswith("<svg") and svg.count("<polygon") >= 3


def test_plot_follows_the_iterations_live(page):
    # the shell of Fig. 12 takes three steps (the arch now stands after one)
    page.set_document(shell())
    page.app.wait()
    page.optimize_button.click()
    page.app.wait(120)
    page.app.wait(120)
    assert len(page.live) >= 3 and page.live[0] == pytest.approx(page.iterations[0])
    assert page.live == pytest.approx(page.iterations)


def test_plot_redraws_when_a_browser_connects(page):
    page.iterations = [1.0, 0.1, 0.01]
    sent = []
    mgr = page.plot._canvas_manager
    orig = mgr._send_custom
    mgr._send_custom = lambda *a, **k: (sent.append(a), orig(*a, **k))
    try:
        page.plot._handle_custom_msg({"event": "client_ready"}, [])
    finally:
        mgr._send_custom = orig
    assert sent
