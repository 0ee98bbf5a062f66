// The policy's Web Worker: runs the wasm engine (the module the page compiled, posted as the first
// message) and answers the page's requests one at a time, so the page never freezes during inference.
// Messages: {module} first, then {id, request} in, {id, ok, result | error, fatal} out. Every request
// goes as it is to the engine's one entry point, `dispatch` (web/src/protocol.rs, whose `Request`
// enum lists the operations). A trap in the engine (a Rust panic) is fatal: the page then starts a
// new worker.
import init, { dispatch, installPanicHook } from './pkg/sgrv2_web.js';

let ready = null;
let queue = Promise.resolve();

self.onmessage = (event) => {
  if (event.data.module) {
    ready = init({ module_or_path: event.data.module }).then(() => installPanicHook());
    return;
  }
  const { id, request } = event.data;
  queue = queue.then(async () => {
    try {
      if (!ready) throw new Error('the engine was given no wasm module');
      await ready;
      const result = await dispatch(request);
      self.postMessage({ id, ok: true, result });
    } catch (error) {
      const fatal = error instanceof WebAssembly.RuntimeError;
      self.postMessage({ id, ok: false, fatal, error: String(error?.message ?? error) });
    }
  });
};
