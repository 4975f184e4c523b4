// Unit tests of the page's pure functions (node --test web/tests): lattice geometry, the link
// encoding and the sweep file parser.
import test from "node:test";
import assert from "node:assert/strict";
import * as L from "../www/lattice.js";
import { parseCsv, parseSweep } from "../www/sweep.js";

const d = 0.1;

test("sites are written as a file would write them", () => {
  assert.deepEqual(L.siteXY("square", 3, -2, d), [0.3, -0.2]);
  assert.deepEqual(L.siteXY("square", 0, 0, d), [0, 0]);
  const [x, y] = L.siteXY("hex", 1, 1, d);
  assert.equal(x, 0.15);
  assert.ok(Math.abs(y - (d * Math.sqrt(3)) / 2) < 1e-12);
});

test("the nearest site round-trips every site", () => {
  for (const kind of ["square", "hex"]) {
    for (let a = -3; a <= 3; a++) for (let b = -3; b <= 3; b++) {
      const [x, y] = L.siteXY(kind, a, b, d);
      assert.deepEqual(L.nearestSite(kind, x + 0.01 * d, y - 0.01 * d, d), [a, b], `${kind} ${a},${b}`);
    }
  }
});

test("lattice detection and candidate sites", () => {
  const square = [{ x: 0, y: 0 }, { x: 0.1, y: 0 }, { x: 0.1, y: 0.1 }];
  const hex = [{ x: 0, y: 0 }, { x: 0.1, y: 0 }, { x: 0.05, y: (0.1 * Math.sqrt(3)) / 2 }];
  assert.ok(L.fits("square", square, d) && !L.fits("hex", square, d));
  assert.ok(L.fits("hex", hex, d) && !L.fits("square", hex, d));
  const sites = L.candidateSites("square", square, d);
  assert.ok(!sites.some(([x, y]) => square.some((m) => Math.hypot(m.x - x, m.y - y) < d / 2)), "a site on a module");
  assert.ok(sites.some(([x, y]) => x === 0.2 && y === 0), "no site next to the modules");
  const free = L.candidateSites("free", [{ x: 0, y: 0 }], d);
  assert.equal(free.length, 24);
  for (const [x, y] of free) assert.ok(Math.abs(Math.hypot(x, y) - d) < 1e-9);
});

test("links encode any formation text and decode it back", () => {
  const text = JSON.stringify({ name: "ψ-cage", modules: [{ x: 0.1, y: -0.2 }] });
  const code = L.encode(text);
  assert.match(code, /^[A-Za-z0-9_-]+$/);
  assert.equal(L.decode(code), text);
});

test("the editor's file has ids, metres and no docks", () => {
  const f = L.formationFile({ name: "", wheel_radius: 0.028, module_diameter: 0.1, modules: [{ x: 0, y: 0 }, { id: "b", x: 0.1, y: 0 }] });
  assert.deepEqual(f, { name: "formation", wheel_radius: 0.028, module_diameter: 0.1, modules: [{ id: "m0", x: 0, y: 0 }, { id: "b", x: 0.1, y: 0 }] });
});

test("sweep files parse as CSV (quoted fields) and JSON Lines", () => {
  assert.deepEqual(parseCsv('a,b\r\n"x, ""y""",2\n'), [["a", "b"], ['x, "y"', "2"]]);
  const csv = "name,n,objective,cond,sigma_max,sigma_min,lower_bound,gap,rank,headings,evaluations,elapsed_s\n" +
    "ring-3,3,1.5,1,1,1,1.5,0,3,0.5 1.5 2.5,10,0.01\n";
  const [row] = parseSweep(csv, "s.csv");
  assert.equal(row.n, 3);
  assert.deepEqual(row.headings, [0.5, 1.5, 2.5]);
  const [j] = parseSweep('{"name": "ring-3", "n": 3, "objective": 1.5, "headings": [0.5]}\n', "s.jsonl");
  assert.deepEqual(j.headings, [0.5]);
  assert.throws(() => parseSweep("x,y\n1,2\n", "bad.csv"), /bad.csv: not a sweep CSV/);
  assert.throws(() => parseSweep("{oops\n", "bad.jsonl"), /bad.jsonl: line 1/);
});
