// The studio page: follows the server's events, shows the grade, edits the file, reads pixels,
// orbits the cameras. Every render is the server's (the same engine as `shaderlab lab check`).
"use strict";

const TOKEN = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
const esc = (s) => String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);

let state = null; // the last /api/state
let shown = -1; // its version
let loaded = null; // the file's text as last loaded into (or saved from) the editor
let flipped = false;
let zoom = 2;
const chosen = {}; // scene index -> the stage whose pictures the student picked
let marks = [];

async function api(path, options = {}) {
  const headers = { "X-Studio-Token": TOKEN, ...(options.headers || {}) };
  const response = await fetch(path, { ...options, headers });
  if (!response.ok) throw new Error(`${response.status}: ${await response.text()}`);
  return response.json();
}

// --- the editor -----------------------------------------------------------------------------
const editor = CodeMirror($("editor"), { lineNumbers: true, indentUnit: 4, mode: "x-shader/x-fragment" });
editor.setOption("extraKeys", { "Ctrl-S": save, "Cmd-S": save });
editor.on("change", () => { $("disk").textContent = editor.getValue() === loaded ? "" : "not saved"; });
$("save").onclick = save;

async function save() {
  const text = editor.getValue();
  try {
    await api("/api/source", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ text }) });
    loaded = text;
    $("disk").textContent = "saved";
  } catch (e) {
    $("disk").textContent = `not saved: ${e.message}`;
  }
}

async function loadSource() {
  const { text } = await api("/api/source");
  if (text === loaded) return;
  if (loaded !== null && editor.getValue() !== loaded) {
    $("disk").textContent = "the file changed on disk; Save writes yours over it";
    return;
  }
  const cursor = editor.getCursor();
  loaded = text;
  editor.setValue(text);
  editor.setCursor(cursor);
  $("disk").textContent = "";
}

function markErrors(lines) {
  marks.forEach((m) => m.clear());
  marks = [];
  for (const [line, message] of lines || []) {
    const at = Math.max(0, Math.min(line - 1, editor.lineCount() - 1));
    const handle = editor.addLineClass(at, "background", "cm-error-line");
    marks.push({ clear: () => editor.removeLineClass(handle, "background", "cm-error-line") });
    const note = document.createElement("div");
    note.className = "cm-error-text";
    note.textContent = `line ${line}${message ? ": " + message : ""}`;
    marks.push(editor.addLineWidget(at, note));
  }
  if (lines && lines.length) editor.scrollIntoView({ line: lines[0][0] - 1, ch: 0 }, 120);
}

// --- the grade ------------------------------------------------------------------------------
function renderState(s) {
  const scoreChanged = !state || state.score !== s.score || state.status !== s.status;
  state = s;
  document.title = `${s.exercise.name}: ${s.score ?? "–"}/100 · shaderlab studio`;
  $("title").textContent = s.exercise.title;
  $("file").textContent = s.file;
  editor.setOption("mode", s.language === "python" ? "python" : "x-shader/x-fragment");
  const status = s.busy ? "grading" : s.status;
  $("status").dataset.status = status;
  $("status").textContent = s.busy ? "grading…" : s.status;
  $("score").textContent = s.status === "graded" || s.status === "compile error" ? `${s.score} / 100` : "–";
  $("error").hidden = s.status === "graded" || !s.text;
  $("error").textContent = s.status === "graded" ? "" : s.error || s.text;
  markErrors(s.error_lines);
  $("first").textContent = s.first_failure || "";
  $("orbit-error").hidden = !s.orbit_error;
  $("orbit-error").textContent = s.orbit_error || "";
  if (scoreChanged) for (const k in chosen) delete chosen[k];
  const scenes = s.scenes || [];
  const stages = s.stages || [];
  const rows = s.rows || [];
  const head = s.language === "python" ? "function" : "scene";
  $("table").innerHTML = rows.length
    ? `<tr><th>${head}</th>${stages.map((t) => `<th title="${esc(t.what)}">${esc(t.name)}</th>`).join("")}</tr>` +
      rows.map((row, k) => `<tr><td>${head === "scene" ? k + 1 + ". " : ""}${esc(row.name)}</td>` +
        row.cells.map((c) => `<td class="${c.status}" title="${esc(c.text)}">${esc(c.shown)}</td>`).join("") + "</tr>").join("")
    : "";
  $("hints").innerHTML = (s.hints || []).map((h) =>
    `<li><b>${esc(h.stage)}</b>${h.where.length ? ` (scene ${h.where.map((w) => w + 1).join(", ")})` : ""}: ${esc(h.hint)}</li>`).join("");
  renderScenes(scenes);
}

function renderScenes(scenes) {
  const root = $("scenes");
  if (root.children.length !== scenes.length) {
    root.innerHTML = "";
    for (const sc of scenes) root.appendChild(sceneCard(sc.index));
  }
  for (const sc of scenes) {
    const card = root.children[sc.index];
    card.querySelector(".name").textContent = `Scene ${sc.index + 1}: ${sc.name}`;
    card.querySelector(".orbit").textContent = sc.azimuth || sc.elevation
      ? `camera turned ${sc.azimuth.toFixed(0)}° around, ${sc.elevation.toFixed(0)}° up` : "its own camera";
    const stage = sc.pictured.includes(chosen[sc.index]) ? chosen[sc.index] : sc.focus;
    card.querySelector(".tabs").innerHTML = sc.pictured.map((name) => {
      const cell = sc.cells.find((c) => c.stage === name);
      return `<button class="${cell.status}${name === stage ? " on" : ""}" data-stage="${esc(name)}" title="${esc(cell.text)}">${esc(name)}</button>`;
    }).join("");
    card.querySelectorAll(".tabs button").forEach((b) => (b.onclick = () => { chosen[sc.index] = b.dataset.stage; renderScenes(state.scenes); }));
    const k = sc.cells.findIndex((c) => c.stage === stage);
    const kinds = flipped ? ["reference", "student", "heat"] : ["student", "reference", "heat"];
    const labels = { student: "yours", reference: "the reference", heat: "difference" };
    card.querySelectorAll("figure").forEach((fig, n) => {
      const img = fig.querySelector("img");
      img.dataset.kind = kinds[n];
      img.dataset.width = sc.width;
      img.dataset.height = sc.height;
      img.width = sc.width * zoom;
      img.height = sc.height * zoom;
      img.src = k < 0 ? "" : `/api/picture/${sc.index}/${k}/${kinds[n]}.png?v=${state.version}`;
      img.alt = `${labels[kinds[n]]}: ${stage}`;
      fig.querySelector("figcaption").textContent = `${labels[kinds[n]]} · ${stage}`;
    });
  }
}

function sceneCard(index) {
  const card = document.createElement("div");
  card.className = "scene";
  card.dataset.index = index;
  card.innerHTML = `<h3><span class="name"></span><span class="orbit"></span>
    <button data-turn="-20,0" title="orbit left">◀</button><button data-turn="20,0" title="orbit right">▶</button>
    <button data-turn="0,20" title="orbit up">▲</button><button data-turn="0,-20" title="orbit down">▼</button>
    <button data-turn="reset" title="the scene's own camera">reset</button></h3>
    <div class="tabs"></div><div class="images">` +
    [0, 1, 2].map(() => `<figure><img><div class="cursor"></div><figcaption></figcaption></figure>`).join("") + "</div>";
  card.querySelectorAll("[data-turn]").forEach((b) => (b.onclick = () => {
    const sc = state.scenes[index];
    if (b.dataset.turn === "reset") return orbit(index, 0, 0);
    const [da, de] = b.dataset.turn.split(",").map(Number);
    orbit(index, sc.azimuth + da, sc.elevation + de);
  }));
  card.querySelectorAll("img").forEach((img) => attachPointer(img, index));
  return card;
}

// --- orbit and inspect ------------------------------------------------------------------------
async function orbit(index, azimuth, elevation) {
  $("status").dataset.status = "grading";
  $("status").textContent = "rendering…";
  try {
    await api("/api/orbit", { method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ scene: index, azimuth, elevation }) });
  } catch (e) {
    $("orbit-error").hidden = false;
    $("orbit-error").textContent = e.message;
  }
  await refresh();
}

function pixelAt(img, event) {
  const w = Number(img.dataset.width), h = Number(img.dataset.height);
  const x = Math.floor((event.offsetX / img.clientWidth) * w), y = Math.floor((event.offsetY / img.clientHeight) * h);
  return [Math.max(0, Math.min(w - 1, x)), Math.max(0, Math.min(h - 1, y))];
}

function attachPointer(img, index) {
  let drag = null;
  img.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY }; img.setPointerCapture(e.pointerId); });
  img.addEventListener("pointerup", (e) => {
    if (drag && Math.hypot(e.clientX - drag.x, e.clientY - drag.y) > 4) {
      const sc = state.scenes[index];
      orbit(index, sc.azimuth + (e.clientX - drag.x) * 0.5, sc.elevation + (e.clientY - drag.y) * 0.5);
    }
    drag = null;
  });
  img.addEventListener("mousemove", (e) => { if (!drag) inspect(index, ...pixelAt(img, e)); });
}

let inspecting = 0;
async function inspect(index, x, y) {
  const ticket = ++inspecting;
  document.querySelectorAll(`.scene[data-index="${index}"] .cursor`).forEach((c) => {
    Object.assign(c.style, { display: "block", left: `${x * zoom}px`, top: `${y * zoom}px`, width: `${zoom}px`, height: `${zoom}px` });
  });
  let p;
  try { p = await api(`/api/pixel?scene=${index}&x=${x}&y=${y}`); } catch (e) { return; }
  if (ticket !== inspecting) return;
  const value = (side, channels) => {
    if (!side) return "not graded";
    if (!side.drawn) return "nothing drawn";
    const v = side.value;
    const rgb = channels >= 3 ? `rgb(${v[0]},${v[1]},${v[2]})` : `rgb(${v[0]},${v[0]},${v[0]})`;
    return `<span class="swatch" style="background:${rgb}"></span> ${v.map((c) => (c / 255).toFixed(3)).join(" ")}`;
  };
  const row = (label, a, b) => `<tr><td>${label}</td><td class="${a !== b ? "differs" : ""}" data-side="student">${a}</td>` +
    `<td data-side="reference">${b}</td></tr>`;
  $("inspector").innerHTML = `<b>scene ${index + 1}, pixel (${x}, ${y})</b>` + p.views.map((v) => {
    const s = v.student, r = v.reference;
    return `<h4 data-view="${esc(v.view)}">${esc(v.view)}${v.ambiguous ? " (not compared here)" : ""}</h4>` +
      `<table data-view="${esc(v.view)}"><tr><td></td><td>yours</td><td>reference</td></tr>` +
      row("value", value(s, v.channels), value(r, v.channels)) +
      row("triangle", s ? s.triangle_id : "–", r.triangle_id) +
      row("depth", s && s.drawn ? `${s.depth_units}` : "–", r.drawn ? `${r.depth_units}` : "–") + "</table>";
  }).join("") + `<p class="help">values in [0, 1] as stored (unorm8); depth in units of 2^-24</p>`;
}

$("zoom").onchange = () => { zoom = Number($("zoom").value); if (state) renderScenes(state.scenes); };
$("flip").onclick = flip;
document.addEventListener("keydown", (e) => {
  if (e.target.closest && e.target.closest(".CodeMirror")) return;
  if (e.key === "f" || e.key === "F") flip();
});
function flip() { flipped = !flipped; $("flip").classList.toggle("on", flipped); if (state) renderScenes(state.scenes); }

// --- following the server ---------------------------------------------------------------------
async function refresh() {
  const s = await api("/api/state");
  if (s.version === shown && state) return;
  shown = s.version;
  await loadSource(); // first: setValue drops the editor's marks, which renderState sets
  renderState(s);
}

function follow() {
  const events = new EventSource(`/api/events?token=${encodeURIComponent(TOKEN)}`);
  events.onmessage = (e) => {
    const { version, busy } = JSON.parse(e.data);
    if (version !== shown) refresh().catch(() => {});
    else if (state) { $("status").dataset.status = busy ? "grading" : state.status; }
  };
  // EventSource reconnects by itself, to a restarted server too (the same port and token)
  events.onerror = () => { $("status").dataset.status = "offline"; $("status").textContent = "server unreachable: retrying"; shown = -1; };
}

follow();
