"""Undo and Redo around an exercise's refused edit, in the app shell (the widgets in Python)."""
from dataclasses import replace

from lib.model import Column
from lib.widgets.app import App


def _choose(app, needle):
    app.examples.value = next(v for label, v in app.examples.options if needle in label)


def _with_column(building, x_m, y_m):
    lv = building.levels[0]
    cols = lv.columns + (Column(f"t{len(lv.columns)}", x_m, y_m),)
    return replace(building, levels=(replace(lv, columns=cols),) + building.levels[1:])


def test_a_refused_locked_edit_is_no_step_to_redo(monkeypatch):
    """A locked edit is refused by undoing it; Redo must not then offer the refused edit back
    (it did: Redo was enabled after the refusal and said "Redid: Resize boundary")."""
    monkeypatch.delenv("ARCHISTAT_CLASS_DIR", raising=False)
    app = App()
    _choose(app, "S1 Hold up a wide slab")
    ed, panel = app.editor, app.teach
    ed.apply(_with_column(ed.building, 6.0, 5.0), "Add column")
    kept = ed.building
    assert ed.redo_button.disabled and not ed.future
    lv = kept.levels[0]
    ed.apply(replace(kept, levels=(replace(lv, boundary=(0.0, 0.0, 20.0, 10.0)),) + kept.levels[1:]),
             "Resize boundary")
    assert ed.building == kept and panel.refused == 1
    assert "The boundary is fixed in this exercise" in app.status_text
    assert ed.redo_button.disabled and not ed.future          # nothing refused waits to be redone
    ed.redo()                                                  # Ctrl+Shift+Z: nothing happens
    assert ed.building == kept and "Redid" not in app.status_text
    # Undo still takes back the edit before the refused one, and Redo brings it again
    ed.undo()
    assert len(ed.building.levels[0].columns) == len(kept.levels[0].columns) - 1
    ed.redo()
    assert ed.building == kept


def test_the_make_form_title_follows_the_plan_it_is_made_from(monkeypatch):
    """The form is pre-filled from the tab's document each time it opens: the title it filled in
    for one plan must not stay for another (it said "One-storey house" over the two-storey house),
    while a title the teacher typed stays."""
    monkeypatch.delenv("ARCHISTAT_CLASS_DIR", raising=False)
    app = App()
    _choose(app, "Structure: house one storey")
    one = app.editor.building.name
    _choose(app, "Make an exercise from this tab")
    assert app.teach.make_fields["title"].value == one
    _choose(app, "Structure: house two storey")
    two = app.editor.building.name
    assert two != one
    _choose(app, "Make an exercise from this tab")
    assert app.teach.make_fields["title"].value == two
    assert app.teach.made_exercise().title == two and app.teach.made_exercise().start.name == two
    app.teach.make_fields["title"].value = "Stand with weak walls"       # typed by the teacher
    _choose(app, "Structure: house one storey")
    _choose(app, "Make an exercise from this tab")
    assert app.teach.make_fields["title"].value == "Stand with weak walls"


def test_submit_says_how_many_of_the_criteria_are_not_met(monkeypatch):
    """"1 criteria not met" was said for one criterion of nine: the count now reads against the whole."""
    monkeypatch.delenv("ARCHISTAT_CLASS_DIR", raising=False)
    monkeypatch.setenv("JUPYTERHUB_USER", "ada")
    app = App()
    app.storage.send = lambda content, buffers=None: None
    _choose(app, "S1 Hold up a wide slab")
    n = len(app.teach.result.criteria)
    app.teach.submit_button.click()
    assert f"(score 50, 1 of {n} criteria not met)" in app.status_text


def test_the_class_gallery_offers_the_grades_as_csv(monkeypatch, tmp_path):
    """The teacher's gallery in the app gives the grades for the LMS (it gave only the HTML page;
    the CSV was only on the command line). The file is ``grades_csv`` of the class folder."""
    import base64
    import re
    from lib.teach import grades_csv, make_submission, shipped, write_submission
    s1 = shipped("S1")
    write_submission(make_submission(s1, _with_column(_with_column(s1.start, 6.0, 5.0), 12.0, 5.0), "ada"), tmp_path)
    write_submission(make_submission(s1, s1.start, "ben"), tmp_path)
    monkeypatch.setenv("ARCHISTAT_CLASS_DIR", str(tmp_path))
    monkeypatch.setenv("ARCHISTAT_TEACHERS", "teacher")
    monkeypatch.setenv("JUPYTERHUB_USER", "teacher")
    app = App()
    _choose(app, "Class gallery")
    links = app.teach.gallery_link.value
    found = re.search(r'download="grades\.csv" href="data:text/csv;base64,([^"]+)"', links)
    assert found, links
    text = base64.b64decode(found.group(1)).decode("utf-8")
    assert text == grades_csv(tmp_path)
    assert text.splitlines() == ["author,exercise,passed,score", "ada,S1,true,100", "ben,S1,false,50"]
