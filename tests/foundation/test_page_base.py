"""The page base: one state, one commit, one render per change, bound widgets, the guard and jobs.

A counter page with one IntText is enough to pin down the contract every tab relies on.
"""
import threading
from dataclasses import dataclass, replace

import ipywidgets as W
import pytest

from lib.widgets.page import FakeApp, Page


@dataclass(frozen=True)
class Count:
    n: int = 0
    label: str = ""


class CounterPage(Page):
    title = "Counter"

    def __init__(self, app):
        super().__init__(app, Count())
        self.renders: list[Count] = []
        self.box = W.IntText()
        self.edits: list[int] = []
        self.bind(self.box, self.set_n, "Set the count")
        self.widget = self.box

    def set_n(self, n: int) -> None:
        self.edits.append(n)
        if n < 0:
            raise ValueError(f"a count is never negative, not {n}")
        self.commit(lambda s: replace(s, n=int(n)), f"Count {n}")

    def render(self, state: Count) -> None:
        self.renders.append(state)
        self.box.value = state.n


@pytest.fixture
def page():
    return CounterPage(FakeApp())


def test_commit_takes_a_state_or_a_function_and_renders_once(page):
    page.commit(Count(3))
    assert page.state == Count(3) and page.renders == [Count(3)]
    page.commit(lambda s: replace(s, n=s.n + 1))
    assert page.state == Count(4) and page.renders == [Count(3), Count(4)]
    assert page.box.value == 4


def test_undo_and_redo_walk_the_list_of_past_states(page):
    for n in (1, 2, 3):
        page.commit(replace(page.state, n=n))
    assert [s.n for s in page.history] == [0, 1, 2] and page.can_undo()
    page.undo()
    page.undo()
    assert page.state.n == 1 and page.box.value == 1 and [s.n for s in page.future] == [3, 2]
    page.redo()
    assert page.state.n == 2
    page.commit(replace(page.state, n=9))    # a new step clears Redo
    assert page.future == []
    with pytest.raises(ValueError, match="nothing to redo"):
        page.redo()
    while page.can_undo():
        page.undo()
    assert page.state == Count(0)
    with pytest.raises(ValueError, match="nothing to undo"):
        page.undo()


def test_undo_keeps_at_most_history_length_steps(page):
    page.history_length = 3
    for n in range(1, 8):
        page.commit(replace(page.state, n=n))
    assert [s.n for s in page.history] == [4, 5, 6]


def test_a_commit_that_is_no_undo_step_leaves_the_history(page):
    page.commit(replace(page.state, label="view only"), undoable=False)
    assert page.history == [] and not page.can_undo()


def test_a_bound_widget_edits_once_and_render_does_not_loop_back(page):
    page.box.value = 5                        # the user types 5
    assert page.edits == [5]                  # one edit: render's own box.value = 5 was not read back
    assert page.state.n == 5 and len(page.renders) == 1
    page.commit(replace(page.state, n=7))     # render sets the box to 7: no edit comes of it
    assert page.edits == [5] and page.box.value == 7
    page.undo()
    assert page.edits == [5] and page.box.value == 5


def test_a_refused_edit_is_a_message_and_the_state_stays(page):
    page.box.value = 2
    before = page.state
    page.box.value = -4                       # refused: the observer raises inside the guard
    assert page.state is before and page.box.value == 2   # the widget shows the state again
    level, text = page.app.messages[-1]
    assert level == "error" and text == "Set the count failed: a count is never negative, not -4"
    assert len(page.history) == 1


def test_the_guard_turns_any_callback_exception_into_a_message(page):
    @page.guard("Frobnicate")
    def broken():
        raise RuntimeError("boom")
    assert broken() is None
    assert page.app.messages[-1][0] == "error"
    assert page.app.messages[-1][1].startswith("Frobnicate failed: internal error (RuntimeError: boom)")
    assert not hasattr(Page, "guarded")     # one name for the one guard


def test_a_newer_job_cancels_an_older_one(page):
    started, release, ended = threading.Event(), threading.Event(), threading.Event()
    cancelled, results = [], []

    def slow(progress, cancel):
        started.set()
        release.wait(5)
        cancelled.append(cancel.is_set())
        ended.set()
        return "old"

    page.start_job(slow, lambda r: results.append(r), "Count slowly")
    assert started.wait(5)
    page.start_job(lambda progress, cancel: "new", lambda r: results.append(r), "Count again")
    release.set()
    page.app.wait(10)
    assert ended.wait(5)
    page.app.wait(10)
    assert results == ["new"] and cancelled == [True]
    assert page.runner.superseded == 1


def test_undo_drops_the_result_of_a_job_still_running(page):
    page.commit(replace(page.state, n=1))
    release = threading.Event()
    results = []
    page.start_job(lambda progress, cancel: release.wait(5) and 99,
                   lambda r: page.commit(replace(page.state, n=r)), "Count")
    page.undo()
    release.set()
    page.app.wait(10)
    assert page.state == Count(0) and results == []


def test_a_failing_job_clears_the_busy_state_then_says_why(page):
    cleared = []

    def fails(progress, cancel):
        raise ValueError("no count today")
    page.start_job(fails, lambda r: None, "Count", on_failure=lambda: cleared.append(True))
    page.app.wait(10)
    assert cleared == [True]
    assert page.app.messages[-1] == ("error", "Count failed: no count today")
