"""Submissions: making one, naming its file, the class folder and the user under JupyterHub."""
from __future__ import annotations

import datetime as _dt
import hashlib
import os
import re
from pathlib import Path
from typing import Optional

from lib.model import Exercise, Submission

from .checks import check, submitted_document

CLASS_DIR_ENV = "ARCHISTAT_CLASS_DIR"
USER_ENV = "JUPYTERHUB_USER"
TEACHERS_ENV = "ARCHISTAT_TEACHERS"
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


def make_submission(exercise: Exercise, document, author: str, now: Optional[_dt.datetime] = None) -> Submission:
    """The submission document of ``document`` for ``exercise``: the check's result and the time.

    Parameters
    ----------
    exercise : Exercise
    document : the tool's document (or a Project holding it)
    author : str
        Who submits; blank is refused.
    now : datetime, optional
        The time to record (default: now, UTC); a naive time is taken as UTC.

    Examples
    --------
    >>> import datetime
    >>> from lib.teach import shipped
    >>> ex = shipped("S1")
    >>> s = make_submission(ex, ex.start, "ada", datetime.datetime(2026, 12, 18, 20, 15))
    >>> s.submitted, s.result["passed"]
    ('2026-12-18T20:15:00+00:00', False)
    """
    author = (author or "").strip()
    if not author:
        raise ValueError("a submission needs its author's name")
    doc = submitted_document(exercise, document)
    now = now or _dt.datetime.now(_dt.timezone.utc)
    if now.tzinfo is None:
        now = now.replace(tzinfo=_dt.timezone.utc)
    result = check(exercise, doc).to_json()
    return Submission(exercise.id, author, doc, result, now.isoformat(timespec="seconds"))


def _slug(text: str) -> str:
    s = _SAFE.sub("_", text.strip()).strip("._") or "x"
    return s[:60]


def submission_filename(author: str, exercise_id: str) -> str:
    """One file name per author and exercise: ``<author>__<exercise>.json``, safe on every system.

    Characters outside ``A-Z a-z 0-9 . _ -`` become ``_``; when that changed the name, eight hex
    digits of the original's hash keep two different authors apart.

    Examples
    --------
    >>> submission_filename("ada", "S1")
    'ada__S1.json'
    >>> submission_filename("../Zoë R", "S1")
    'Zo_R-9c6ed160__S1.json'
    """
    def part(text: str) -> str:
        s = _slug(text)
        if s != text:
            s = f"{s}-{hashlib.sha256(text.encode()).hexdigest()[:8]}"
        return s
    return f"{part(author)}__{part(exercise_id)}.json"


def class_dir() -> Optional[Path]:
    """The class folder (``ARCHISTAT_CLASS_DIR``), or None when it is not set."""
    value = os.environ.get(CLASS_DIR_ENV, "").strip()
    return Path(value) if value else None


def current_user() -> Optional[str]:
    """The JupyterHub user name (``JUPYTERHUB_USER``), or None outside a hub."""
    value = os.environ.get(USER_ENV, "").strip()
    return value or None


def teachers() -> frozenset:
    """The class's teachers: the user names in ``ARCHISTAT_TEACHERS`` (separated by commas or spaces)."""
    return frozenset(n for n in re.split(r"[,\s]+", os.environ.get(TEACHERS_ENV, "")) if n)


def is_teacher(user: Optional[str] = None) -> bool:
    """Whether ``user`` (default: :func:`current_user`) is one of the class's teachers."""
    user = current_user() if user is None else user.strip()
    return bool(user) and user in teachers()


def write_submission(submission: Submission, directory) -> Path:
    """Write a submission into ``directory`` under :func:`submission_filename` (replacing an older
    one of the same author and exercise, atomically) and return its path."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    path = d / submission_filename(submission.author, submission.exercise)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(submission.to_json() + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path
