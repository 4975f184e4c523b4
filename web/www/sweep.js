// The sweep viewer: a sweep's rows (CSV or JSON Lines as `omniform sweep` writes them) as a
// sortable table, filtered by n, each generated shape drawn small with its headings.
import { el } from "./charts.js";

const $ = (id) => document.getElementById(id);
const COLUMNS = ["name", "n", "objective", "cond", "sigma_max", "gap", "rank", "status"];
const MAX_ROWS = 300;
let rows = [];
let sortKey = "objective";
let ascending = true;
let centers = {};

// RFC 4180 records of `text` (quoted fields may hold commas, quotes and newlines).
export function parseCsv(text) {
  const records = [];
  let field = "", record = [], quoted = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (quoted) {
      if (c === '"' && text[i + 1] === '"') { field += '"'; i++; }
      else if (c === '"') quoted = false;
      else field += c;
    } else if (c === '"') quoted = true;
    else if (c === ",") { record.push(field); field = ""; }
    else if (c === "\n" || c === "\r") {
      if (c === "\r" && text[i + 1] === "\n") i++;
      record.push(field); records.push(record); record = []; field = "";
    } else field += c;
  }
  if (field !== "" || record.length) { record.push(field); records.push(record); }
  return records.filter((r) => r.length > 1 || r[0] !== "");
}

// Rows of a sweep file: objects with numbers parsed and `headings` an array of radians.
export function parseSweep(text, name) {
  const out = [];
  if (/\.jsonl$/i.test(name) || text.trimStart().startsWith("{")) {
    text.split("\n").forEach((line, k) => {
      if (!line.trim()) return;
      try { out.push(JSON.parse(line)); } catch (e) { throw new Error(`${name}: line ${k + 1}: malformed JSON (${e.message})`); }
    });
  } else {
    const records = parseCsv(text);
    const header = records.shift() || [];
    if (!header.includes("name") || !header.includes("objective")) throw new Error(`${name}: not a sweep CSV (no name/objective header)`);
    for (const r of records) {
      if (r.join(",") === header.join(",")) continue;
      const row = {};
      header.forEach((h, i) => { row[h] = r[i]; });
      out.push(row);
    }
  }
  return out.map((r) => {
    const row = { ...r };
    for (const k of ["n", "objective", "cond", "sigma_max", "sigma_min", "lower_bound", "gap", "rank", "evaluations", "elapsed_s", "certified_lower_bound"]) {
      if (row[k] !== undefined && row[k] !== "") row[k] = Number(row[k]);
    }
    if (typeof row.headings === "string") row.headings = row.headings.trim().split(/\s+/).map(Number);
    if (row.certificate && typeof row.certificate === "object") row.status = row.certificate.status ?? row.status;
    return row;
  });
}

function drawShape(svg, pts, headings) {
  const d = 0.1;
  const xs = pts.map((p) => p[0]), ys = pts.map((p) => -p[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs) - d, Math.max(...xs) + d, Math.min(...ys) - d, Math.max(...ys) + d];
  svg.setAttribute("viewBox", `${x0} ${y0} ${x1 - x0} ${y1 - y0}`);
  pts.forEach(([x, y], i) => {
    el("circle", { cx: x, cy: -y, r: d / 2, fill: "#e8eef7", stroke: "#44546a", "stroke-width": d / 30 }, svg);
    const t = headings?.[i];
    if (t === undefined) return;
    const len = d * 0.4;
    el("line", { x1: x - len * Math.cos(t), y1: -(y - len * Math.sin(t)), x2: x + len * Math.cos(t), y2: -(y + len * Math.sin(t)),
      stroke: "#1f6feb", "stroke-width": d / 12 }, svg);
  });
}

async function render(engine) {
  const table = $("sweep-table");
  table.replaceChildren();
  const n = $("sweep-n").value;
  const shown = rows.filter((r) => !n || String(r.n) === n)
    .sort((a, b) => {
      const [x, y] = [a[sortKey], b[sortKey]];
      const c = typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y));
      return ascending ? c : -c;
    });
  const visible = shown.slice(0, MAX_ROWS);
  const missing = visible.map((r) => r.name).filter((name) => !(name in centers));
  if (missing.length) {
    try { Object.assign(centers, (await engine.call("shapes", [JSON.stringify(missing)])).value); } catch (e) { /* drawn without shapes */ }
    for (const name of missing) if (!(name in centers)) centers[name] = null;
  }
  const head = table.insertRow();
  for (const c of ["shape", ...COLUMNS]) {
    const th = document.createElement("th");
    th.textContent = c + (c === sortKey ? (ascending ? " ▲" : " ▼") : "");
    if (c !== "shape") th.onclick = () => { ascending = c === sortKey ? !ascending : true; sortKey = c; render(engine); };
    head.appendChild(th);
  }
  for (const r of visible) {
    const row = table.insertRow();
    const cell = row.insertCell();
    if (centers[r.name]) drawShape(el("svg", { width: 64, height: 48 }, cell), centers[r.name], r.headings);
    for (const c of COLUMNS) {
      const v = r[c];
      row.insertCell().textContent = typeof v === "number" ? (Number.isInteger(v) ? v : v.toPrecision(10)) : v ?? "";
    }
  }
  $("sweep-status").textContent = `${shown.length} of ${rows.length} rows` + (shown.length > MAX_ROWS ? ` (first ${MAX_ROWS} shown)` : "");
}

// Opens a sweep file and shows it; errors leave the last table in place.
export async function openSweep(file, engine) {
  if (!file) return;
  try {
    const parsed = parseSweep(await file.text(), file.name);
    rows = parsed;
    centers = {};
    const ns = [...new Set(rows.map((r) => r.n))].sort((a, b) => a - b);
    const select = $("sweep-n");
    select.replaceChildren();
    for (const v of ["", ...ns]) {
      const o = document.createElement("option");
      o.value = String(v);
      o.textContent = v === "" ? "all" : String(v);
      select.appendChild(o);
    }
    select.onchange = () => render(engine);
    await render(engine);
  } catch (e) {
    $("sweep-status").textContent = e.message;
    $("sweep-status").className = "status error";
  }
}
