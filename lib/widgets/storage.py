"""Nothing lost: the project kept in the browser's localStorage, Save, downloads, and a lost kernel.

``ProjectStorage`` is a small anywidget. The shell sets one JSON text per project part
(``building``, ``program``, ``layout``, ``assembly``, ``irregular``) after every change and then
bumps ``revision``; the browser side writes the whole project to ``localStorage`` at once. So
only the part that changed crosses the websocket, and the browser always holds the last copy,
even when the kernel is gone.

On the next visit (a reload, a new tab, a lost kernel) the browser finds the copy of an
earlier page that had edits, keeps it aside, and offers it back: "Restore the work of 14:02?"
with Restore and Discard, in the shell's slot beside the message (``.archistat-banner-slot``), so
it covers no control. Restore sends the project to the kernel (``on_restore(text)``), which
opens it like a file. The widget also draws the header's Save link (a Blob of the current
project made in the browser, so it works without a round trip) and performs downloads the
kernel asks for (``download(filename, mime, data)``: Export's files).

A kernel that dies or a connection that drops is seen in the browser, where it must be (the
kernel is gone): the signals of the widget manager's kernel connection (status ``dead``,
``restarting``, ``autorestarting``; connection ``disconnected``), the widget manager marking the
models disconnected, or no answer to a ping for 20 s. The page then lays a notice over every
widget (they no longer work): "The app's server process stopped. Your work is kept in this
browser: Reload to go on, or Download it", with Reload and Download (the last copy autosaved in
localStorage). A reload offers that copy back through Restore. The page-wide wheel guard lives
here too (the one piece of JavaScript every page has): the wheel over a focused number field
scrolls instead of stepping the number. The kernel tells the page of
Save (``saved``: the file name and the parts in it), so the shell can say what was saved.

Everything from the browser is untrusted: ``on_restore`` parses the text strictly like any
opened file.
"""
from __future__ import annotations

import json
import logging
import uuid
from typing import Callable, Optional

import anywidget
import traitlets as T

log = logging.getLogger("archistat")

PART_KEYS = ("building", "program", "layout", "assembly", "irregular")
#: The start of a project file, before its name: the envelope ``lib.model.Project`` writes.
PROJECT_HEAD = '{"schema": 1, "type": "project", "name": '


def project_text(parts: dict, name: str = "") -> str:
    """The project file Save downloads, from the parts' JSON texts (a missing or empty part is
    ``null``), joined without parsing them.

    This is the one definition of the Save file: the browser's ``projectText`` (in ``ESM``, so
    Save and the lost-kernel Download work without the kernel) is written from the same
    ``PROJECT_HEAD`` and ``PART_KEYS`` and does the same joining, and ``App.project()`` reads
    what it gives. ``tests/foundation/test_shell.py`` runs both on the same parts.

    >>> project_text({"program": '{"a": 1}'}, "x")
    '{"schema": 1, "type": "project", "name": "x", "building": null, "program": {"a": 1}, "layout": null, "assembly": null, "irregular": null}'
    """
    text = PROJECT_HEAD + json.dumps(name or "", ensure_ascii=False)   # as JSON.stringify writes it
    for key in PART_KEYS:
        text += f', "{key}": ' + (parts.get(key) or "null")
    return text + "}"


ESM = r"""
const PARTS = %(parts)s;
const HEAD = %(head)s;
const KEY = "archistat:" + location.pathname + ":project";
const PREVIOUS = "archistat:" + location.pathname + ":previous";

function readRecord(key) {
  try { const r = JSON.parse(localStorage.getItem(key) || "null"); return r && r.parts ? r : null; }
  catch (e) { return null; }
}

function projectText(parts, name) {
  // parts are JSON texts written by the kernel: join them without parsing (as storage.project_text)
  let out = HEAD + JSON.stringify(name || "");
  for (const k of PARTS) out += ', "' + k + '": ' + (parts[k] ? parts[k] : "null");
  return out + "}";
}

function hhmm(iso) {
  const d = new Date(iso);
  if (isNaN(d)) return "an earlier visit";
  const today = new Date();
  const t = d.toLocaleTimeString([], {hour: "2-digit", minute: "2-digit"});
  return d.toDateString() === today.toDateString() ? t : d.toLocaleDateString() + " " + t;
}

function download(filename, mime, data) {
  const url = URL.createObjectURL(new Blob([data], {type: mime}));
  const a = document.createElement("a");
  a.href = url; a.download = filename; a.style.display = "none";
  document.body.appendChild(a); a.click();
  setTimeout(() => { URL.revokeObjectURL(url); a.remove(); }, 30000);
}

function currentParts(model) {
  const parts = {};
  for (const k of PARTS) parts[k] = model.get(k) || "";
  return parts;
}

function fileName(model) {
  const n = (model.get("project_name") || "archistat project").replace(/[^A-Za-z0-9]+/g, "_").replace(/^_+|_+$/g, "");
  return (n.toLowerCase() || "project") + ".archistat.json";
}

export default {
  render({ model, el }) {
    el.classList.add("archistat-storage");
    const save = document.createElement("a");
    save.id = "archistat-save"; save.className = "archistat-link"; save.textContent = "Save";
    save.href = "#"; save.title = "Download the project: every tab's document in one file";
    save.addEventListener("click", (ev) => {
      ev.preventDefault();
      const parts = currentParts(model);
      download(fileName(model), "application/json", projectText(parts, model.get("project_name")));
      model.send({type: "saved", filename: fileName(model), parts: PARTS.filter(k => parts[k])});
    });
    el.appendChild(save);

    // The Restore offer sits in the shell's slot beside the message (it covers no control); a
    // page without the shell (a notebook showing the widget alone) gets it fixed at the bottom.
    const banner = document.createElement("div");
    banner.className = "archistat-banner archistat-banner-floating"; banner.style.display = "none";
    banner.setAttribute("role", "alert");
    document.body.appendChild(banner);
    let placeTries = 0;
    const place = () => {
      const slot = document.querySelector(".archistat-banner-slot");
      if (slot) { banner.classList.remove("archistat-banner-floating"); slot.appendChild(banner); return; }
      if (placeTries++ < 100) setTimeout(place, 100);
    };
    place();
    const show = (html) => { banner.innerHTML = html; banner.style.display = "flex"; };
    const hide = () => { banner.style.display = "none"; banner.innerHTML = ""; };

    // -- the copy of an earlier visit: keep it aside before this page writes its own
    const session = model.get("session");
    const stored = readRecord(KEY);
    if (stored && stored.session !== session && stored.edited) {
      try { localStorage.setItem(PREVIOUS, JSON.stringify(stored)); } catch (e) {}
    }
    let lost = false;
    const offer = readRecord(PREVIOUS);
    const offerRestore = () => {
      if (!offer || lost) return;
      show('<span class="archistat-banner-text">Restore the work of ' + hhmm(offer.saved_at) + '?</span> ' +
           '<button class="archistat-restore">Restore</button> <button class="archistat-discard">Discard</button>');
      banner.querySelector(".archistat-restore").onclick = () => {
        model.send({type: "restore", project: projectText(offer.parts, offer.name), saved_at: offer.saved_at,
                    label: hhmm(offer.saved_at), exercise: offer.exercise || "", views: offer.views || ""});
        localStorage.removeItem(PREVIOUS); hide();
      };
      banner.querySelector(".archistat-discard").onclick = () => {
        localStorage.removeItem(PREVIOUS); hide(); model.send({type: "discarded"});
      };
      model.send({type: "offered", saved_at: offer.saved_at});
    };
    offerRestore();

    // -- after every change: the whole project into localStorage
    let last = null;
    const write = () => {
      const rec = {session, edited: model.get("edited"), saved_at: new Date().toISOString(),
                   name: model.get("project_name"), parts: currentParts(model),
                   exercise: model.get("exercise") || "", views: model.get("views") || ""};
      last = rec;
      try {
        localStorage.setItem(KEY, JSON.stringify(rec));
        model.send({type: "stored", revision: model.get("revision"), bytes: JSON.stringify(rec).length});
      } catch (e) {
        model.send({type: "storage_error", message: String(e && e.name || e)});
      }
    };
    model.on("change:revision", write);
    write();

    // -- downloads the kernel asks for (Export)
    model.on("msg:custom", (msg, buffers) => {
      if (msg.type === "download" && buffers && buffers.length) {
        const b = buffers[0];
        download(msg.filename, msg.mime, b.buffer ? new Uint8Array(b.buffer, b.byteOffset, b.byteLength) : b);
      } else if (msg.type === "pong") {
        lastPong = Date.now();
        found();
      }
    });

    // -- the wheel over a focused number field scrolls the page; it does not change the number
    // (Chromium steps a focused <input type=number> on the wheel: a width went from 11 to 11.1)
    const wheelGuard = (ev) => {
      const t = ev.target;
      if (t && t.tagName === "INPUT" && t.type === "number" && t === document.activeElement) t.blur();
    };
    document.addEventListener("wheel", wheelGuard, {capture: true, passive: true});

    // -- a lost kernel: say so over the whole page (its widgets no longer work), keep the last copy
    // downloadable and offer a reload, which brings the copy back through the Restore offer
    let lastPong = Date.now();
    let lostBySilence = false;
    const overlay = document.createElement("div");
    overlay.className = "archistat-lost"; overlay.style.display = "none";
    overlay.setAttribute("role", "alertdialog"); overlay.setAttribute("aria-modal", "true");
    document.body.appendChild(overlay);
    const lostKernel = (why, silence) => {
      if (lost) return;
      lost = true;
      lostBySilence = !!silence;
      hide();                                    // a Restore offer cannot be taken by a dead kernel
      const rec = readRecord(KEY) || last;
      const what = silence ? "The app's server process does not answer" : "The app's server process stopped";
      overlay.innerHTML = '<div class="archistat-lost-card">' +
        '<p class="archistat-lost-text">' + what + '. ' + (rec ?
          'Your work is kept in this browser: Reload to go on, or Download it.' :
          'Reload to go on.') + '</p>' +
        '<p class="archistat-lost-why">' + why + (rec ? '; the copy kept is of ' + hhmm(rec.saved_at) : '') +
        '.</p><div class="archistat-lost-buttons">' +
        '<button class="archistat-lost-reload">Reload</button>' +
        (rec ? '<button class="archistat-lost-download">Download</button>' : '') + '</div></div>';
      overlay.style.display = "flex";
      overlay.querySelector(".archistat-lost-reload").onclick = () => location.reload();
      const a = overlay.querySelector(".archistat-lost-download");
      if (a) a.onclick = (ev) => {
        ev.preventDefault();
        const now = readRecord(KEY) || rec;      // the last copy autosaved, as kept in localStorage
        download(fileName(model), "application/json", projectText(now.parts, now.name));
      };
      if (rec) {   // the next visit offers it even if this page had no edit
        rec.edited = true;
        try { localStorage.setItem(KEY, JSON.stringify(rec)); } catch (e) {}
      }
      el.dataset.kernel = "lost";
      try { overlay.querySelector(".archistat-lost-reload").focus(); } catch (e) {}
    };
    const found = () => {
      if (lost && lostBySilence) {   // it was only busy: the kernel answers again
        lost = false; lostBySilence = false; overlay.style.display = "none"; el.dataset.kernel = "ok";
      }
    };
    // The kernel's own signals say it at once: a SIGKILLed kernel is seen by the server's restarter
    // within about 3 s and reported as "restarting" (a restarted kernel holds none of this page's
    // widgets) or "dead"; a dropped websocket as "disconnected". Polling the status missed the
    // short "restarting", and the 20 s ping silence was then the only sign.
    const kernel = model.widget_manager && model.widget_manager.kernel;
    const onStatus = (_k, status) => {
      if (["dead", "restarting", "autorestarting"].includes(status)) {
        if (lost && lostBySilence) lost = false;   // silence first, then the real cause: say the cause
        lostKernel("its kernel " + (status === "dead" ? "died" : "was restarted"));
      }
    };
    const onConnection = (_k, status) => {
      if (status === "disconnected") {
        if (lost && lostBySilence) lost = false;
        lostKernel("the connection to the server was lost");
      }
    };
    if (kernel && kernel.statusChanged && kernel.connectionStatusChanged) {
      kernel.statusChanged.connect(onStatus);
      kernel.connectionStatusChanged.connect(onConnection);
    }
    // and the widget manager marks every model disconnected (the broken-link icon) when it drops them
    model.on("comm_live_update", () => setTimeout(() => {
      if (el.classList.contains("jupyter-widgets-disconnected")) lostKernel("the page lost its link to the kernel");
    }, 0));
    const timer = setInterval(() => {
      const k = model.widget_manager && model.widget_manager.kernel;
      if (k) {
        if (["dead", "restarting", "autorestarting"].includes(k.status)) lostKernel("its kernel stopped");
        else if (k.connectionStatus === "disconnected") lostKernel("the connection to the server was lost");
      }
      if (!document.hidden) {
        try { model.send({type: "ping"}); } catch (e) {}
        if (Date.now() - lastPong > model.get("ping_timeout_s") * 1000) lostKernel("no answer for " + model.get("ping_timeout_s") + " s", true);
      } else {
        lastPong = Date.now();   // background tabs throttle timers: do not count their silence
      }
    }, 2000);
    return () => {
      clearInterval(timer); banner.remove(); overlay.remove();
      document.removeEventListener("wheel", wheelGuard, {capture: true});
      if (kernel && kernel.statusChanged) {
        try { kernel.statusChanged.disconnect(onStatus); kernel.connectionStatusChanged.disconnect(onConnection); } catch (e) {}
      }
    };
  }
};
""" % {"parts": json.dumps(list(PART_KEYS)), "head": json.dumps(PROJECT_HEAD)}

CSS = """
.archistat-banner {align-items: center; gap: 6px; height: 28px; box-sizing: border-box; margin-left: 8px;
  background: #fff8e1; border: 1px solid #e0b400; border-radius: 4px; padding: 0 4px 0 10px;
  font: 14px sans-serif; color: #1b1f24; white-space: nowrap}
.archistat-banner-floating {position: fixed; bottom: 8px; right: 8px; z-index: 10000;
  box-shadow: 0 2px 8px rgba(0,0,0,.15)}
.archistat-banner button {font: 13px sans-serif; padding: 2px 12px; cursor: pointer}
.archistat-storage {display: inline-block}
/* a lost kernel: the page's widgets no longer answer, so they go behind this */
.archistat-lost {position: fixed; inset: 0; z-index: 10001; background: rgba(245, 247, 250, 0.97);
  display: flex; align-items: center; justify-content: center}
.archistat-lost-card {max-width: 560px; background: white; border: 1px solid #c5cbd6; border-left: 5px solid #a4161a;
  border-radius: 4px; padding: 20px 24px; font: 15px sans-serif; color: #1b1f24;
  box-shadow: 0 4px 18px rgba(0,0,0,.18)}
.archistat-lost-text {font-weight: 600; margin: 0 0 6px 0; line-height: 22px}
.archistat-lost-why {color: #4a5260; font-size: 13px; margin: 0 0 14px 0}
.archistat-lost-buttons button {font: 14px sans-serif; padding: 5px 18px; margin-right: 8px; cursor: pointer}
"""


class ProjectStorage(anywidget.AnyWidget):
    """The browser side of autosave, Save and downloads (see the module notes).

    Parameters
    ----------
    on_restore : callable, optional
        ``on_restore(project_json_text, label)`` when the user accepts the offered copy; ``label``
        is its time as the browser shows it ("14:02"); ``on_restore(text, label, exercise_json)``
        when an exercise was open then (``keep_exercise``); and ``views=`` the tabs' view
        settings kept with the work (``keep_views``), when there were any.
    """

    _esm = T.Unicode(ESM).tag(sync=True)
    _css = T.Unicode(CSS).tag(sync=True)
    building = T.Unicode("").tag(sync=True)
    program = T.Unicode("").tag(sync=True)
    layout = T.Unicode("").tag(sync=True)
    assembly = T.Unicode("").tag(sync=True)
    irregular = T.Unicode("").tag(sync=True)
    revision = T.Int(0).tag(sync=True)
    edited = T.Bool(False).tag(sync=True)
    project_name = T.Unicode("").tag(sync=True)
    session = T.Unicode("").tag(sync=True)
    ping_timeout_s = T.Float(20.0).tag(sync=True)
    exercise = T.Unicode("").tag(sync=True)   # the exercise open (its JSON), kept with the work
    views = T.Unicode("").tag(sync=True)      # each tab's view settings (zoom, pan) as JSON, kept with it

    def __init__(self, on_restore: Optional[Callable[[str], None]] = None, **kwargs):
        super().__init__(session=uuid.uuid4().hex, **kwargs)
        self.on_restore = on_restore
        self.events: list[dict] = []   # what the browser said (tests, diagnostics)
        self.on_msg(self._message)

    def store(self, parts: dict, edited: bool = True, name: str = "") -> None:
        """Hand the project to the browser: ``parts`` maps a project key to a document or None.

        Only keys present in ``parts`` are replaced, so one tab's change sends one part.
        """
        with self.hold_sync():
            for key, doc in parts.items():
                if key not in PART_KEYS:
                    raise ValueError(f"no project part {key!r}")
                setattr(self, key, doc.to_json() if doc is not None else "")
            self.edited = self.edited or edited
            if name:
                self.project_name = name
            self.revision += 1

    def keep_exercise(self, exercise) -> None:
        """Keep the exercise open (an ``Exercise``, or None when it closes) with the work, so a
        Restore after a reload or a lost kernel opens it again over the restored document."""
        text = exercise.to_json() if exercise is not None else ""
        if text != self.exercise:
            with self.hold_sync():
                self.exercise = text
                self.revision += 1

    def keep_views(self, views: dict) -> None:
        """Keep each tab's view settings (``{title: settings}``, plain JSON data) with the work, so a
        Restore after a reload shows the same zoom and pan. A view is no edit: ``edited`` stays."""
        text = json.dumps(views, sort_keys=True) if views else ""
        if text != self.views:
            with self.hold_sync():
                self.views = text
                self.revision += 1

    def project_json(self) -> str:
        """The project file Save downloads now (``project_text`` of the parts kept here)."""
        return project_text({key: getattr(self, key) for key in PART_KEYS}, self.project_name)

    def download(self, filename: str, mime: str, data: bytes) -> None:
        """Make the browser download ``data`` (a Blob made there; nothing is written on the server)."""
        self.send({"type": "download", "filename": filename, "mime": mime}, [bytes(data)])

    def _message(self, _widget, content, _buffers) -> None:
        if not isinstance(content, dict):
            return
        kind = content.get("type")
        if kind == "ping":
            self.send({"type": "pong"})
            return
        self.events.append({k: v for k, v in content.items() if k != "project"})
        del self.events[:-50]
        if kind == "restore" and self.on_restore is not None:
            text, label, exercise = content.get("project"), content.get("label"), content.get("exercise")
            views = content.get("views")
            if isinstance(text, str):
                try:
                    extra = {"views": views} if isinstance(views, str) and views else {}
                    if isinstance(exercise, str) and exercise:
                        self.on_restore(text, label if isinstance(label, str) else "", exercise, **extra)
                    else:
                        self.on_restore(text, label if isinstance(label, str) else "", **extra)
                except Exception:  # the restore handler reports in the page; never into the comm
                    log.exception("restore failed")
        elif kind == "storage_error":
            log.warning("browser storage refused the project: %s", content.get("message"))
