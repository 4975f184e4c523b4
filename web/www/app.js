// The page: editor, live optimum, proof, direction chart, simulation, comparison, sweep viewer.
// All numbers come from the omniform library (wasm) in Web Workers: `live` re-optimizes after
// each edit, `jobs` runs proofs, simulations, comparisons and downloads (cancel restarts it).
import { Engine } from "./engine.js";
import { el, lineChart, COLOURS } from "./charts.js";
import * as L from "./lattice.js";
import { openSweep } from "./sweep.js";

const $ = (id) => document.getElementById(id);
const live = new Engine();
const jobs = new Engine();
const LIVE_OPTIONS = { energy_check: "none" };

// The page state: the formation being edited and the last good result.
const state = {
  name: "formation",
  wheel_radius: 0.028,
  module_diameter: 0.1,
  modules: [],
  lattice: "square",
  // The formation file's text as loaded (sent as is until the first edit), and its source name.
  text: null,
  source: "editor",
  preset: null,
  undo: [],
  result: null, // the last optimum: {value, ms, text, source}
  generation: 0,
};
window.omniform = { ready: false, state, timings: {} };

function setStatus(node, text, kind = "") {
  node.textContent = text;
  node.className = `status ${kind}`;
}

// The text and source name to send to the library for the current formation.
function current() {
  if (state.text !== null) return { text: state.text, source: state.source };
  return { text: JSON.stringify(L.formationFile(state), null, 2) + "\n", source: "editor" };
}

// ---- editing ----------------------------------------------------------------------------------

function snapshot() {
  return JSON.stringify({ modules: state.modules, text: state.text, source: state.source, name: state.name,
    wheel_radius: state.wheel_radius, module_diameter: state.module_diameter, preset: state.preset });
}

function edit(change) {
  state.undo.push(snapshot());
  if (state.undo.length > 200) state.undo.shift();
  change();
  state.text = null;
  state.source = "editor";
  state.preset = null;
  changed();
}

function undo() {
  const prev = state.undo.pop();
  if (!prev) return;
  Object.assign(state, JSON.parse(prev));
  changed();
}

function addAt([x, y]) {
  edit(() => state.modules.push({ id: freeId(), x, y }));
}

function freeId() {
  const used = new Set(state.modules.map((m) => m.id));
  for (let i = state.modules.length; ; i++) if (!used.has(`m${i}`)) return `m${i}`;
}

function removeAt(index) {
  edit(() => state.modules.splice(index, 1));
}

function moveTo(index, [x, y]) {
  edit(() => { state.modules[index] = { ...state.modules[index], x, y }; });
}

// Loads a formation or result file's text; on error the last good state stays.
async function loadText(text, source, preset = null) {
  try {
    const { value } = await live.call("validate", [text, source]);
    state.undo.push(snapshot());
    state.text = text;
    state.source = source;
    state.preset = preset;
    state.name = value.name;
    state.wheel_radius = value.wheel_radius;
    state.module_diameter = value.module_diameter;
    state.modules = value.modules.map((m) => ({ id: m.id, x: m.x, y: m.y }));
    const d = state.module_diameter;
    state.lattice = L.fits("square", state.modules, d) ? "square" : L.fits("hex", state.modules, d) ? "hex" : "free";
    document.querySelector(`input[name=lattice][value=${state.lattice}]`).checked = true;
    changed();
  } catch (e) {
    setStatus($("status"), e.message, "error");
  }
}

// ---- drawing ----------------------------------------------------------------------------------

function drawEditor() {
  const svg = $("editor");
  const d = state.module_diameter;
  svg.replaceChildren();
  const defs = el("defs", {}, svg);
  const marker = el("marker", { id: "head", viewBox: "0 0 10 10", refX: 8, refY: 5, markerWidth: 4, markerHeight: 4, orient: "auto-start-reverse" }, defs);
  el("path", { d: "M0,0 L10,5 L0,10 z", fill: "#1f6feb" }, marker);
  const sites = L.candidateSites(state.lattice, state.modules, d);
  const all = [...sites, ...state.modules.map((m) => [m.x, m.y])];
  const xs = all.map((p) => p[0]), ys = all.map((p) => -p[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs) - d, Math.max(...xs) + d, Math.min(...ys) - d, Math.max(...ys) + d];
  svg.setAttribute("viewBox", `${x0} ${y0} ${x1 - x0} ${y1 - y0}`);
  const g = el("g", {}, svg);
  for (const [x, y] of sites) {
    const c = el("circle", { cx: x, cy: -y, r: d * 0.12, class: "site", "data-site": `${x},${y}` }, g);
    c.addEventListener("click", () => addAt([x, y]));
  }
  const res = state.result;
  const headings = res && res.value.formation.modules.map((m) => m.heading);
  const fresh = res && res.generation === state.generation;
  if (fresh) {
    for (const [i, j] of res.value.formation.docks) {
      const [a, b] = [state.modules[i], state.modules[j]];
      if (a && b) el("line", { x1: a.x, y1: -a.y, x2: b.x, y2: -b.y, class: "dock" }, g);
    }
  }
  state.modules.forEach((m, i) => {
    const poly = [];
    for (let k = 0; k < 24; k++) {
      const t = (2 * Math.PI * (k + 0.5)) / 24;
      const rr = d / 2 / Math.cos(Math.PI / 24);
      poly.push(`${(m.x + rr * Math.cos(t)).toFixed(5)},${(-(m.y + rr * Math.sin(t))).toFixed(5)}`);
    }
    const shape = el("polygon", { points: poly.join(" "), class: "module", "data-module": i }, g);
    shape.addEventListener("pointerdown", (e) => startDrag(e, i, shape));
    el("text", { x: m.x, y: -m.y + d * 0.38, class: "label" }, g).textContent = m.id;
    if (headings && headings[i] !== undefined && headings[i] !== null) {
      const t = headings[i], len = d * 0.36;
      el("line", { x1: m.x - len * Math.cos(t), y1: -(m.y - len * Math.sin(t)), x2: m.x + len * Math.cos(t), y2: -(m.y + len * Math.sin(t)),
        class: fresh ? "arrow" : "arrow stale" }, g);
    }
  });
  if (fresh) {
    const [ox, oy] = res.value.formation.origin;
    const s = d * 0.15;
    el("path", { d: `M${ox - s},${-oy} L${ox + s},${-oy} M${ox},${-oy - s} L${ox},${-oy + s}`, class: "origin" }, g);
  }
  $("name").textContent = state.preset ? `(${state.preset})` : state.source !== "editor" ? `(${state.source})` : "";
}

// Drag a module to another site; a press without moving removes it.
function startDrag(event, index, shape) {
  event.preventDefault();
  const svg = $("editor");
  const start = [event.clientX, event.clientY];
  let moved = false;
  shape.setPointerCapture(event.pointerId);
  shape.classList.add("dragging");
  const toModel = (e) => {
    const p = svg.createSVGPoint();
    p.x = e.clientX; p.y = e.clientY;
    const q = p.matrixTransform(svg.getScreenCTM().inverse());
    return [q.x, -q.y];
  };
  shape.onpointermove = (e) => {
    if (Math.hypot(e.clientX - start[0], e.clientY - start[1]) > 6) moved = true;
  };
  shape.onpointerup = (e) => {
    shape.onpointermove = shape.onpointerup = null;
    shape.classList.remove("dragging");
    if (!moved) { removeAt(index); return; }
    const [x, y] = toModel(e);
    const others = state.modules.filter((_, k) => k !== index);
    const d = state.module_diameter;
    const sites = L.candidateSites(state.lattice, others, d);
    let best = null;
    for (const p of sites) {
      const dist = Math.hypot(p[0] - x, p[1] - y);
      if (!best || dist < best.dist) best = { p, dist };
    }
    if (best && best.dist < d) moveTo(index, best.p);
    else drawEditor();
  };
}

// ---- the live optimum -------------------------------------------------------------------------

let inflight = false;
let queued = false;

function changed() {
  state.generation++;
  writeUrl();
  drawEditor();
  requestOptimum();
}

async function requestOptimum() {
  if (inflight) { queued = true; return; }
  if (state.text === null && state.modules.length === 0) {
    setStatus($("status"), "click a lattice site to add the first module (3 or more make a formation)");
    window.omniform.settled = state.generation;
    return;
  }
  inflight = true;
  const generation = state.generation;
  const { text, source } = current();
  const t0 = performance.now();
  try {
    const { value, ms } = await live.call("optimize", [text, source, JSON.stringify(LIVE_OPTIONS)]);
    if (generation === state.generation) {
      state.result = { value, ms, text, source, generation };
      window.omniform.timings.lastEditToOptimumMs = performance.now() - t0;
      showResult();
      setStatus($("status"), `valid: ${value.formation.n} modules, ${value.formation.docks.length} docks`, "ok");
      drawDirections();
    }
  } catch (e) {
    if (generation === state.generation) {
      setStatus($("status"), e.message, "error");
      drawEditor();
    }
  } finally {
    inflight = false;
    if (queued) { queued = false; requestOptimum(); }
    else window.omniform.settled = state.generation;
  }
}

// A gap of at most this many units in the last place of f is rounding, shown as 0.
const GAP_ROUNDING_ULPS = 8;

function showResult() {
  const r = state.result.value;
  const set = (id, v, digits = 6) => { $(id).textContent = v.toFixed(digits); $(id).dataset.value = String(v); };
  set("f", r.objective);
  set("cond", r.cond);
  set("sigma2", r.sigma_max_squared, 4);
  set("lb", r.lower_bound);
  // f and the bound are each known to a few units in the last place of f: a gap inside that
  // (the hexagon cage's 3 ulp) is shown as 0, its exact value in the tooltip and data-value.
  const atRounding = Math.abs(r.gap) <= GAP_ROUNDING_ULPS * Number.EPSILON * Math.abs(r.objective);
  $("gap").textContent = atRounding ? "0" : r.gap.toExponential(3);
  $("gap").title = `f − LB = ${r.gap}`;
  $("gap").dataset.value = String(r.gap);
  $("ms").textContent = `${state.result.ms.toFixed(1)} ms in the worker`;
  const degs = r.formation.modules.map((m) => `${m.id} ${(m.heading * 180 / Math.PI).toFixed(2)}°`);
  $("headings").textContent = `headings: ${degs.join(", ")}`;
  $("headings").dataset.value = JSON.stringify(r.headings);
  $("certificate").textContent = "";
  drawEditor();
}

async function drawDirections() {
  const r = state.result;
  try {
    const { value } = await live.call("directions", [r.value.result_file, r.source, 360]);
    const pts = value.direction.map((p, k) => [p * 180 / Math.PI, value.rate[k]]);
    const floor = r.value.formation.energy_floor;
    lineChart($("directions"), [
      { label: "Σω² per (m/s)² (translation)", points: pts },
      { label: "floor n/(2R²)", points: [[0, floor], [360, floor]], dashed: true },
    ], { xLabel: "direction (deg, structure frame)", yLabel: "rad²/s per (m/s)²" });
  } catch (e) {
    $("directions").replaceChildren();
  }
}

// ---- proof, downloads -------------------------------------------------------------------------

async function prove() {
  const { text, source } = current();
  $("prove").disabled = true;
  $("cancel").disabled = false;
  const bar = $("prove-progress");
  bar.hidden = false;
  bar.value = 0;
  $("certificate").textContent = "proving…";
  const options = { energy_check: "none", certify: { tolerance: 1e-9, node_limit: 200000 } };
  try {
    const { value } = await jobs.call("prove", [text, source, options], (p) => {
      bar.value = Math.log10(p.nodes) / Math.log10(p.limit);
      $("certificate").textContent = `searching: ${p.nodes} boxes, bound ${p.certificate.lower_bound.toFixed(6)}, gap ${p.certificate.gap.toExponential(2)}…`;
    });
    const c = value.certificate;
    bar.value = 1;
    $("certificate").textContent = `certificate ${c.status}: lower bound ${c.lower_bound.toFixed(9)}, gap ${c.gap.toExponential(3)}, ${c.nodes} boxes`;
    $("certificate").dataset.status = c.status;
  } catch (e) {
    $("certificate").textContent = e.message === "cancelled" ? "proof cancelled" : e.message;
  } finally {
    $("prove").disabled = false;
    $("cancel").disabled = true;
  }
}

function cancelJobs() {
  jobs.restart();
}

function download(name, text, type = "application/json") {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// The result file with the CLI's defaults (the same file `omniform optimize --out` writes).
async function fullResult() {
  const { text, source } = current();
  const { value } = await jobs.call("optimize", [text, source, "{}"]);
  return value;
}

async function downloadResult(ros) {
  try {
    const r = await fullResult();
    const stem = r.formation.name;
    if (ros) download(`${stem}.ros.yaml`, r.ros_params, "text/yaml");
    else download(`${stem}.result.json`, r.result_file);
  } catch (e) {
    setStatus($("status"), e.message, "error");
  }
}

// The result file exported as `omniform export RESULT --format FORMAT` writes it: velocity
// actuators, the default physics settings with the simulation panel's μ (0.8 is the default).
async function downloadExport(format) {
  try {
    const r = await fullResult();
    const options = { format, physics: { wheel_friction: Number($("mu").value) } };
    const { value } = await jobs.call("export_model", [r.result_file, r.formation.name + ".result.json", JSON.stringify(options)]);
    download(value.file_name, value.text, "application/xml");
  } catch (e) {
    setStatus($("status"), e.message, "error");
  }
}

function saveFormation() {
  const { text } = current();
  download(`${state.name || "formation"}.json`, text);
}

// ---- URL state --------------------------------------------------------------------------------

function writeUrl() {
  const url = new URL(location.href);
  url.search = "";
  url.hash = "";
  if (state.preset) url.searchParams.set("preset", state.preset);
  else if (state.modules.length) url.hash = `f=${L.encode(current().text)}`;
  history.replaceState(null, "", url);
}

async function readUrl() {
  const params = new URLSearchParams(location.search);
  const hash = new URLSearchParams(location.hash.slice(1));
  if (hash.get("f")) {
    try { await loadText(L.decode(hash.get("f")), "link"); } catch (e) { setStatus($("status"), `link: ${e.message}`, "error"); }
  } else if (params.get("preset")) {
    await loadPreset(params.get("preset"));
  } else {
    changed();
  }
}

async function loadPreset(name) {
  const response = await fetch(`formations/${encodeURIComponent(name)}.json`);
  if (!response.ok) { setStatus($("status"), `preset "${name}": no such shipped formation`, "error"); changed(); return; }
  await loadText(await response.text(), `${name}.json`, name);
  $("preset").value = name;
}

async function fillPresets() {
  const names = await (await fetch("formations/index.json")).json();
  for (const n of names) {
    const o = document.createElement("option");
    o.value = o.textContent = n;
    $("preset").appendChild(o);
  }
}

// ---- simulation and comparison ----------------------------------------------------------------

function simOptions() {
  const params = $("traj-params").value.trim();
  const options = { trajectory: $("trajectory").value + (params ? `:${params}` : ""), model: $("model").value };
  const duration = $("duration").value;
  if (duration !== "") options.duration = Number(duration);
  if (options.model === "dynamic") options.physics = { wheel_friction: Number($("mu").value) };
  return options;
}

let animation = null;

async function simulate() {
  if (!state.result) return;
  const r = state.result;
  const options = simOptions();
  setStatus($("sim-status"), "simulating…");
  try {
    const { value, ms } = await jobs.call("simulate", [r.value.result_file, r.source, JSON.stringify(options)]);
    const rms = value.report.rms_error;
    const status = $("sim-status");
    setStatus(status, `${value.summary.trim()} (${ms.toFixed(0)} ms)`, "ok");
    status.dataset.rms = JSON.stringify(rms);
    status.dataset.report = JSON.stringify(value.report);
    const tr = value.trace;
    lineChart($("error-chart"), [
      { label: "e_x (mm)", points: tr.t.map((t, k) => [t, tr.e_x[k] * 1e3]) },
      { label: "e_y (mm)", points: tr.t.map((t, k) => [t, tr.e_y[k] * 1e3]) },
      { label: "e_ψ (mrad)", points: tr.t.map((t, k) => [t, tr.e_psi[k] * 1e3]) },
    ], { xLabel: "t (s)", yLabel: "tracking error" });
    lineChart($("energy-chart"), [
      { label: "Σ Σω² Δt (rad²/s)", points: tr.t.map((t, k) => [t, tr.energy[k]]) },
    ], { xLabel: "t (s)", yLabel: "cumulative energy", yMin: 0 });
    animate(value);
  } catch (e) {
    setStatus($("sim-status"), e.message === "cancelled" ? "cancelled" : e.message, "error");
  }
}

// Plays the run: reference and actual path, the structure at its pose with wheel arrows (length ∝ ω).
function animate(sim) {
  if (animation) cancelAnimationFrame(animation);
  const canvas = $("animation");
  const ctx = canvas.getContext("2d");
  const tr = sim.trace;
  const n = sim.headings.length;
  const d = sim.module_diameter;
  const reach = Math.max(...sim.module_positions.map((p) => Math.hypot(p[0], p[1]))) + d;
  const xs = [...tr.x_ref, ...tr.x], ys = [...tr.y_ref, ...tr.y];
  const [x0, x1] = [Math.min(...xs) - reach, Math.max(...xs) + reach];
  const [y0, y1] = [Math.min(...ys) - reach, Math.max(...ys) + reach];
  const scale = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
  const X = (x) => (x - x0) * scale + (canvas.width - (x1 - x0) * scale) / 2;
  const Y = (y) => canvas.height - ((y - y0) * scale + (canvas.height - (y1 - y0) * scale) / 2);
  const wmax = Math.max(1e-9, ...Array.from({ length: n }, (_, i) => Math.max(...tr[`w${i}`].map(Math.abs))));
  const path = (xv, yv, colour, dash) => {
    ctx.beginPath();
    ctx.setLineDash(dash);
    ctx.strokeStyle = colour;
    xv.forEach((x, k) => (k ? ctx.lineTo(X(x), Y(yv[k])) : ctx.moveTo(X(x), Y(yv[k]))));
    ctx.stroke();
    ctx.setLineDash([]);
  };
  const frames = tr.t.length;
  const seconds = Math.min(12, Math.max(4, tr.t[frames - 1] / 5));
  const begin = performance.now();
  let shown = 0;
  const frame = (now) => {
    const k = Math.max(0, Math.min(frames - 1, Math.floor(((now - begin) / 1000 / seconds) * frames)));
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    path(tr.x_ref, tr.y_ref, "#8a97aa", [5, 4]);
    path(tr.x.slice(0, k + 1), tr.y.slice(0, k + 1), COLOURS[1], []);
    const [px, py, psi] = [tr.x[k], tr.y[k], tr.psi[k]];
    const c = Math.cos(psi), s = Math.sin(psi);
    sim.module_positions.forEach(([rx, ry], i) => {
      const mx = px + c * rx - s * ry, my = py + s * rx + c * ry;
      ctx.beginPath();
      ctx.arc(X(mx), Y(my), (d / 2) * scale, 0, 2 * Math.PI);
      ctx.fillStyle = "#e8eef7";
      ctx.fill();
      ctx.strokeStyle = "#44546a";
      ctx.stroke();
      const t = sim.headings[i] + psi;
      const w = tr[`w${i}`][k] / wmax;
      const len = 0.45 * d * scale * w;
      ctx.beginPath();
      ctx.strokeStyle = COLOURS[0];
      ctx.lineWidth = 2;
      ctx.moveTo(X(mx), Y(my));
      ctx.lineTo(X(mx) + len * Math.cos(t), Y(my) - len * Math.sin(t));
      ctx.stroke();
      ctx.lineWidth = 1;
    });
    ctx.fillStyle = "#1d2430";
    ctx.fillText(`t = ${tr.t[k].toFixed(2)} s`, 8, 14);
    shown++;
    canvas.dataset.frames = String(shown);
    canvas.dataset.t = String(tr.t[k]);
    if (k < frames - 1) animation = requestAnimationFrame(frame);
    else animation = null;
  };
  animation = requestAnimationFrame(frame);
}

async function compareHeadings() {
  const { text, source } = current();
  const options = simOptions();
  setStatus($("sim-status"), "comparing heading configurations…");
  try {
    const { value } = await jobs.call("compare", [text, source, JSON.stringify(options)]);
    const rep = value.report;
    const table = $("compare-table");
    table.replaceChildren();
    const head = table.insertRow();
    for (const h of ["configuration", "cond", "σmax²", "energy (rad²/s)", "RMS xy (mm)", "worst-case translation"]) {
      const th = document.createElement("th");
      th.textContent = h;
      head.appendChild(th);
    }
    for (const c of rep.configurations) {
      const row = table.insertRow();
      const rms = Math.hypot(c.rms_error.x, c.rms_error.y) * 1e3;
      for (const v of [c.configuration, c.cond.toFixed(4), c.sigma_max_squared.toFixed(2), c.energy.toFixed(3), rms.toFixed(3),
        c.worst_case_translation_energy.toFixed(2)]) row.insertCell().textContent = v;
    }
    $("compare-verdict").textContent = rep.verdict;
    setStatus($("sim-status"), `compared ${rep.configurations.length} configurations on ${rep.trajectory}`, "ok");
  } catch (e) {
    setStatus($("sim-status"), e.message, "error");
  }
}

// ---- wiring -----------------------------------------------------------------------------------

async function openFile(file) {
  if (!file) return;
  await loadText(await file.text(), file.name);
}

function wire() {
  document.querySelectorAll("input[name=lattice]").forEach((r) =>
    r.addEventListener("change", () => { state.lattice = r.value; drawEditor(); }));
  $("undo").onclick = undo;
  $("clear").onclick = () => edit(() => { state.modules = []; });
  document.addEventListener("keydown", (e) => { if ((e.ctrlKey || e.metaKey) && e.key === "z") { e.preventDefault(); undo(); } });
  $("open").onchange = (e) => openFile(e.target.files[0]).then(() => { e.target.value = ""; });
  $("preset").onchange = (e) => e.target.value && loadPreset(e.target.value);
  $("save").onclick = saveFormation;
  $("download").onclick = () => downloadResult(false);
  $("download-ros").onclick = () => downloadResult(true);
  $("download-mjcf").onclick = () => downloadExport("mjcf");
  $("download-urdf").onclick = () => downloadExport("urdf");
  $("share").onclick = () => navigator.clipboard?.writeText(location.href).catch(() => {});
  $("prove").onclick = prove;
  $("cancel").onclick = cancelJobs;
  $("simulate").onclick = simulate;
  $("compare").onclick = compareHeadings;
  $("sweep-open").onchange = (e) => openSweep(e.target.files[0], live);
  document.body.addEventListener("dragover", (e) => { e.preventDefault(); document.body.classList.add("dragover"); });
  document.body.addEventListener("dragleave", () => document.body.classList.remove("dragover"));
  document.body.addEventListener("drop", (e) => {
    e.preventDefault();
    document.body.classList.remove("dragover");
    const file = e.dataTransfer.files[0];
    if (!file) return;
    if (/\.(csv|jsonl)$/i.test(file.name)) openSweep(file, live);
    else openFile(file);
  });
}

async function main() {
  wire();
  await Promise.all([live.call("ping"), fillPresets()]);
  window.omniform.ready = true;
  window.omniform.timings.readyMs = performance.now();
  await readUrl();
}

main().catch((e) => setStatus($("status"), e.message, "error"));
