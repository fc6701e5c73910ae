"""What the Masonry page tests share: a shell whose background jobs wait for the test."""
import threading

from lib.widgets.page import FakeApp


class HeldApp(FakeApp):
    """A shell (the shell's own signature) whose jobs wait until the test runs them, so a test
    can look at the page between a job's start and its result."""

    def __init__(self):
        super().__init__()
        self.jobs = []

    def run_in_background(self, fn, on_done, label, page=None):
        self.jobs.append((fn, on_done, label))

    def run(self, k):
        """Run the ``k``-th job held and hand its result to the page."""
        fn, on_done, _ = self.jobs[k]
        on_done(fn(lambda *_a: None, threading.Event()))
