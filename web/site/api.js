// window.sgrv2, the page's state and controls for scripts and tests (every field is documented in
// web/README.md). The state is kept current by the modules that own it (status.js, prediction.js,
// evaluator.js, app.js); the controls are bound once the page's controllers exist.
import { $ } from './dom.js';

export function createApi() {
  const api = {
    status: 'loading',
    backend: null,
    task: null,
    lastPrediction: null,
    lastPredictionData: null,
    lastError: null,
    lastEvaluation: null,
    firstPredictionMs: null,
    bootMs: {},
  };
  window.sgrv2 = api;
  return api;
}

export function bindApi({ api, episodes, evaluator, view }) {
  Object.assign(api, {
    predictFiles: (files) => episodes.showFiles(files),
    selectTask: (task) => episodes.selectTask(task),
    selectKeyframe: (index) => episodes.selectKeyframe(index),
    setColorMode: (mode) => {
      $('color-mode').value = mode;
      view.setColorMode(mode);
    },
    setBackend: (backend) => episodes.switchBackend(backend),
    evaluate: (options) => evaluator.run(options),
    benchmark: (runs) => episodes.benchmark(runs),
  });
}
