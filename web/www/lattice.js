// Lattice geometry of the editor (metres), the formation file the editor writes, and the URL form.
export const FACES = 24;
const SQRT3 = Math.sqrt(3);

// A coordinate as a file would write it: rounded to 1e-12 m, so 3·0.1 is written 0.3.
export const tidy = (v) => { const r = Number(v.toFixed(12)); return Object.is(r, -0) ? 0 : r; };

// Center of site a, b: square (i, j)·d, or triangular axial (q, r): q·(d, 0) + r·(d/2, d√3/2).
export function siteXY(kind, a, b, d) {
  if (kind === "hex") return [tidy(d * (a + 0.5 * b)), tidy((d * b * SQRT3) / 2)];
  return [tidy(a * d), tidy(b * d)];
}

// The site indices nearest to (x, y).
export function nearestSite(kind, x, y, d) {
  if (kind === "hex") {
    const r = (2 * y) / (SQRT3 * d);
    const q = x / d - 0.5 * r;
    let best = null;
    for (const dq of [0, 1]) for (const dr of [0, 1]) {
      const a = Math.floor(q) + dq, b = Math.floor(r) + dr;
      const [sx, sy] = siteXY(kind, a, b, d);
      const dist = Math.hypot(sx - x, sy - y);
      if (!best || dist < best.dist) best = { a, b, dist };
    }
    return [best.a, best.b];
  }
  return [Math.round(x / d) + 0, Math.round(y / d) + 0]; // + 0: no -0
}

const same = (p, q, d) => Math.hypot(p[0] - q[0], p[1] - q[1]) < 1e-6 * d;

// Whether every module sits on a site of lattice `kind`.
export function fits(kind, modules, d) {
  return modules.every((m) => {
    const [a, b] = nearestSite(kind, m.x, m.y, d);
    return same(siteXY(kind, a, b, d), [m.x, m.y], d);
  });
}

// The sites to offer: lattice sites around the modules (two rings beyond their bounding box), or
// in free mode the 24 faces of every module that a new module would not overlap.
export function candidateSites(kind, modules, d) {
  const taken = (p) => modules.some((m) => Math.hypot(m.x - p[0], m.y - p[1]) < d * (1 - 0.01));
  const out = [];
  if (kind === "free") {
    for (const m of modules) {
      for (let k = 0; k < FACES; k++) {
        const t = (2 * Math.PI * k) / FACES;
        const p = [tidy(m.x + d * Math.cos(t)), tidy(m.y + d * Math.sin(t))];
        if (!taken(p) && !out.some((q) => same(q, p, d))) out.push(p);
      }
    }
    if (modules.length === 0) out.push([0, 0]);
    return out;
  }
  let [a0, a1, b0, b1] = [-2, 4, -2, 3];
  for (const m of modules) {
    const [a, b] = nearestSite(kind, m.x, m.y, d);
    a0 = Math.min(a0, a - 2); a1 = Math.max(a1, a + 2);
    b0 = Math.min(b0, b - 2); b1 = Math.max(b1, b + 2);
  }
  const span = kind === "hex" ? Math.ceil((b1 - b0) / 2) + 1 : 0;
  for (let b = b0; b <= b1; b++) {
    for (let a = a0 - span; a <= a1 + span; a++) {
      const p = siteXY(kind, a, b, d);
      if (kind === "hex" && (p[0] < a0 * d - d || p[0] > a1 * d + d)) continue;
      if (!taken(p)) out.push(p);
    }
  }
  return out;
}

// The formation file (schema v1) of the editor's modules; docks are inferred from contact.
export function formationFile(state) {
  return {
    name: state.name || "formation",
    wheel_radius: state.wheel_radius,
    module_diameter: state.module_diameter,
    modules: state.modules.map((m, i) => ({ id: m.id ?? `m${i}`, x: m.x, y: m.y })),
  };
}

// base64url of UTF-8 text and back (the #f= fragment).
export function encode(text) {
  const bytes = new TextEncoder().encode(text);
  let s = "";
  for (const b of bytes) s += String.fromCharCode(b);
  return btoa(s).replaceAll("+", "-").replaceAll("/", "_").replace(/=+$/, "");
}

export function decode(text) {
  const s = atob(text.replaceAll("-", "+").replaceAll("_", "/"));
  return new TextDecoder().decode(Uint8Array.from(s, (c) => c.charCodeAt(0)));
}
