// The engine: one omniform wasm instance in a Web Worker, so the page never freezes.
// Messages in: {id, fn, args}; out: {id, ok, value | error, ms} and, for "prove", {id, progress}.
import init, * as omniform from "./pkg/omniform_web.js";

const ready = init();

// Certificate stages: node limits growing tenfold up to the requested one. The search is
// deterministic, so the stage that proves (or the last, at the full limit) is the CLI's result.
function prove(id, formation, source, options) {
  const limit = options.certify.node_limit;
  let stage = 1000;
  for (;;) {
    const nodes = Math.min(stage, limit);
    const opts = { ...options, certify: { ...options.certify, node_limit: nodes } };
    const out = JSON.parse(omniform.optimize(formation, source, JSON.stringify(opts)));
    const done = out.certificate.status === "proven" || nodes >= limit;
    if (done) return out;
    postMessage({ id, progress: { nodes, limit, certificate: out.certificate } });
    stage *= 10;
  }
}

onmessage = async (event) => {
  const { id, fn, args } = event.data;
  await ready;
  const t0 = performance.now();
  try {
    let value;
    if (fn === "ping") value = omniform.version();
    else if (fn === "prove") value = prove(id, ...args);
    else value = JSON.parse(omniform[fn](...args));
    postMessage({ id, ok: true, value, ms: performance.now() - t0 });
  } catch (e) {
    postMessage({ id, ok: false, error: String(e && e.message ? e.message : e), ms: performance.now() - t0 });
  }
};
