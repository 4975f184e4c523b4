// Small SVG line charts: series of (x, y) points on shared axes with a legend.
const NS = "http://www.w3.org/2000/svg";
export const COLOURS = ["#1f6feb", "#d1242f", "#1a7f37", "#9a6700", "#8250df", "#57606a"];

export function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

const fmt = (v) => (Math.abs(v) >= 1000 || (Math.abs(v) < 0.01 && v !== 0) ? v.toExponential(2) : +v.toPrecision(4));

// Draws `series` ([{label, points: [[x, y], …], dashed}]) into `svg` with axis labels.
export function lineChart(svg, series, { xLabel = "", yLabel = "", yMin = null } = {}) {
  svg.replaceChildren();
  const [, , W, H] = svg.getAttribute("viewBox").split(" ").map(Number);
  const pad = { l: 52, r: 10, t: 16, b: 26 };
  const pts = series.flatMap((s) => s.points);
  if (pts.length === 0) return;
  let [x0, x1] = [Math.min(...pts.map((p) => p[0])), Math.max(...pts.map((p) => p[0]))];
  let [y0, y1] = [Math.min(...pts.map((p) => p[1])), Math.max(...pts.map((p) => p[1]))];
  if (yMin !== null) y0 = Math.min(y0, yMin);
  if (x1 === x0) x1 = x0 + 1;
  if (y1 - y0 < 1e-12 * Math.max(1, Math.abs(y1))) { y0 -= 1; y1 += 1; }
  const X = (x) => pad.l + ((x - x0) / (x1 - x0)) * (W - pad.l - pad.r);
  const Y = (y) => H - pad.b - ((y - y0) / (y1 - y0)) * (H - pad.t - pad.b);
  el("line", { x1: pad.l, y1: H - pad.b, x2: W - pad.r, y2: H - pad.b, class: "chart-axis" }, svg);
  el("line", { x1: pad.l, y1: pad.t, x2: pad.l, y2: H - pad.b, class: "chart-axis" }, svg);
  for (const [v, y] of [[y0, Y(y0)], [y1, Y(y1)]]) {
    el("text", { x: pad.l - 4, y: y + 3, "text-anchor": "end", class: "chart-text" }, svg).textContent = fmt(v);
  }
  for (const [v, x] of [[x0, X(x0)], [x1, X(x1)]]) {
    el("text", { x, y: H - pad.b + 12, "text-anchor": "middle", class: "chart-text" }, svg).textContent = fmt(v);
  }
  el("text", { x: (pad.l + W - pad.r) / 2, y: H - 3, "text-anchor": "middle", class: "chart-text" }, svg).textContent = xLabel;
  el("text", { x: 4, y: 10, class: "chart-text" }, svg).textContent = yLabel;
  series.forEach((s, k) => {
    const colour = s.colour || COLOURS[k % COLOURS.length];
    const d = s.points.map((p, i) => `${i ? "L" : "M"}${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join("");
    el("path", { d, class: "chart-line", stroke: colour, "stroke-dasharray": s.dashed ? "4 3" : "none" }, svg);
    el("text", { x: W - pad.r - 4, y: pad.t + 10 + 11 * k, "text-anchor": "end", class: "chart-text", fill: colour }, svg).textContent = s.label;
  });
}
