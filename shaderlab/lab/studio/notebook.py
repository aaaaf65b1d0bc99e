"""The twins in Jupyter: a widget to orbit a scene and flip between the GPU's render and
the reference's.

    from shaderlab.lab.studio.notebook import orbit_widget
    orbit_widget(scene, RenderOptions(width=160, height=120))   # needs the `notebook` extra

(A Frame shows as its picture, a Comparison as its three images and stage counts, and a
lab check's Result as its feedback, without importing anything: Frame._repr_png_,
Comparison._repr_html_, Result._repr_html_.)
"""

from __future__ import annotations

from typing import Any

ESM = """
export default {
  render({ model, el }) {
    const img = document.createElement("img");
    img.style.imageRendering = "pixelated";
    const bar = document.createElement("div");
    const label = document.createElement("span");
    const button = (text, act) => { const b = document.createElement("button"); b.textContent = text; b.onclick = act; bar.appendChild(b); };
    const turn = (da, de) => { model.set("azimuth", model.get("azimuth") + da); model.set("elevation", model.get("elevation") + de); model.save_changes(); };
    button("◀", () => turn(-20, 0)); button("▶", () => turn(20, 0)); button("▲", () => turn(0, 20)); button("▼", () => turn(0, -20));
    button("flip", () => { model.set("side", model.get("side") === "gpu" ? "reference" : "gpu"); model.save_changes(); });
    bar.appendChild(label);
    const show = () => {
      const png = model.get("png");
      const bytes = new Uint8Array(png.buffer ? png.buffer : png);
      img.src = URL.createObjectURL(new Blob([bytes], { type: "image/png" }));
      img.width = model.get("width") * model.get("zoom");
      label.textContent = ` ${model.get("side")} · ${model.get("summary")}`;
    };
    model.on("change:png", show); model.on("change:summary", show);
    el.append(img, bar); show();
  },
};
"""


def orbit_widget(scene, options, zoom: int = 2, renderer=None):
    """A widget (anywidget: the `notebook` extra) showing `scene` rendered by the GPU or
    the reference, with buttons to orbit the camera and flip between the two; each turn
    renders both again in the kernel (the same engines as everywhere else) and compares them."""
    from shaderlab.extras import require

    anywidget: Any = require("anywidget", "notebook")
    import traitlets

    from shaderlab import gl, reference
    from shaderlab.comparison import color_bound, compare
    from shaderlab.io.outputs import encode_png
    from shaderlab.lab.studio.worker import orbit_centre, orbited_camera

    centre = orbit_centre(scene)
    magnified = zoom  # a class body cannot read the argument under the trait's own name

    class OrbitWidget(anywidget.AnyWidget):
        _esm = ESM
        azimuth = traitlets.Float(0.0).tag(sync=True)
        elevation = traitlets.Float(0.0).tag(sync=True)
        side = traitlets.Unicode("gpu").tag(sync=True)
        png = traitlets.Bytes(b"").tag(sync=True)
        summary = traitlets.Unicode("").tag(sync=True)
        width = traitlets.Int(options.width).tag(sync=True)
        zoom = traitlets.Int(magnified).tag(sync=True)

        def __init__(self):
            super().__init__()
            self.frames = {}
            self._render()

        @traitlets.observe("azimuth", "elevation")
        def _turned(self, change):
            self._render()

        @traitlets.observe("side")
        def _flipped(self, change):
            if change["new"] not in self.frames:
                raise traitlets.TraitError(f"side is 'gpu' or 'reference', not {change['new']!r}")
            self._show()

        def _render(self):
            camera = orbited_camera(scene.camera, centre, self.azimuth, self.elevation)
            turned = type(scene)(meshes=scene.meshes, lights=scene.lights, camera=camera)
            self.scene = turned
            self.frames = {
                "gpu": (renderer or gl).render(turned, options),
                "reference": reference.render(turned, options),
            }
            ref = self.frames["reference"]
            bound = color_bound(turned, options, ref)  # the policy's bound, as `shaderlab compare` uses
            self.comparison = compare(self.frames["gpu"], ref, color_tolerance=bound)
            self.summary = "passed" if self.comparison.passed else f"differs first in {self.comparison.first_failure}"
            self._show()

        def _show(self):
            self.png = encode_png("color", self.frames[self.side].picture())

    return OrbitWidget()
