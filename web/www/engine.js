// A promise interface over one worker.js instance; `restart()` ends a running job (cancel).
export class Engine {
  constructor() {
    this.next = 1;
    this.pending = new Map();
    this.start();
  }

  start() {
    this.worker = new Worker(new URL("./worker.js", import.meta.url), { type: "module" });
    this.worker.onmessage = (event) => {
      const msg = event.data;
      const job = this.pending.get(msg.id);
      if (!job) return;
      if (msg.progress) { job.progress?.(msg.progress); return; }
      this.pending.delete(msg.id);
      if (msg.ok) job.resolve({ value: msg.value, ms: msg.ms });
      else job.reject(new Error(msg.error));
    };
    this.worker.onerror = (event) => {
      event.preventDefault();
      for (const job of this.pending.values()) job.reject(new Error(event.message || "worker failed"));
      this.pending.clear();
    };
  }

  // Calls the wasm function `fn` with `args`; resolves to {value, ms}.
  call(fn, args = [], progress = null) {
    const id = this.next++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject, progress });
      this.worker.postMessage({ id, fn, args });
    });
  }

  // Ends whatever runs (its promises reject with "cancelled") and starts a fresh instance.
  restart() {
    this.worker.terminate();
    for (const job of this.pending.values()) job.reject(new Error("cancelled"));
    this.pending.clear();
    this.start();
  }
}
