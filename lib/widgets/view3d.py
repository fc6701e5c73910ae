"""A 3D view drawn by WebGL in the browser (k3d 3.2.0): the Masonry blocks or the whole building.

The browser orbits (left drag), pans (right drag) and zooms (wheel) on its own: no mouse move
reaches the kernel. The kernel sends geometry when the document changes
(:meth:`View3D.show_assembly`, :meth:`View3D.show_building`) and per-vertex colours alone when
only the colouring or the selection changes (:meth:`View3D.set_colours`, :meth:`View3D.select`),
which k3d sends as the one ``colors`` array of the mesh.

What k3d 3.2.0 does by default and this view turns off, in the browser, through k3d's
``additional_js_code`` (evaluated once in the plot's own scope):

- the camera is synced to the kernel every 200 ms while it moves (ten messages for a
  two-second orbit): here it is sent once, when the button is released or 0.4 s after the last
  wheel step, so the kernel still knows the camera (the PNG export, a restored view);
- in ``callback`` mode (needed for click callbacks) every mouse move over the mesh sends a
  hover message: here only clicks are sent;
- meshes are drawn by three.js's standard material under five lights, which software WebGL
  (SwiftShader, what headless Chromium and machines without a GPU have) fills at 34 ms a frame of
  the 576-block torus: here the fragment shader stops after the vertex colour and shades the face
  by one head light (4.6 ms; benchmarks/view3d.py);
- overlays (interfaces, arrows, the selection's outline; objects named ``overlay:…``) are drawn
  over the model whatever their depth, as the 2D view paints them last: an arch's joints and its
  thrust line lie inside it.

k3d ships its front end as an anywidget module (``anywidget`` is already the app's) that the
browser fetches from the kernel over the widget's own comm: no lab extension to install, and
nothing is loaded from outside the server (the browser test checks that no request leaves
127.0.0.1).

Picking: a click on the mesh reports the triangle under the pointer; the view maps it to its
:class:`lib.views.scene3d.Part` and calls the ``on_pick`` callbacks with it (None never: a click
on empty space reports nothing, as k3d's ray finds no object).
"""
from __future__ import annotations

import base64
import logging
from typing import Callable, Optional

import ipywidgets as W
import numpy as np

from lib.views import scene3d as s3

log = logging.getLogger(__name__)

# Evaluated by k3d once, inside its plot view (where ``view`` and ``K3DInstance`` are in scope;
# the names are k3d 3.2.0's own, pinned in requirements.txt; the browser test fails if they move).
_BROWSER_JS = r"""
K3DInstance.off(K3DInstance.events.CAMERA_CHANGE, view.cameraChangeId);
K3DInstance.off(K3DInstance.events.OBJECT_HOVERED, view.objectHoverCallback);
(function () {
  const el = K3DInstance.getWorld().renderer.domElement;
  let camera = null, timer = null;
  const send = () => {
    if (camera === null) return;
    const m = view.model;
    m._k3dOwnChange = (m._k3dOwnChange || 0) + 1;
    try { m.set('camera', camera); m.save_changes(); } finally { m._k3dOwnChange -= 1; }
    camera = null;
  };
  K3DInstance.on(K3DInstance.events.CAMERA_CHANGE, (c) => { camera = c; });
  el.addEventListener('pointerup', () => { clearTimeout(timer); timer = setTimeout(send, 50); });
  el.addEventListener('wheel', () => { clearTimeout(timer); timer = setTimeout(send, 400); }, {passive: true});
  // Every mesh of k3d's MeshStandardMaterial drawn with one cheap light: SwiftShader fills pixels
  // on the CPU, and the standard material under k3d's five lights cost 34 ms a frame of the torus
  // at 718 x 480 against 4.6 ms for a one-line shader (measured here, benchmarks/view3d.py). The
  // shader is k3d's own up to the colour (vertex colours, opacity), then returns before the
  // lights: the face's normal from the screen-space derivatives of its view position (flat
  // shading), a head light and a little from the upper left, as the 2D view shades.
  const EARLY = [
    '#include <color_fragment>',
    '{',
    '  vec3 n_ = normalize(cross(dFdx(vViewPosition), dFdy(vViewPosition)));',
    '  float l_ = 0.55 + 0.35 * abs(n_.z) + 0.15 * max(dot(n_, normalize(vec3(-0.4, 0.8, 0.45))), 0.0);',
    '  gl_FragColor = vec4(diffuseColor.rgb * l_, diffuseColor.a);',
    '  return;',
    '}'].join('\n');
  const cheap = (o) => {
    if (!o.isMesh || !o.material || o.material.__archistat || !o.material.isMeshStandardMaterial) return;
    const before = o.material.onBeforeCompile;
    o.material.onBeforeCompile = function (shader, renderer) {
      if (before) before.call(this, shader, renderer);
      shader.fragmentShader = shader.fragmentShader.replace('#include <color_fragment>', EARLY);
    };
    const key = o.material.customProgramCacheKey;
    o.material.customProgramCacheKey = function () { return (key ? key.call(this) : '') + '|archistat-flat'; };
    o.material.__archistat = true;
    o.material.needsUpdate = true;
  };
  // Overlays (named "overlay:…": interfaces, arrows, the selection's edges) are drawn over the
  // blocks whatever their depth, as the 2D view paints them last: the joints and the resultants
  // of an arch lie inside it.
  const xray = (top) => {
    if (top.__archistatXray !== undefined) return;
    const reg = globalThis.__k3dWidgets && globalThis.__k3dWidgets.objects;
    const entry = reg && reg[top.K3DIdentifier];
    const name = entry && entry.attributes && entry.attributes.name;
    if (typeof name !== 'string') return;
    top.__archistatEdges = name === 'edges';
    top.__archistatXray = name.startsWith('overlay:');
    if (!top.__archistatXray) return;
    // The interfaces are drawn over the blocks but depth-tested among themselves (the depth
    // buffer is cleared before them): where joints lie behind one another only the nearest is
    // blended in. Blended all at once, the 576-block torus's 1152 joints cost SwiftShader 70 ms a
    // frame against 31 without them (benchmarks/masonry.py --orbit).
    const joints = name === 'overlay:interfaces';
    top.__archistatJoints = joints;
    top.traverse((o) => {
      o.renderOrder = joints ? 5 : 10;
      const ms = Array.isArray(o.material) ? o.material : (o.material ? [o.material] : []);
      ms.forEach((m) => { m.depthTest = joints; m.depthWrite = joints; m.needsUpdate = true; });
      if (joints && o.isMesh) o.onBeforeRender = (renderer) => renderer.clearDepth();
    });
  };
  // The blocks' edges double a frame's cost in SwiftShader (8.6 to 17.5 ms for the torus's 6912
  // segments): they are left out while a button is held (an orbit or a pan) and come back on
  // release, as the 2D view leaves its arrows out while orbiting.
  // While a button is held the joints are drawn opaque in the same colours (blending is what a
  // translucent joint costs SwiftShader), translucent again on release; three.js reads
  // ``transparent`` and ``opacity`` at every draw, so no shader is rebuilt.
  const edges = (shown) => {
    K3DInstance.getWorld().K3DObjects.children.forEach((o) => {
      if (o.__archistatEdges) o.visible = shown;
      if (o.__archistatJoints) o.traverse((c) => {
        const ms = Array.isArray(c.material) ? c.material : (c.material ? [c.material] : []);
        ms.forEach((m) => {
          if (m.__archistatOpacity === undefined) m.__archistatOpacity = m.opacity;
          m.transparent = shown && m.__archistatOpacity < 1;
          m.opacity = shown ? m.__archistatOpacity : 1.0;
        });
      });
    });
  };
  el.addEventListener('pointerdown', () => edges(false));
  el.addEventListener('pointerup', () => { edges(true); K3DInstance.render(); });
  K3DInstance.on(K3DInstance.events.BEFORE_RENDER, () => {
    const root = K3DInstance.getWorld().K3DObjects;
    root.children.forEach(xray);
    root.traverse(cheap);
  });
  // The keys a page takes from its view (Escape, Delete, Backspace, Ctrl/Cmd+Z or Y): the
  // canvas takes the keyboard when pressed, and only these keys are sent, once per press.
  el.tabIndex = 0;
  el.style.outline = 'none';
  el.addEventListener('pointerdown', () => el.focus({preventScroll: true}));
  el.addEventListener('keydown', (e) => {
    const k = e.key || '';
    const undo = (e.ctrlKey || e.metaKey) && (k.toLowerCase() === 'z' || k.toLowerCase() === 'y');
    if (!undo && !['Escape', 'Delete', 'Backspace'].includes(k)) return;
    e.preventDefault();
    e.stopPropagation();
    view.model.send({msg_type: 'archistat_key', key: k, shift: e.shiftKey, ctrl: e.ctrlKey, meta: e.metaKey});
  });
  el.classList.add('archistat-view3d-canvas');
  window.__archistatView3D = (window.__archistatView3D || 0) + 1;
})();
"""

BACKGROUND = 0xFBFCFE


def _same_key(a, b) -> bool:
    """Keys of what a mesh was made from: the same kind, the same documents (by identity) and the
    same settings."""
    if a is None or b is None or len(a) != len(b):
        return False
    return all(x is y or (isinstance(x, (str, int, float, tuple)) and x == y) for x, y in zip(a, b))
FOV_DEG = 45.0
_NO_OVERLAYS = s3.Overlays()


class View3D:
    """The 3D view: one k3d plot in a box of ``width_px`` × ``height_px``.

    Parameters
    ----------
    width_px, height_px : int
        Size of the WebGL canvas (px). Fewer pixels draw faster: SwiftShader (software WebGL)
        fills every one of them on the CPU.
    antialias : int
        k3d's multisampling (0 is off: the cheapest frame, what the ≥ 30 frames a second of the
        576-block torus is measured with).

    Attributes
    ----------
    widget : ipywidgets.Box
        What a page puts in its layout.
    plot : k3d.plot.Plot
    mesh : s3.Mesh or None
        The main mesh shown (blocks, or walls, columns and beams).
    """

    def __init__(self, width_px: int = 720, height_px: int = 480, antialias: int = 0):
        import k3d   # the widget library is imported where it is used: the pure layers never need it

        self._k3d = k3d
        self.width_px, self.height_px = int(width_px), int(height_px)
        self.plot = k3d.plot(height=self.height_px, antialias=antialias, logarithmic_depth_buffer=False,
                             grid_visible=False, menu_visibility=False, fps_meter=False, axes_helper=0,
                             camera_mode="orbit", mode="callback", background_color=BACKGROUND,
                             camera_auto_fit=False, camera_fov=FOV_DEG, screenshot_scale=1.0, lighting=1.2,
                             additional_js_code=_BROWSER_JS)
        # k3d's front end asks for its standalone HTML exporter (844 kB over the websocket) when
        # the plot shows; the view has no HTML-snapshot menu, so the request goes unanswered
        # (the comm calls the plot's ``_handle_custom_msg`` by name, so the instance's own wins)
        handler = self.plot._handle_custom_msg
        self.plot._handle_custom_msg = lambda content, buffers: (
            None if content.get("msg_type") == "fetch_snapshot_source" else handler(content, buffers))
        self.plot.layout = W.Layout(width=f"{self.width_px}px")
        self.widget = W.Box([self.plot], layout=W.Layout(width=f"{self.width_px}px", height=f"{self.height_px}px",
                                                        min_width=f"{self.width_px}px", border="1px solid #ccd",
                                                        overflow="hidden"))
        self.widget.add_class("archistat-view3d")
        self.mesh: Optional[s3.Mesh] = None
        self._mesh_obj = None
        self._extra: dict = {}          # name -> k3d object of overlays and slabs
        self._geometry_key = None       # what the geometry shown was made from
        self._base_colours = None       # part colours before the selection's tint
        self._selected: Optional[tuple] = None
        self._pick_callbacks: list = []
        self._png_waiting: list = []
        self._subject = None
        self._edges_of = None
        self._overlays = None
        self._outlined = None           # (selection, vertices) the outline was drawn for
        self.sent_geometry = 0          # how often vertices went to the browser (the tests read it)
        self.sent_colours = 0
        self._key_callbacks: list = []
        self.plot.on_msg(self._on_msg)
        self.plot.observe(self._on_screenshot, "screenshot")

    # -- what is shown --------------------------------------------------------------------------
    def show_mesh(self, mesh: s3.Mesh, key=None, fit: bool = True) -> None:
        """Show ``mesh`` as the main object. With the same ``key`` as the mesh shown (compared
        item by item, documents by identity: they are immutable), only the colours are sent (the
        geometry in the browser is the same). New geometry is fitted in view unless ``fit`` is
        False (the same model reshaped: the camera the user chose stays)."""
        same = (key is not None and _same_key(key, self._geometry_key) and self._mesh_obj is not None
                and self.mesh is not None and len(self.mesh.vertices) == len(mesh.vertices))
        self.mesh = mesh
        if same:
            self._send_colours(mesh.colours)
            return
        self._geometry_key = key
        if self._mesh_obj is None:
            self._mesh_obj = self._k3d.mesh(mesh.vertices, mesh.indices, colors=mesh.colours, flat_shading=True,
                                            name="model")
            self._mesh_obj.click_callback = self._on_click
            self.plot += self._mesh_obj
        else:
            with self._mesh_obj.hold_sync():
                self._mesh_obj.vertices = mesh.vertices
                self._mesh_obj.indices = mesh.indices
                self._mesh_obj.colors = mesh.colours
        self.sent_geometry += 1
        if len(mesh.vertices) and (fit or not self.plot.camera):
            self.plot.camera = s3.fit_camera(mesh.bounds(), FOV_DEG)

    def _show(self, mesh: s3.Mesh, key, base, selection, fit: bool = True) -> None:
        """The main mesh with its part colours ``base`` and the selection's tint, sent once."""
        self._base_colours = np.array(base, np.uint32)
        self._selected = selection
        self.show_mesh(mesh.with_colours(self._tinted(self._base_colours, mesh)), key, fit)
        self._outline()

    def show_assembly(self, assembly, colours=None, overlays: Optional[s3.Overlays] = None,
                      selection: Optional[str] = None, fit: bool = True) -> None:
        """The blocks of an assembly in one mesh, with its overlays.

        Parameters
        ----------
        assembly : lib.model.Assembly
        colours : sequence of int, optional
            ``0xRRGGBB`` per block (default ``scene3d.block_colours``).
        overlays : scene3d.Overlays, optional
            Interfaces, arrows and lines (``scene3d.assembly_overlays``); None removes them. The
            same object as last time is not sent again.
        selection : str, optional
            A block id to highlight (tinted blue and outlined, as :meth:`select`).
        fit : bool
            Fit a new assembly in view (default); False keeps the camera (a reshaped model).
        """
        cols = s3.block_colours(assembly) if colours is None else np.asarray(colours, np.uint32)
        key = ("assembly", assembly)
        if _same_key(key, self._geometry_key) and self.mesh is not None:
            mesh = self.mesh
        else:
            mesh = s3.assembly_mesh(assembly, cols)
        self._subject = assembly
        self._show(mesh, key, cols, (selection, None, None) if selection is not None else None, fit)
        self.set_overlays(overlays or _NO_OVERLAYS)
        self._show_slabs(None)
        self._show_edges(assembly)

    def show_building(self, building, result=None, colouring: str = "kinds", stage: str = "laid out",
                      selection: Optional[str] = None, level: Optional[int] = None,
                      target: Optional[tuple] = None) -> None:
        """The whole building: storeys stacked, walls with their openings, slabs, columns, beams.

        Parameters
        ----------
        building : lib.model.Building
        result : lib.views.plan.PlanResult, optional
            Its structural grids and analyses (the check, or a stabilization waiting for Accept).
        colouring : str
            ``"kinds"``, ``"utilisation"`` or ``"fe"``, as the plan. Another colouring of the
            same building and result sends colours only.
        selection, level, target : optional
            What to highlight, as :meth:`select` takes it (the plan's ``selected``, ``level`` and
            ``target``).
        """
        scene = s3.building_scene(building, result, colouring, stage)
        key = ("building", building, result, stage)
        self._subject = building
        chosen = None if selection is None and target is None else (selection, level, target)
        self._show(scene.solid, key, s3.part_colours(scene.solid), chosen)
        self.set_overlays(_NO_OVERLAYS)
        self._show_slabs(scene.slabs)
        self._show_edges(None)

    def _show_edges(self, assembly) -> None:
        """The blocks' edges as thin dark lines (sent with the geometry, once per document)."""
        obj = self._extra.get("edges")
        if assembly is None:
            if obj is not None:
                obj.visible = False
            return
        if obj is not None and obj.visible and self._edges_of is assembly:
            return
        pts = s3.assembly_edges(assembly)
        idx = np.arange(len(pts), dtype=np.uint32).reshape(-1, 2)
        self._edges_of = assembly
        if obj is None:
            obj = self._k3d.lines(pts, idx, indices_type="segment", color=s3.EDGE_RGB, shader="simple",
                                  name="edges")
            self._extra["edges"] = obj
            self.plot += obj
        else:
            with obj.hold_sync():
                obj.vertices, obj.indices, obj.visible = pts, idx, True

    def _show_slabs(self, slabs: Optional[s3.Mesh]) -> None:
        obj = self._extra.get("slabs")
        if slabs is None or slabs.n_triangles == 0:
            if obj is not None:
                obj.visible = False
            return
        if obj is None:
            obj = self._k3d.mesh(slabs.vertices, slabs.indices, colors=slabs.colours, opacity=0.45,
                                 flat_shading=True, side="double", name="slabs")
            self._extra["slabs"] = obj
            self.plot += obj
        else:
            with obj.hold_sync():
                obj.vertices, obj.indices, obj.colors, obj.visible = slabs.vertices, slabs.indices, slabs.colours, True

    def set_overlays(self, overlays: s3.Overlays) -> None:
        """Interfaces, arrows and lines over the model (those not given are hidden); the same
        object as last time sends nothing."""
        if overlays is self._overlays:
            return
        self._overlays = overlays
        shown = set()
        if overlays.interfaces is not None and overlays.interfaces.n_triangles:
            m = overlays.interfaces
            self._put("interfaces", lambda: self._k3d.mesh(m.vertices, m.indices, colors=m.colours, opacity=0.5,
                                                           flat_shading=True, name="overlay:interfaces"),
                      vertices=m.vertices, indices=m.indices, colors=m.colours)
            shown.add("interfaces")
        radius = self._radius()
        for a in overlays.arrows:
            n = len(a.origins)
            cols = np.full(2 * n, a.colour, np.uint32)
            self._put(f"arrows:{a.name}", lambda: self._k3d.vectors(a.origins, a.vectors, colors=cols,
                                                                   head_size=1.5, line_width=0.008 * radius,
                                                                   name=f"overlay:{a.name}"),
                      origins=a.origins, vectors=a.vectors, colors=cols)
            shown.add(f"arrows:{a.name}")
        for ln in overlays.lines:
            idx = np.arange(len(ln.points), dtype=np.uint32).reshape(-1, 2)
            self._put(f"lines:{ln.name}", lambda: self._k3d.lines(ln.points, idx, indices_type="segment",
                                                                 color=ln.colour, shader="simple", name=f"overlay:{ln.name}"),
                      vertices=ln.points, indices=idx, color=ln.colour)
            shown.add(f"lines:{ln.name}")
        for name, obj in self._extra.items():
            if name not in shown and name not in ("slabs", "edges", "lines:selection"):
                obj.visible = False

    def _put(self, name, make, **arrays) -> None:
        obj = self._extra.get(name)
        if obj is not None and any(np.shape(getattr(obj, k)) != np.shape(v) for k, v in arrays.items()
                                   if isinstance(v, np.ndarray)):
            # k3d's browser side applies the arrays of one update one by one and checks each
            # against the others ("vectors and origins should have the same length"): another
            # count of arrows, segments or triangles is a new object
            self.plot -= obj
            obj = None
        if obj is None:
            obj = make()
            self._extra[name] = obj
            self.plot += obj
            return
        with obj.hold_sync():
            for k, v in arrays.items():
                setattr(obj, k, v)
            obj.visible = True

    def _radius(self) -> float:
        if self.mesh is None or not len(self.mesh.vertices):
            return 1.0
        lo, hi = self.mesh.bounds()
        return float(np.linalg.norm(np.subtract(hi, lo)) / 2) or 1.0

    # -- colours and selection --------------------------------------------------------------------
    def set_colours(self, part_colours) -> None:
        """New colours, one ``0xRRGGBB`` per part (per block for an assembly), geometry unchanged:
        only the mesh's per-vertex colour array is sent."""
        if self.mesh is None:
            return
        self._base_colours = np.asarray(part_colours, np.uint32)
        self.mesh = self.mesh.with_colours(self._tinted(self._base_colours))
        self._send_colours(self.mesh.colours)

    def _send_colours(self, colours) -> None:
        """The colours to the browser, unless it has these already (a page renders after every
        change of its state, most of which change no colour)."""
        current = self._mesh_obj.colors
        if current is not None and np.array_equal(np.asarray(current), colours):
            return
        self._mesh_obj.colors = colours
        self.sent_colours += 1

    def _tinted(self, base, mesh=None):
        mesh = mesh if mesh is not None else self.mesh
        out = np.array(base, np.uint32)
        if self._selected is not None and mesh is not None:
            tint = s3.rgb_int(s3.SELECTION_COLOUR)
            for k in s3.selected_parts(mesh, *self._selected):
                out[k] = s3.mix_int(int(out[k]), tint, 0.55)
        return out

    def _outline(self) -> None:
        """The selection's outline, drawn over the model (hidden when nothing is selected); the
        same selection on the same geometry sends nothing."""
        mark = (self._selected, None if self.mesh is None else self.mesh.vertices)
        if self._outlined is not None and mark[0] == self._outlined[0] and mark[1] is self._outlined[1]:
            return
        self._outlined = mark
        pts = s3.part_edges(self.mesh, *self._selected) if self._selected and self.mesh is not None \
            else np.zeros((0, 3), np.float32)
        if len(pts):
            idx = np.arange(len(pts), dtype=np.uint32).reshape(-1, 2)
            self._put("lines:selection", lambda: self._k3d.lines(pts, idx, indices_type="segment",
                                                                color=s3.rgb_int(s3.SELECTION_COLOUR),
                                                                shader="simple", name="overlay:selection"),
                      vertices=pts, indices=idx)
        elif "lines:selection" in self._extra:
            self._extra["lines:selection"].visible = False

    def select(self, ident: Optional[str] = None, level: Optional[int] = None, grid: Optional[tuple] = None) -> None:
        """Highlight what is selected, tinted toward the selection blue with its outline drawn
        over the model; nothing (all None) clears it. Only colours and the outline are sent.

        Parameters
        ----------
        ident : str, optional
            A block id, or a building element's document id (a wall's host: ``"boundary"``, a
            projection or a room; a real column or beam of the document; a grid member's id).
        level : int, optional
            Only on this storey (the plan's ``PlanView.level``).
        grid : tuple, optional
            A member of the structural grid, ``("column" | "beam" | "slab", index)`` on ``level``
            (the plan's ``PlanView.target``).
        """
        if self.mesh is None:
            return
        if self._base_colours is None:
            self._base_colours = s3.part_colours(self.mesh)
        self._selected = None if ident is None and grid is None else (ident, level, grid)
        self.mesh = self.mesh.with_colours(self._tinted(self._base_colours))
        self._send_colours(self.mesh.colours)
        self._outline()

    @property
    def selected(self) -> Optional[tuple]:
        """``(ident, level, grid)`` of the selection shown, or None."""
        return self._selected

    # -- picking ------------------------------------------------------------------------------------
    def on_pick(self, callback: Callable[[s3.Part], None]) -> None:
        """Call ``callback(part)`` when a part is clicked in the browser."""
        self._pick_callbacks.append(callback)

    def _on_click(self, content) -> None:
        k = content.get("face_index")
        part = self.mesh.part_of_triangle(int(k)) if self.mesh is not None and k is not None else None
        if part is None:
            return
        for cb in list(self._pick_callbacks):
            try:
                cb(part)
            except Exception:       # a page's handler failing must not stop the others
                log.exception("pick callback failed")

    def on_key(self, callback: Callable[[str, bool, bool, bool], None]) -> None:
        """Call ``callback(key, shift, ctrl, meta)`` when a key is pressed on the canvas (it takes
        the keyboard when clicked): Escape, Delete, Backspace and Ctrl/Cmd+Z or Y only, the keys
        a page's selection and undo need (the others stay in the browser)."""
        self._key_callbacks.append(callback)

    def _on_msg(self, _widget, content, _buffers) -> None:
        if not isinstance(content, dict) or content.get("msg_type") != "archistat_key":
            return
        key = content.get("key")
        if not isinstance(key, str) or len(key) > 20:     # from the browser: untrusted
            return
        flags = [bool(content.get(k)) for k in ("shift", "ctrl", "meta")]
        for cb in list(self._key_callbacks):
            try:
                cb(key, *flags)
            except Exception:
                log.exception("key callback failed")

    def press_key(self, key: str, shift: bool = False, ctrl: bool = False, meta: bool = False) -> None:
        """What a key pressed on the canvas does (the browser's message, for tests without one)."""
        self.plot._handle_custom_msg({"msg_type": "archistat_key", "key": key, "shift": shift, "ctrl": ctrl,
                                      "meta": meta}, [])

    def pick_triangle(self, k: int) -> None:
        """What a click on triangle ``k`` does (the browser's message, for tests without one)."""
        self._on_click({"face_index": k})

    # -- camera and PNG -----------------------------------------------------------------------------
    @property
    def camera(self):
        """The browser's camera as last sent (after an orbit's release): position, target, up (m)."""
        return list(self.plot.camera)

    def reset_camera(self) -> None:
        """The camera that shows the whole model, from the south-west and above."""
        if self.mesh is not None and len(self.mesh.vertices):
            self.plot.camera = s3.fit_camera(self.mesh.bounds(), FOV_DEG)

    def zoom(self, factor: float) -> None:
        """Move the camera toward its target by ``factor`` (2: half the distance), from the camera
        the browser last sent (a Zoom button; the wheel zooms in the browser alone)."""
        cam = list(self.plot.camera) or (s3.fit_camera(self.mesh.bounds(), FOV_DEG) if self.mesh is not None else [])
        if len(cam) != 9 or factor <= 0:
            return
        eye, target = np.array(cam[:3], float), np.array(cam[3:6], float)
        self.plot.camera = [*map(float, target + (eye - target) / factor), *cam[3:]]

    def request_png(self, callback: Callable[[bytes], None]) -> None:
        """Ask the browser for a PNG of the canvas as it is drawn; ``callback(png_bytes)`` runs when
        it arrives (the kernel cannot wait for it: the answer comes through the same loop)."""
        self._png_waiting.append(callback)
        self.plot.fetch_screenshot(only_canvas=True)

    def _on_screenshot(self, change) -> None:
        data = change["new"]
        if not data:
            return
        png = base64.b64decode(data)
        waiting, self._png_waiting = self._png_waiting, []
        for cb in waiting:
            try:
                cb(png)
            except Exception:
                log.exception("PNG callback failed")

    @property
    def last_png(self) -> Optional[bytes]:
        """The last PNG the browser sent (None before the first :meth:`request_png`)."""
        return base64.b64decode(self.plot.screenshot) if self.plot.screenshot else None
