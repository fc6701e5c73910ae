"""Nothing lost: the project kept in the browser's localStorage, Save, downloads, and a lost kernel.

``ProjectStorage`` is a small anywidget. The shell sets one JSON text per project part
(``building``, ``program``, ``layout``, ``assembly``, ``irregular``) after every change and then
bumps ``revision``; the browser side writes the whole project to ``localStorage`` at once. So
only the part that changed crosses the websocket, and the browser always holds the last copy,
even when the kernel is gone.

On the next visit (a reload, a new tab, a lost kernel) the browser finds the copy of an
earlier page that had edits, keeps it aside, and offers it back: "Restore the work of 14:02?"
with Restore and Discard. Restore sends the project to the kernel (``on_restore(text)``), which
opens it like a file. The widget also draws the header's Save link (a Blob of the current
project made in the browser, so it works without a round trip) and performs downloads the
kernel asks for (``download(filename, mime, data)``: Export's files).

A kernel that dies or a connection that drops is seen in the browser: the widget manager's
kernel status (``dead``, ``restarting``, ``autorestarting``) or connection status
(``disconnected``), or no answer to a ping for 20 s. The page then says so in a banner that
stays in view and still offers the last copy for download.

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

ESM = r"""
const PARTS = ["building", "program", "layout", "assembly", "irregular"];
const KEY = "archistat:" + location.pathname + ":project";
const PREVIOUS = "archistat:" + location.pathname + ":previous";

function readRecord(key) {
  try { const r = JSON.parse(localStorage.getItem(key) || "null"); return r && r.parts ? r : null; }
  catch (e) { return null; }
}

function projectText(parts, name) {
  // parts are JSON texts written by the kernel: join them without parsing
  let out = '{"schema": 1, "type": "project", "name": ' + JSON.stringify(name || "");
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
      download(fileName(model), "application/json", projectText(currentParts(model), model.get("project_name")));
      model.send({type: "saved"});
    });
    el.appendChild(save);

    const banner = document.createElement("div");
    banner.className = "archistat-banner"; banner.style.display = "none";
    banner.setAttribute("role", "alert");
    document.body.appendChild(banner);   // fixed in view, above everything
    const show = (html) => { banner.innerHTML = html; banner.style.display = "block"; };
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
                    label: hhmm(offer.saved_at)});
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
                   name: model.get("project_name"), parts: currentParts(model)};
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
        if (lost && lostBySilence) {   // it was only busy: the kernel answers again
          lost = false; lostBySilence = false; hide(); el.dataset.kernel = "ok";
        }
      }
    });

    // -- a lost kernel: say so, and keep the last copy downloadable
    let lastPong = Date.now();
    let lostBySilence = false;
    const lostKernel = (why, silence) => {
      if (lost) return;
      lost = true;
      lostBySilence = !!silence;
      const rec = last || readRecord(KEY);
      show('<span class="archistat-banner-text">The connection to the server was lost (' + why + '). ' +
           (rec ? 'Your work of ' + hhmm(rec.saved_at) + ' is kept in this browser: ' : '') + '</span>' +
           (rec ? '<a class="archistat-link archistat-lost-download" href="#">Download it</a> ' : '') +
           '<span class="archistat-banner-text">Reload the page to continue' + (rec ? ' and restore it' : '') + '.</span>');
      const a = banner.querySelector(".archistat-lost-download");
      if (a) a.onclick = (ev) => { ev.preventDefault(); download(fileName(model), "application/json",
                                                                  projectText(rec.parts, rec.name)); };
      if (rec) {   // the next visit offers it even if this page had no edit
        rec.edited = true;
        try { localStorage.setItem(KEY, JSON.stringify(rec)); } catch (e) {}
      }
      el.dataset.kernel = "lost";
    };
    const timer = setInterval(() => {
      const k = model.widget_manager && model.widget_manager.kernel;
      if (k) {
        if (["dead", "restarting", "autorestarting"].includes(k.status)) { lostBySilence = false; lostKernel("the kernel stopped"); }
        else if (k.connectionStatus === "disconnected") { lostBySilence = false; lostKernel("the server does not answer"); }
      }
      if (!document.hidden) {
        try { model.send({type: "ping"}); } catch (e) {}
        if (Date.now() - lastPong > model.get("ping_timeout_s") * 1000) lostKernel("the kernel does not answer", true);
      } else {
        lastPong = Date.now();   // background tabs throttle timers: do not count their silence
      }
    }, 2000);
    return () => { clearInterval(timer); banner.remove(); };
  }
};
"""

CSS = """
.archistat-banner {position: fixed; top: 8px; left: 50%; transform: translateX(-50%); z-index: 10000;
  max-width: 900px; background: #fff8e1; border: 1px solid #e0b400; border-radius: 4px; padding: 8px 12px;
  font: 14px sans-serif; color: #1b1f24; box-shadow: 0 2px 8px rgba(0,0,0,.15)}
.archistat-banner button {font: 13px sans-serif; padding: 3px 12px; margin-left: 6px; cursor: pointer}
.archistat-storage {display: inline-block}
"""


class ProjectStorage(anywidget.AnyWidget):
    """The browser side of autosave, Save and downloads (see the module notes).

    Parameters
    ----------
    on_restore : callable, optional
        ``on_restore(project_json_text, label)`` when the user accepts the offered copy; ``label``
        is its time as the browser shows it ("14:02").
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

    def project_json(self) -> str:
        """The project as the browser will write it (the same joining of parts)."""
        body = {"schema": 1, "type": "project", "name": self.project_name}
        text = json.dumps(body)[:-1]
        for key in PART_KEYS:
            text += f', "{key}": ' + (getattr(self, key) or "null")
        return text + "}"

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
            text, label = content.get("project"), content.get("label")
            if isinstance(text, str):
                try:
                    self.on_restore(text, label if isinstance(label, str) else "")
                except Exception:  # the restore handler reports in the page; never into the comm
                    log.exception("restore failed")
        elif kind == "storage_error":
            log.warning("browser storage refused the project: %s", content.get("message"))
