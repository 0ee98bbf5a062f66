// window.sgrv2, the page's state and controls for scripts and tests (every field is documented in
// web/README.md). The state is kept current by the modules that own it (status.js, prediction.js,
// evaluator.js, app.js); the controls are bound once the page's controllers exist.
import { $ } from './dom.js';

export function createApi() {
  const api = {
    status: 'loading',
    backend: null,
    task: null,
    model: null,
    lastPrediction: null,
    lastPredictionData: null,
    lastError: null,
    lastCheckpoint: null,
    lastEvaluation: null,
    lastDenseStep: null,
    lastDenseStepData: null,
    lastRun: null,
    firstPredictionMs: null,
    bootMs: {},
  };
  window.sgrv2 = api;
  return api;
}

// Refuses a `kind` (`colour mode`) that is not one of `names`, listing them: a script's typo, so the
// page itself is left as it was (no banner, no console error).
function known(kind, names, value) {
  if (!names.includes(value)) throw new Error(`${kind} ${JSON.stringify(value)}: unknown; the ${kind}s are ${names.join(', ')}`);
}

const choices = (id) => [...$(id).options].map((option) => option.value);

export function bindApi({ api, episodes, evaluator, tasks, view }) {
  Object.assign(api, {
    predictFiles: (files) => episodes.showFiles(files),
    selectTask: async (task) => {
      known('task', tasks.names(), task);
      return episodes.selectTask(task);
    },
    selectModel: async (name) => {
      known('model', tasks.models(api.task).map((m) => m.name), name);
      return episodes.selectModel(name);
    },
    selectKeyframe: (index) => episodes.selectKeyframe(index),
    setColorMode: async (mode) => {
      known('colour mode', choices('color-mode'), mode);
      $('color-mode').value = mode;
      view.setColorMode(mode);
    },
    setBackend: async (backend) => {
      known('backend', choices('backend-select'), backend);
      return episodes.switchBackend(backend);
    },
    evaluate: (options) => evaluator.run(options),
    benchmark: (runs) => episodes.benchmark(runs),
  });
}
