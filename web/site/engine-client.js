// The page's side of the policy worker: every engine operation as a promise. The worker gets the wasm
// module the page already compiled (one download, one compile). A worker that dies, or whose engine
// traps (a Rust panic), rejects what was pending and calls `onfail`, so the page can start another.
export class EngineClient {
  constructor(module) {
    this.worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
    this.worker.postMessage({ module });
    this.pending = new Map();
    this.next = 1;
    this.answered = false;
    this.worker.onmessage = ({ data }) => {
      this.answered = true;
      const call = this.pending.get(data.id);
      if (!call) return;
      this.pending.delete(data.id);
      if (data.ok) call.resolve(data.result);
      else if (data.fatal) this.fail(`the policy engine crashed: ${data.error} (see the console)`);
      else call.reject(new Error(data.error));
    };
    this.worker.onerror = (event) => this.fail(`the policy worker failed: ${event.message || 'could not start (see the console)'}`);
  }

  fail(message) {
    if (this.failed) return;
    this.failed = new Error(message);
    for (const call of this.pending.values()) call.reject(this.failed);
    this.pending.clear();
    this.worker.terminate();
    this.onfail?.(this.failed);
  }

  call(op, ...args) {
    if (this.failed) return Promise.reject(this.failed);
    const id = this.next++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage({ id, op, args });
    });
  }
}
