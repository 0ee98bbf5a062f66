// The policy's Web Worker: runs the wasm engine (the module the page compiled, posted as the first
// message) and answers the page's calls one at a time, so the page never freezes during inference.
// Messages: {module} first, then {id, op, args} in, {id, ok, result | error, fatal} out. A trap in
// the engine (a Rust panic) is fatal: the page then starts a new worker.
import init, * as engine from './pkg/sgrv2_web.js';

const OPS = new Set([
  'initBackend', 'setBackend', 'loadModel', 'loadEpisodeZip', 'predictKeyframe', 'importFiles',
  'predictScan', 'simReset', 'simStep', 'evalOffline', 'evalClosedLoop',
]);

let ready = null;
let queue = Promise.resolve();

self.onmessage = (event) => {
  if (event.data.module) {
    ready = init({ module_or_path: event.data.module }).then(() => engine.installPanicHook());
    return;
  }
  const { id, op, args } = event.data;
  queue = queue.then(async () => {
    try {
      if (!ready) throw new Error('the engine was given no wasm module');
      await ready;
      if (!OPS.has(op)) throw new Error(`the engine has no operation ${op}`);
      const result = await engine[op](...args);
      self.postMessage({ id, ok: true, result });
    } catch (error) {
      const fatal = error instanceof WebAssembly.RuntimeError;
      self.postMessage({ id, ok: false, fatal, error: String(error?.message ?? error) });
    }
  });
};
