"""Models made from parameters (issue 16 §4): known answers, the document round trip, the Make panel."""
import json
import threading

import pytest

from lib.model import Assembly, DocumentError
from lib.solvers.masonry import analyze
from lib.solvers.masonry.make import MAKERS, make, still_generated
from lib.widgets.masonry_page import MasonryPage
from lib.widgets.page import FakeApp
from tests.masonry.masonry_helpers import HeldApp


def test_generated_12_voussoir_arch_flips_between_t_over_r_0103_and_0107():
    """Milankovitch: t/R ≈ 0.1075 for the continuous semicircle; 12 voussoirs (a crown joint)
    stand slightly thinner. The made arch stands at 0.107 and falls at 0.103."""
    assert analyze(make("arch", {"voussoirs": 12, "thickness_ratio": 0.107})).feasible
    thin = analyze(make("arch", {"voussoirs": 12, "thickness_ratio": 0.103}))
    assert not thin.feasible and thin.least_tension_kN > 0.1


def test_pointed_arch_stands_thinner_than_the_semicircle():
    """A pointed arch follows the thrust line of its own weight better than the semicircle (its
    minimum thickness falls with pointedness): at t/R = 0.08 the pointed one stands, the
    semicircle of the same span does not."""
    assert analyze(make("arch", {"shape": "pointed", "thickness_ratio": 0.08})).feasible
    assert not analyze(make("arch", {"shape": "semicircular", "thickness_ratio": 0.08})).feasible
    with pytest.raises(ValueError, match="even number"):
        make("arch", {"shape": "pointed", "voussoirs": 11})


def test_generated_wall_without_openings_stands_and_its_bricks_fill_it():
    a = make("wall", {"rows": 6, "bricks": 8, "openings": 0})
    vol = sum(b.volume_m3 for b in analyze(a).blocks if not b.support)
    assert vol == pytest.approx(6 * 8 * 0.4 * 0.2 * 0.15)
    assert analyze(a).feasible


def test_wall_opening_removes_its_bricks_and_a_lintel_spans_it():
    a = make("wall", {"rows": 6, "bricks": 8, "openings": 1, "opening_bricks": 2, "opening_rows": 3})
    r = analyze(a)
    vol = sum(b.volume_m3 for b in r.blocks if not b.support)
    assert vol == pytest.approx((6 * 8 - 3 * 2) * 0.4 * 0.2 * 0.15)   # the lintel replaces bricks of its course
    assert any(b.id == "lintel0" for b in a.blocks) and r.feasible
    with pytest.raises(ValueError, match="lintel"):
        make("wall", {"rows": 4, "opening_rows": 4})


def test_dome_brackets_the_minimum_thickness_of_a_hemisphere():
    """Heyman: a continuous hemispherical dome needs t/R ≈ 0.042 without hoop tension. The made
    dome of 16 × 8 voussoirs falls at t/R = 0.03 and stands at 0.06 (it flips between 0.04 and
    0.05, measured)."""
    assert not analyze(make("dome", {"thickness_ratio": 0.03})).feasible
    assert analyze(make("dome", {"thickness_ratio": 0.06})).feasible


def test_every_generator_makes_its_model_and_records_its_parameters():
    for name, maker in MAKERS.items():
        a = make(name)
        assert a.generator.name == name and a.generator.as_dict() == maker.defaults()
        assert still_generated(a)


def test_parameters_round_trip_strictly_through_the_document():
    a = make("arch", {"shape": "pointed", "voussoirs": 14, "thickness_ratio": 0.123, "span_m": 7.5})
    text = a.to_json()
    back = Assembly.from_json(text)
    assert back == a and back.generator.params == a.generator.params
    assert isinstance(back.generator.as_dict()["voussoirs"], int)
    assert json.loads(text)["generator"]["params"]["thickness_ratio"] == 0.123
    d = json.loads(text)
    for bad, where in (({"name": "arch", "params": {"voussoirs": [1]}}, "generator.params.voussoirs"),
                       ({"name": "arch", "params": {}, "extra": 1}, "generator.extra"),
                       ({"params": {}}, "generator.name"),
                       ({"name": "arch", "params": 3}, "generator.params")):
        with pytest.raises(DocumentError) as e:
            Assembly.from_dict({**d, "generator": bad})
        assert where in str(e.value)
    with pytest.raises(DocumentError):
        Assembly.from_json(text.replace("0.123", "NaN"))


def test_bad_parameters_say_what_is_wrong():
    for name, params, words in (("arch", {"voussoirs": 2}, "voussoirs: 2 is outside 3–40"),
                                ("arch", {"thickness_ratio": float("nan")}, "expected a number"),
                                ("arch", {"colour": 1}, "no parameter 'colour'"),
                                ("dome", {"rings": 2.5}, "whole number"),
                                ("nope", {}, "no generator named 'nope'")):
        with pytest.raises(ValueError, match=words):
            make(name, params)


@pytest.fixture
def page():
    p = MasonryPage(FakeApp())
    p.wait_idle()
    return p


def test_make_panel_draws_and_analyses_as_parameters_change(page):
    page.make_choice.value = "arch"
    page.wait_idle()
    assert page.state.analysis.feasible and page.state.assembly.generator.name == "arch"
    slider = page.param_widgets()["thickness_ratio"]
    assert slider.continuous_update is False
    sent, mesh = page.view3d.sent_geometry, page.view3d.mesh
    slider.value = 0.103
    page.wait_idle()
    assert not page.state.analysis.feasible and "does not stand" in page.info.value
    # the thinner arch is drawn in 3D: new geometry sent once, its volume the blocks' own
    assert page.view3d.sent_geometry == sent + 1 and page.view3d.mesh is not mesh
    solid = sum(b.volume_m3 for b in page.state.analysis.blocks)
    assert page.view3d.mesh.volume_m3() == pytest.approx(solid, rel=1e-5)
    assert page.view3d.mesh.volume_m3() < mesh.volume_m3()
    page.undo()                                  # one undoable step per change
    page.wait_idle()
    assert page.param_widgets()["thickness_ratio"].value == 0.15 and page.state.analysis.feasible


def test_bad_make_keeps_the_model_and_says_why(page):
    page.make_choice.value = "arch"
    page.wait_idle()
    before = page.document()
    page.param_widgets()["shape"].value = "pointed"
    page.wait_idle()
    page.param_widgets()["voussoirs"].value = 13
    page.wait_idle()
    assert "even number" in page.message.value and page.state.message_is_error
    assert page.document().generator.as_dict()["voussoirs"] == 12 and page.document() is not before


def test_saved_model_reopens_as_its_parameters_and_a_hand_edit_drops_them(page):
    made = make("dome", {"meridians": 8, "rings": 3, "thickness_ratio": 0.2})
    page.set_document(Assembly.from_json(made.to_json()))
    page.wait_idle()
    assert page.make_choice.value == "dome" and page.param_widgets()["meridians"].value == 8
    edited = json.loads(made.to_json())
    edited["blocks"][1]["vertices"][0][2] += 0.01            # one vertex moved by hand
    doc = Assembly.from_dict(edited)
    assert not still_generated(doc)
    page.set_document(doc)
    page.wait_idle()
    assert page.document().generator is None
    assert "parameters were dropped" in " ".join(m for _, m in page.app.messages)


def test_optimize_drops_the_parameters_and_says_so(page):
    page.make_model("stack", {"n": 4, "offset_m": 0.3})
    page.wait_idle()
    page.optimize_button.click()
    page.wait_idle()
    assert page.document().generator is None
    assert "no longer follow the stack parameters" in page.message.value


def test_a_newer_parameter_change_cancels_the_older_analysis():
    app = HeldApp()
    page = MasonryPage(app)
    page.make_model("arch", {"thickness_ratio": 0.103})
    page.make_model("arch", {"thickness_ratio": 0.107})
    older, newer = app.jobs[-2], app.jobs[-1]
    ev = threading.Event()
    out = older[0](lambda *_a: None, ev)
    older[1](out)                                    # the older result arrives late: dropped
    assert page.state.analysis is None
    newer[1](newer[0](lambda *_a: None, threading.Event()))
    assert page.state.analysis.feasible and page.state.assembly.generator.as_dict()["thickness_ratio"] == 0.107
