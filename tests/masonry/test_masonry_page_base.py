"""The Masonry tab on the page base: one render per change, Undo and Redo through the base's
history, a newer job drops an older job's result, and the settings a person sets come back
through ``view_settings`` (what the shell keeps for a reload)."""

import pytest

from lib.solvers.masonry.generators import arch_on_columns, semicircular_arch, shell
from lib.solvers.masonry.make import make
from lib.widgets.masonry_page import MasonryPage
from lib.widgets.page import FakeApp
from tests.masonry.masonry_helpers import HeldApp


def _counted(page):
    """Count the page's renders (the base's ``show`` calls ``render`` once per commit)."""
    drawn = []
    real = page.render
    page.render = lambda state: (drawn.append(state), real(state))
    return drawn


@pytest.fixture
def held():
    app = HeldApp()
    page = MasonryPage(app)
    app.run(0)
    return app, page


def test_each_change_renders_once(held):
    app, page = held
    drawn = _counted(page)
    page.set_document(semicircular_arch())           # shown at once, its analysis held
    assert len(drawn) == 1 and drawn[0].running == "Analysis" and drawn[0].analysis is None
    app.run(1)                                       # the verdict (one change), then the gradient (one more)
    assert len(drawn) == 3 and drawn[1].gradient is None and drawn[2].gradient is not None
    for change in (lambda: setattr(page.mode, "value", "fix"),
                   lambda: page.view3d.press_key("Escape"),
                   lambda: setattr(page.show_forces, "value", False),
                   lambda: setattr(page.tilt_azimuth, "value", 45.0),
                   lambda: page.click_block("v3"),
                   lambda: page.step_button.click()):
        before = len(drawn)
        change()
        assert len(drawn) == before + 1
    assert page.state.view.constraint_of("v3") == "fix" and page.state.running == "Step"
    assert drawn[-1] is page.state


def test_undo_and_redo_go_through_the_base_history(held):
    app, page = held
    first = page.state
    assert page.history == [] and not page.can_undo() and page.undo_button.disabled
    arch = arch_on_columns()                         # does not stand: a Step reshapes it
    page.set_document(arch)
    app.run(1)
    assert [s.assembly for s in page.history] == [first.assembly] and page.can_undo()
    page.mode.value = "thickness"                    # settings and clicks are not undo steps
    page.click_block("v2")
    page.show_gradient.value = False
    assert len(page.history) == 1
    page.step_button.click()
    app.run(2)
    stepped = page.state.assembly
    assert stepped is not arch and [s.assembly for s in page.history] == [first.assembly, arch]
    page.undo()
    assert page.state.assembly is arch and page.state.analysis is not None
    assert "back to the previous version" in page.message.value
    # Undo keeps the settings: what a click sets, the boxes, the constraint on a block it has
    assert page.state.mode == "thickness" and not page.state.view.show_gradient
    assert page.state.view.constraint_of("v2") == "thickness"
    assert [s.assembly for s in page.future] == [stepped]
    page.view3d.press_key("z", ctrl=True, shift=True)   # redo
    assert page.state.assembly is stepped and "forward to the next version" in page.message.value
    page.undo()
    page.undo()
    assert page.state.assembly is first.assembly and "back to T (Fig. 3)" in page.message.value
    assert page.history == [] and page.undo_button.disabled
    page.undo()
    assert page.message.value and "Nothing to undo" in page.message.value and page.state.assembly is first.assembly


def test_a_newer_job_drops_the_older_jobs_verdict_and_result(held):
    app, page = held
    page.set_document(shell())                       # job 1
    page.set_document(arch_on_columns())             # job 2 replaces it
    drawn = _counted(page)
    app.run(1)                                       # the shell's verdict and result come late: dropped
    assert drawn == [] and page.state.analysis is None and page.state.assembly.name == arch_on_columns().name
    app.run(2)
    assert page.state.analysis is not None and len(page.state.analysis.blocks) == len(arch_on_columns().blocks)
    # a Step's accepted steps and result after an Undo took its model away are dropped too
    page.step_button.click()                         # job 3
    page.undo()                                      # back to the shell (its result was dropped: analysed again)
    assert page.state.assembly.name == shell().name and page.state.running == "Analysis"
    app.run(3)
    assert page.state.assembly.name == shell().name and page.state.live == ()
    app.run(4)
    assert page.state.analysis is not None and len(page.state.analysis.blocks) == len(shell().blocks)


def test_a_newer_run_in_the_real_runner_cancels_the_older(held):
    """With the shell's runner: Optimize on the shell, then another model at once; the shell's
    reshaped model never shows, and the runner counts the replaced job."""
    page = MasonryPage(FakeApp())
    page.wait_idle()
    page.set_document(shell())
    page.wait_idle()
    drawn = _counted(page)
    page.optimize_button.click()
    page.set_document(semicircular_arch())
    page.wait_idle()
    assert page.state.assembly.name == semicircular_arch().name and page.state.analysis.feasible
    assert page.runner.superseded >= 1
    # no reshaped shell was ever drawn, and the arch has no undo step to a reshaped shell
    assert not any(s.assembly.name == shell().name and s.iterations for s in drawn)
    assert [s.assembly.name for s in page.history][-1] == shell().name and page.history[-1].iterations == ()


def test_the_settings_come_back_through_view_settings(held):
    """The tilt azimuth, the boxes, what a click sets, the metric, γ, the iterations, the
    constraints and the Make panel's choice are kept by the shell (view_changed) and shown again
    by set_view_settings after a reload; before, the page kept none of them (a reload lost them)."""
    app, page = held
    page.make_model("arch", {"voussoirs": 12, "thickness_ratio": 0.09})
    app.run(len(app.jobs) - 1)
    page.mode.value = "volume"
    page.click_block("v4")
    page.show_forces.value = False
    page.gamma.value = 1.5
    page.max_iter.value = 25
    page.tilt_azimuth.value = 135.0
    orbited = [18.0, -11.0, 9.0, 0.5, 0.2, 2.5, 0.0, 0.0, 1.0]
    page.view3d.plot.camera = orbited                # what the browser sends after an orbit
    page.optimize_button.click()                     # the model loses its parameters; the panel keeps them
    app.run(len(app.jobs) - 1)
    assert page.state.assembly.generator is None
    kept = app.views["Masonry"]
    assert kept == page.view_settings()
    assert kept["tilt_azimuth_deg"] == 135.0 and kept["show_forces"] is False and kept["mode"] == "volume"
    assert kept["constraints"] == [["v4", "volume"]] and kept["gamma"] == 1.5 and kept["max_iter"] == 25
    assert kept["camera"] == orbited and page.view3d.camera == orbited     # kept through the Optimize
    assert kept["make"] == {"name": "arch", "params": dict(make("arch", {"voussoirs": 12,
                                                                          "thickness_ratio": 0.09}).generator.params)}
    # a reload: a new page, its document restored, then its settings
    app2 = HeldApp()
    again = MasonryPage(app2)
    again.set_project_parts({"assembly": page.state.assembly})
    again.set_view_settings(kept)
    assert again.view_settings() == kept
    assert again.view3d.camera == orbited            # the model as it was left, not fitted
    assert again.tilt_azimuth.value == 135.0 and again.show_forces.value is False and again.mode.value == "volume"
    assert again.gamma.value == 1.5 and again.max_iter.value == 25
    assert again.make_choice.value == "arch" and again.param_widgets()["voussoirs"].value == 12
    assert "This model has no parameters" in again.make_note.value
    # the azimuth the state holds is the one Tilt uses
    app2.run(len(app2.jobs) - 1)
    again.tilt()
    assert "toward 135°" in again.message.value


def test_another_metric_in_the_settings_analyses_again_and_bad_settings_change_nothing(held):
    app, page = held
    before = page.view_settings()
    page.set_view_settings({"mode": "glue", "metric": 3, "gamma": float("nan"), "max_iter": 2.5,
                            "tilt_azimuth_deg": 400, "show_forces": "no", "constraints": [["nope", "fix"], "x"],
                            "make": {"name": "arch", "params": {"voussoirs": 2}}})
    assert page.view_settings() == before
    page.set_view_settings({"make": {"name": "nope", "params": {}}, "constraints": [["bar", "fix"], ["bar", "volume"]]})
    assert page.state.make == () and page.state.view.constraints == frozenset({("bar", "fix")})
    n = len(app.jobs)
    page.set_view_settings({**page.view_settings(), "metric": "tension"})
    assert page.state.metric == "tension" and page.metric.value == "tension" and page.state.analysis is None
    app.run(n)
    assert page.state.analysis is not None and page.state.analysis.feasible is False
    assert page.info.value.count("tension energy (2009)") == 1


def test_a_refused_widget_value_shows_the_state_again(held):
    """A Make parameter that makes no model: the slider shows the document's value again."""
    app, page = held
    page.make_choice.value = "arch"
    app.run(len(app.jobs) - 1)
    page.param_widgets()["shape"].value = "pointed"
    app.run(len(app.jobs) - 1)
    page.param_widgets()["voussoirs"].value = 13
    assert "even number" in page.message.value and page.state.message_is_error
    assert page.param_widgets()["voussoirs"].value == 12 == page.document().generator.as_dict()["voussoirs"]


def test_the_3d_camera_is_kept_through_a_step_and_an_undo_and_a_new_model_is_fitted(held):
    """The camera the browser sends after an orbit is in the state: a Step keeps it, Undo of the
    Step keeps it, another model is fitted, and Undo back to the first model shows its camera."""
    from lib.views import scene3d as s3
    app, page = held
    page.set_document(arch_on_columns())
    app.run(1)
    fitted = page.view3d.camera
    orbited = [fitted[0] + 3.0, fitted[1] - 2.0, fitted[2] + 1.0, *fitted[3:]]
    page.view3d.plot.camera = orbited
    assert list(page.state.camera3d) == orbited and app.views["Masonry"]["camera"] == orbited
    page.step_button.click()
    app.run(2)
    assert page.view3d.camera == orbited
    page.undo()
    assert page.view3d.camera == orbited and list(page.state.camera3d) == orbited
    page.set_document(shell())
    lo, hi = page.view3d.mesh.bounds()
    assert page.state.camera3d == () and page.view3d.camera == pytest.approx(s3.fit_camera((lo, hi), 45.0))
    assert "camera" not in page.view_settings()
    page.undo()
    assert page.view3d.camera == orbited
    page.set_view_settings({"camera": [0, 0, 0, 0, 0, 0, 0, 0, 1]})    # the eye on its target: not a camera
    assert page.view3d.camera == orbited
