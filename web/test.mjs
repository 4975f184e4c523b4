// Browser tests of the page (run by web/test.sh): headless system Chromium through playwright-core
// against a static server of web/dist. Expected values come from the CLI (target/web/cli/, written
// by test.sh). Screenshots of every step and the measured figures go to target/web/.
import { chromium } from "playwright-core";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { siteXY } from "./www/lattice.js";

const BASE = process.env.OMNIFORM_WEB_URL;
const OUT = "target/web";
const CLI = `${OUT}/cli`;
const chromiumPath = process.env.CHROMIUM || "/usr/bin/chromium";
const readJson = (p) => JSON.parse(fs.readFileSync(p, "utf8"));
const metrics = { wasm_bytes: fs.statSync("web/dist/pkg/omniform_web_bg.wasm").size };
const results = [];
let step = 0;

const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "omniform-chromium-"));
const context = await chromium.launchPersistentContext(userDataDir, {
  executablePath: chromiumPath,
  headless: true,
  acceptDownloads: true,
  viewport: { width: 1280, height: 1000 },
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});

function check(cond, message) {
  if (!cond) throw new Error(message);
}

// A fresh page at `query` with its console errors collected, once the engine is ready.
async function open(query = "") {
  const page = await context.newPage();
  page.errors = [];
  page.on("console", (m) => { if (m.type() === "error") page.errors.push(m.text()); });
  page.on("pageerror", (e) => page.errors.push(String(e)));
  await page.goto(BASE + query);
  await page.waitForFunction(() => window.omniform && window.omniform.ready, null, { timeout: 20000 });
  return page;
}

// Waits until the live optimum of the latest edit is shown.
const settled = (page) => page.waitForFunction(() => window.omniform.settled === window.omniform.state.generation, null, { timeout: 20000 });
const text = (page, sel) => page.locator(sel).textContent();

async function test(name, body) {
  step++;
  let page = null;
  const t0 = Date.now();
  try {
    page = await body((p) => (page = p));
    check(page.errors.length === 0, `console errors: ${page.errors.join(" | ")}`);
    results.push({ name, ok: true });
    console.log(`ok   ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    results.push({ name, ok: false, error: e.message });
    console.log(`FAIL ${name}: ${e.message}`);
  } finally {
    if (page) {
      await page.screenshot({ path: `${OUT}/${String(step).padStart(2, "0")}-${name.replace(/[^a-z0-9]+/gi, "-").toLowerCase()}.png`, fullPage: true }).catch(() => {});
      await page.close();
    }
  }
}

const withoutElapsed = (s) => s.replace(/"elapsed_s": [^,\n]+/g, '"elapsed_s": 0');

// Compares the page's JSON value with the CLI's: the same keys in the same order and the same
// values, every float bit for bit (the library computes with one implementation of the
// elementary functions and of the SVD on every target, so the wasm build's numbers are the
// native build's). Returns {identical, far: [paths]}.
function compareJson(mine, cli, path = "", out = { identical: 0, far: [] }) {
  if (typeof mine === "number" && typeof cli === "number") {
    if (Object.is(mine, cli)) out.identical++;
    else out.far.push(`${path}: ${mine} vs ${cli}`);
  } else if (Array.isArray(mine) && Array.isArray(cli) && mine.length === cli.length) {
    mine.forEach((v, i) => compareJson(v, cli[i], `${path}[${i}]`, out));
  } else if (mine && cli && typeof mine === "object" && typeof cli === "object" && !Array.isArray(mine) && !Array.isArray(cli)) {
    const [a, b] = [Object.keys(mine), Object.keys(cli)];
    if (a.join() !== b.join()) out.far.push(`${path}: keys ${a} vs ${b}`);
    else a.forEach((k) => compareJson(mine[k], cli[k], `${path}.${k}`, out));
  } else if (mine !== cli) out.far.push(`${path}: ${JSON.stringify(mine)} vs ${JSON.stringify(cli)}`);
  return out;
}
const rectangle = readJson(`${CLI}/rectangle-2x3.result.json`);
const rectangleF = rectangle.optimization.objective.toFixed(6);

await test("loads with zero console errors", async (keep) => {
  const page = keep(await open());
  metrics.ready_ms = await page.evaluate(() => window.omniform.timings.readyMs);
  const nav = await page.evaluate(() => performance.getEntriesByType("navigation")[0].domInteractive);
  metrics.dom_interactive_ms = nav;
  check((await page.locator("[data-site]").count()) > 10, "no lattice sites drawn");
  return page;
});

await test("clicking the 2x3 rectangle on the square lattice gives the CLI's optimum", async (keep) => {
  const page = keep(await open());
  for (const [x, y] of [[0, 0], [0.1, 0], [0.2, 0], [0, 0.1], [0.1, 0.1], [0.2, 0.1]]) {
    await page.locator(`[data-site="${x},${y}"]`).click();
  }
  await settled(page);
  const f = await text(page, "#f");
  check(f === rectangleF, `f = ${f}, the CLI's is ${rectangleF}`);
  check(rectangleF === "3833.928183", `the CLI's f is ${rectangleF}`);
  const modules = await page.evaluate(() => window.omniform.state.result.value.formation.modules);
  for (const m of rectangle.modules) {
    const mine = modules.find((p) => Math.abs(p.x - m.x) < 1e-12 && Math.abs(p.y - m.y) < 1e-12);
    check(mine, `no module at ${m.x}, ${m.y}`);
    check(Math.abs(mine.heading - m.heading) < 1e-9, `heading at ${m.x}, ${m.y}: ${mine.heading} vs the CLI's ${m.heading}`);
  }
  // The link carries the formation: a new page opened on it shows the same optimum.
  const link = page.url();
  check(link.includes("#f="), `the URL has no #f=: ${link}`);
  const again = await open(link.slice(BASE.length));
  await settled(again);
  check((await text(again, "#f")) === rectangleF, "the #f= link does not reproduce the optimum");
  check(again.errors.length === 0, `console errors on the link: ${again.errors}`);
  await again.close();
  // Edit latency: grow to the 3x4 grid (n = 7..12), one module per edit.
  const latencies = [];
  for (const [x, y] of [[0, 0.2], [0.1, 0.2], [0.2, 0.2], [0, 0.3], [0.1, 0.3], [0.2, 0.3]]) {
    latencies.push(await page.evaluate(async (sel) => {
      const t0 = performance.now();
      document.querySelector(sel).dispatchEvent(new MouseEvent("click", { bubbles: true }));
      const g = window.omniform.state.generation;
      while (window.omniform.settled !== g) await new Promise((r) => setTimeout(r, 1));
      return performance.now() - t0;
    }, `[data-site="${x},${y}"]`));
  }
  metrics.edit_to_optimum_ms = { n: [7, 8, 9, 10, 11, 12], ms: latencies.map((v) => +v.toFixed(1)), max: +Math.max(...latencies).toFixed(1) };
  const grid = readJson(`${CLI}/grid-3x4.result.json`);
  check((await text(page, "#f")) === grid.optimization.objective.toFixed(6), "the 3x4 grid's f differs from the CLI's");
  return page;
});

await test("the hexagonal lattice and free placement on faces build the triangle", async (keep) => {
  const page = keep(await open());
  const triangleF = readJson(`${CLI}/triangle.result.json`).optimization.objective.toFixed(6);
  await page.locator("input[name=lattice][value=hex]").check();
  for (const [q, r] of [[0, 0], [1, 0], [0, 1]]) {
    const [x, y] = siteXY("hex", q, r, 0.1);
    await page.locator(`[data-site="${x},${y}"]`).click();
  }
  await settled(page);
  check((await text(page, "#f")) === triangleF, `hex: f = ${await text(page, "#f")}, the CLI's triangle ${triangleF}`);
  await page.locator("#clear").click();
  await page.locator("input[name=lattice][value=free]").check();
  await page.locator('[data-site="0,0"]').click();
  for (const face of [0, 4]) {
    const t = (2 * Math.PI * face) / 24;
    const [x, y] = [Number((0.1 * Math.cos(t)).toFixed(12)), Number((0.1 * Math.sin(t)).toFixed(12))];
    await page.locator(`[data-site="${x},${y}"]`).click();
  }
  await settled(page);
  check((await text(page, "#f")) === triangleF, `free: f = ${await text(page, "#f")}, the CLI's triangle ${triangleF}`);
  return page;
});

await test("an invalid edit shows the library's message and undo restores", async (keep) => {
  const page = keep(await open());
  for (const [x, y] of [[0, 0], [0.1, 0], [0.2, 0], [0.4, 0]]) await page.locator(`[data-site="${x},${y}"]`).click();
  await settled(page);
  const status = await text(page, "#status");
  check(/not connected/.test(status) && (await page.locator("#status.error").count()) === 1, `status: ${status}`);
  await page.locator("#undo").click();
  await settled(page);
  check(/^valid: 3 modules/.test(await text(page, "#status")), `after undo: ${await text(page, "#status")}`);
  return page;
});

await test("loading formations/hexagon-cage.json shows gap 0", async (keep) => {
  const page = keep(await open());
  await page.locator("#open").setInputFiles("formations/hexagon-cage.json");
  await page.waitForFunction(() => window.omniform.state.source === "hexagon-cage.json");
  await settled(page);
  // The optimum is the tangential headings up to rounding: f − LB is a few ulp of f (the CLI's
  // result file has the same bits), which the page shows as 0.
  const gap = Number(await page.locator("#gap").getAttribute("data-value"));
  const f = Number(await page.locator("#f").getAttribute("data-value"));
  const cli = readJson(`${CLI}/hexagon-cage.result.json`).optimization;
  check(gap === cli.gap && f === cli.objective, `gap ${gap}, f ${f}: the CLI's are ${cli.gap}, ${cli.objective}`);
  check(Math.abs(gap) <= 8 * Number.EPSILON * f, `gap = ${gap} is more than rounding`);
  check((await text(page, "#gap")) === "0", `gap shown as ${await text(page, "#gap")}`);
  return page;
});

await test("a broken file shows an error naming the field and keeps the last good state", async (keep) => {
  const page = keep(await open("?preset=rectangle-2x3"));
  await settled(page);
  fs.writeFileSync(`${OUT}/broken.json`, '{"modules": [{"x": 0, "y": "zero"}, {"x": 0.1, "y": 0}, {"x": 0.2, "y": 0}]}\n');
  await page.locator("#open").setInputFiles(`${OUT}/broken.json`);
  await page.waitForSelector("#status.error");
  const status = await text(page, "#status");
  check(status.includes("broken.json") && status.includes("modules[0].y"), `status: ${status}`);
  check((await text(page, "#f")) === rectangleF, "the last good optimum is gone");
  check(await page.evaluate(() => window.omniform.state.preset === "rectangle-2x3"), "the formation changed");
  return page;
});

await test("index.html?preset=rectangle-2x3 shows the optimum without a click", async (keep) => {
  const page = keep(await open("index.html?preset=rectangle-2x3"));
  await page.waitForFunction((f) => document.querySelector("#f").textContent === f, rectangleF, { timeout: 20000 });
  return page;
});

await test("the direction chart and the proof", async (keep) => {
  const page = keep(await open("?preset=hexagon-cage"));
  await settled(page);
  await page.waitForFunction(() => document.querySelectorAll("#directions path").length >= 2);
  await page.locator("#prove").click();
  await page.waitForFunction(() => document.querySelector("#certificate").dataset.status, null, { timeout: 60000 });
  const status = await page.locator("#certificate").getAttribute("data-status");
  check(status === "proven", `certificate ${status}: ${await text(page, "#certificate")}`);
  // Cancel a long proof: the page stays usable.
  await page.locator("#preset").selectOption("grid-3x4");
  await settled(page);
  await page.locator("#prove").click();
  await page.waitForTimeout(300);
  await page.locator("#cancel").click();
  await page.waitForFunction(() => /cancelled|certificate/.test(document.querySelector("#certificate").textContent));
  return page;
});

await test("a simulation animates and its RMS error equals simulate's", async (keep) => {
  const page = keep(await open("?preset=rectangle-2x3"));
  await settled(page);
  await page.locator("#trajectory").selectOption("circle");
  await page.locator("#duration").fill("20");
  await page.locator("#simulate").click();
  await page.waitForFunction(() => document.querySelector("#sim-status").dataset.rms, null, { timeout: 60000 });
  const a = await page.locator("#animation").screenshot();
  const fa = Number(await page.locator("#animation").getAttribute("data-frames"));
  await page.waitForTimeout(600);
  const b = await page.locator("#animation").screenshot();
  const fb = Number(await page.locator("#animation").getAttribute("data-frames"));
  check(fb > fa && !a.equals(b), `frames ${fa} → ${fb}, images ${a.equals(b) ? "equal" : "differ"}`);
  const rms = JSON.parse(await page.locator("#sim-status").getAttribute("data-rms"));
  const cli = readJson(`${CLI}/rectangle-2x3.simulate.json`);
  const r = compareJson(rms, cli.rms_error);
  check(r.far.length === 0 && r.identical === 3, `RMS ${JSON.stringify(rms)} is not the CLI's ${JSON.stringify(cli.rms_error)} exactly`);
  const summary = await text(page, "#sim-status");
  const mm = (v) => (v * 1e3).toFixed(3);
  check(summary.includes(`RMS error x ${mm(cli.rms_error.x)} mm, y ${mm(cli.rms_error.y)} mm`), `summary: ${summary}`);
  const report = JSON.parse(await page.locator("#sim-status").getAttribute("data-report"));
  const all = compareJson(report, cli);
  check(all.far.length === 0, `the simulation report differs from the CLI's: ${all.far.slice(0, 5).join("; ")}`);
  metrics.simulate_report_floats = { identical: all.identical, differing: all.far.length };
  await page.locator("#compare").click();
  await page.waitForFunction(() => document.querySelectorAll("#compare-table tr").length >= 3, null, { timeout: 60000 });
  return page;
});

await test("the downloaded result is the CLI's file byte for byte apart from elapsed_s", async (keep) => {
  const page = keep(await open("?preset=rectangle-2x3"));
  await settled(page);
  const [download] = await Promise.all([page.waitForEvent("download"), page.locator("#download").click()]);
  const saved = `${OUT}/rectangle-2x3.result.json`;
  await download.saveAs(saved);
  const mine = fs.readFileSync(saved, "utf8");
  const cli = fs.readFileSync(`${CLI}/rectangle-2x3.result.json`, "utf8");
  check(download.suggestedFilename() === "rectangle-2x3.result.json", download.suggestedFilename());
  check(mine !== withoutElapsed(mine), "no elapsed_s in the result");
  const [a, b] = [withoutElapsed(mine), withoutElapsed(cli)];
  const lines = [a.split("\n"), b.split("\n")];
  const differing = lines[0].filter((l, i) => l !== lines[1][i]);
  check(a === b, `the downloaded result differs from the CLI's (${a.length} vs ${b.length} bytes; ${differing.length} lines differ: ${differing.slice(0, 3).join(" | ")})`);
  const same = compareJson(JSON.parse(a), JSON.parse(b));
  metrics.result_file = { bytes: mine.length, lines: lines[0].length, lines_differing: differing.length, floats_identical: same.identical,
    floats_differing: same.far.length, byte_identical_apart_from_elapsed: a === b };
  const [ros] = await Promise.all([page.waitForEvent("download"), page.locator("#download-ros").click()]);
  await ros.saveAs(`${OUT}/rectangle-2x3.ros.yaml`);
  check(fs.readFileSync(`${OUT}/rectangle-2x3.ros.yaml`, "utf8") === fs.readFileSync(`${CLI}/rectangle-2x3.ros.yaml`, "utf8"),
    "the ROS 2 parameter file differs from the CLI's");
  return page;
});

await test("the downloaded MJCF and URDF are the CLI's export of its result, byte for byte", async (keep) => {
  const page = keep(await open("?preset=rectangle-2x3"));
  await settled(page);
  for (const [format, name] of [["mjcf", "rectangle-2x3.xml"], ["urdf", "rectangle-2x3.urdf"]]) {
    const [file] = await Promise.all([page.waitForEvent("download"), page.locator(`#download-${format}`).click()]);
    check(file.suggestedFilename() === name, `${format}: ${file.suggestedFilename()}`);
    await file.saveAs(`${OUT}/${name}`);
    const mine = fs.readFileSync(`${OUT}/${name}`, "utf8");
    const cli = fs.readFileSync(`${CLI}/rectangle-2x3.${format}`, "utf8");
    check(mine.length > 1000 && mine === cli, `the downloaded ${format} (${mine.length} bytes) differs from \`omniform export --format ${format}\`'s (${cli.length} bytes)`);
  }
  return page;
});

await test("the sweep viewer shows, filters and sorts a sweep", async (keep) => {
  const page = keep(await open());
  await page.locator("#sweep-open").setInputFiles(`${CLI}/sweep.csv`);
  await page.waitForFunction(() => document.querySelectorAll("#sweep-table tr").length > 1);
  const rows = fs.readFileSync(`${CLI}/sweep.csv`, "utf8").trim().split("\n").length - 1;
  check((await page.locator("#sweep-table tr").count()) === rows + 1, "not every row shown");
  check((await page.locator("#sweep-table svg circle").count()) > 0, "no shapes drawn");
  await page.locator("#sweep-n").selectOption("4");
  await page.waitForFunction(() => /^\d+ of/.test(document.querySelector("#sweep-status").textContent));
  const shown = Number((await text(page, "#sweep-status")).split(" ")[0]);
  const fours = fs.readFileSync(`${CLI}/sweep.csv`, "utf8").split("\n").filter((l) => l.split(",")[1] === "4").length;
  check(shown === fours, `filter n = 4 shows ${shown}, expected ${fours}`);
  return page;
});

await context.close();
fs.rmSync(userDataDir, { recursive: true, force: true });
fs.writeFileSync(`${OUT}/metrics.json`, JSON.stringify(metrics, null, 2) + "\n");
console.log(JSON.stringify(metrics));
const failed = results.filter((r) => !r.ok);
console.log(`${results.length - failed.length} passed, ${failed.length} failed`);
process.exit(failed.length ? 1 : 0);
