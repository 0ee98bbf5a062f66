// The page's side of the policy worker: one method per engine operation, each a promise of its reply.
// The operations are the variants of the Rust `Request` enum in web/src/protocol.rs and the replies
// its reply types; each method names the variant it sends and the type it resolves to (camelCase
// fields, big arrays as typed arrays). The worker gets the wasm module the page already compiled (one
// download, one compile). A worker that dies, or whose engine traps (a Rust panic), rejects what was
// pending and calls `onfail`, so the page can start another.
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

  // Sends one `Request`, `{<operation>: {<argument>: value, ...}}`, to the engine's `dispatch`.
  request(request) {
    if (this.failed) return Promise.reject(this.failed);
    const id = this.next++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage({ id, request });
    });
  }

  // Request::InitBackend -> BackendInfo; preference: 'auto' | 'webgpu' | 'cpu'.
  initBackend(preference) {
    return this.request({ initBackend: { preference } });
  }

  // Request::SetBackend -> BackendInfo; backend: 'webgpu' | 'cpu'.
  setBackend(backend) {
    return this.request({ setBackend: { backend } });
  }

  // Request::LoadModel -> ModelInfo; weights: Uint8Array.
  // The config.json text of a network preset with the authors' bounds and sampling.
  presetConfig(preset, semantic = '') {
    return this.request({ presetConfig: { preset, semantic } });
  }

  loadModel(name, configJson, weights) {
    return this.request({ loadModel: { name, configJson, weights } });
  }

  // Request::LoadEpisodeZip -> EpisodeInfo; bytes: Uint8Array.
  loadEpisodeZip(id, name, bytes) {
    return this.request({ loadEpisodeZip: { id, name, bytes } });
  }

  // Request::PredictKeyframe -> PredictionRecord.
  predictKeyframe(model, episode, index) {
    return this.request({ predictKeyframe: { model, episode, index } });
  }

  // Request::ImportFiles -> DropResult; files: [{path, bytes: Uint8Array}], bounds: {min, max}.
  importFiles(files, bounds) {
    return this.request({ importFiles: { files, bounds } });
  }

  // Request::PredictScan -> PredictionRecord.
  predictScan(model) {
    return this.request({ predictScan: { model } });
  }

  // Request::SimReset -> SimStartRecord.
  // palette: 'training' | 'unseen' (the distractors' colours).
  simReset(task, seed, palette = 'training') {
    return this.request({ simReset: { task, seed, palette } });
  }

  // Request::SimStep -> SimStepRecord.
  simStep(model) {
    return this.request({ simStep: { model } });
  }

  // Request::DenseReset -> DenseStartRecord (dense control's closed loop).
  denseReset(task, seed, palette = 'training') {
    return this.request({ denseReset: { task, seed, palette } });
  }

  // Request::DenseStep -> DenseStepRecord; model: a dense-control model.
  denseStep(model) {
    return this.request({ denseStep: { model } });
  }

  // Request::EvalOffline -> OfflineRecord (keyframe models).
  evalOffline(model, episode) {
    return this.request({ evalOffline: { model, episode } });
  }

  // Request::EvalDenseOffline -> DenseOfflineRecord (dense-control models; held-out demonstrations
  // of `task` made in the page).
  evalDenseOffline(model, task, heldout = 1) {
    return this.request({ evalDenseOffline: { model, task, heldout } });
  }

  // Request::EvalClosedLoop -> sgrv2::eval::EpisodeOutcome ({seed, success, steps, blocked}).
  evalClosedLoop(model, task, seed, palette = 'training') {
    return this.request({ evalClosedLoop: { model, task, seed, palette } });
  }
}
