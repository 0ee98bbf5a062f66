// The demo page's entry: compiles the wasm once (the viewer here, the policy engine in a worker),
// reads the site's manifest, puts the page's parts together, binds the controls to them, and shows
// the chosen task's sample episode. If the worker dies after it worked, it starts another on the CPU
// and shows the task again. The parts, shared through `page`, each live in their own module:
// window.sgrv2 (api.js), the header (status.js), the tasks (tasks.js), what is shown and its timeline
// (episodes.js), the closed loop (closed-loop.js), the evaluator (evaluator.js), the view (view.js).
import init, { installPanicHook } from './pkg/sgrv2_web.js';
import { bindApi, createApi } from './api.js';
import { ClosedLoopPanel } from './closed-loop.js';
import { $ } from './dom.js';
import { filesFromDrop, filesFromInput, withBytes } from './drop.js';
import { EngineClient } from './engine-client.js';
import { Episodes } from './episodes.js';
import { Evaluator } from './evaluator.js';
import { fetchJson } from './fetch.js';
import { Status } from './status.js';
import { Tasks } from './tasks.js';
import { View } from './view.js';

const params = new URLSearchParams(location.search);
const api = createApi();
// engine: the EngineClient in use (replaced when its worker is restarted); the rest is set at boot.
const page = { api, status: new Status(api), engine: null, manifest: null, view: null, tasks: null, episodes: null };

// A policy worker on the compiled module. One that dies after it worked is replaced by one on the
// CPU; one that never answered is not (it would fail again).
function startEngine(module) {
  const client = new EngineClient(module);
  client.onfail = (error) => {
    const { status } = page;
    status.showError(error);
    if (!client.answered) {
      status.set('error');
      return;
    }
    page.engine = startEngine(module);
    page.tasks.forget();
    page.episodes.forget();
    const { model } = api;
    page.engine.initBackend('cpu')
      .then((info) => { status.showBackend(info); return api.task ? page.episodes.selectTask(api.task) : null; })
      .then(() => (model && model !== api.task ? page.episodes.selectModel(model) : null))
      .then(() => status.showError(`${error.message} — restarted on the CPU`))
      .catch((e) => status.showError(e));
  };
  return client;
}

function bindControls() {
  const { episodes, status, view } = page;
  $('task-select').addEventListener('change', (e) => episodes.selectTask(e.target.value).catch(() => {}));
  $('model-select').addEventListener('change', (e) => episodes.selectModel(e.target.value).catch(() => {}));
  $('backend-select').addEventListener('change', (e) => episodes.switchBackend(e.target.value).catch(() => {}));
  $('color-mode').addEventListener('change', (e) => view.setColorMode(e.target.value));
  $('votes').addEventListener('change', (e) => view.setVotes(e.target.checked));
  $('fit').addEventListener('change', (e) => view.setFitApplied(e.target.checked));
  $('reset-view').addEventListener('click', () => view.resetView());
  for (const id of ['file-input', 'folder-input']) {
    $(id).addEventListener('change', async (e) => {
      const files = filesFromInput(e.target);
      const picked = await withBytes(files).catch((error) => { status.showError(error); return null; });
      e.target.value = '';
      if (picked) episodes.showFiles(picked).catch(() => {});
    });
  }
  window.addEventListener('dragover', (e) => { e.preventDefault(); document.body.classList.add('dragging'); });
  window.addEventListener('dragleave', () => document.body.classList.remove('dragging'));
  window.addEventListener('drop', async (e) => {
    e.preventDefault();
    document.body.classList.remove('dragging');
    try {
      await episodes.showFiles(await filesFromDrop(e.dataTransfer));
    } catch {
      // shown by showFiles
    }
  });
}

async function boot() {
  const { status } = page;
  status.set('loading');
  const mark = (name) => { api.bootMs[name] = Math.round(performance.now()); };
  const module = await WebAssembly.compileStreaming(fetch(new URL('./pkg/sgrv2_web_bg.wasm', import.meta.url)));
  mark('wasmCompiled');
  await init({ module_or_path: module });
  installPanicHook();
  mark('viewerReady');
  page.engine = startEngine(module);
  const manifest = await fetchJson('data/manifest.json');
  page.manifest = manifest;
  page.view = new View($('view'), $('cameras'), manifest.bounds);
  page.view.onDrawn = () => {
    if (api.firstPredictionMs === null && api.lastPrediction) api.firstPredictionMs = performance.now();
  };
  page.tasks = new Tasks(page);
  page.episodes = new Episodes(page);
  $('task-select').replaceChildren(...manifest.tasks.map((t) => new Option(`${t.task} (${t.shippedSuccess == null ? 'not evaluated' : `${Math.round(t.shippedSuccess * 100)} % closed loop`})`, t.task)));
  const preference = params.get('backend') || 'auto';
  status.showBackend(await page.engine.initBackend(preference));
  mark('workerReady');
  $('backend-select').value = preference;
  const evaluator = new Evaluator(page);
  new ClosedLoopPanel(page);
  bindApi({ api, episodes: page.episodes, evaluator, tasks: page.tasks, view: page.view });
  bindControls();
  const asked = params.get('task');
  const known = page.tasks.has(asked);
  await page.episodes.selectTask(known ? asked : manifest.defaultTask || manifest.tasks[0].task);
  mark('firstPrediction');
  if (asked && !known) status.showError(`?task=${asked}: not on this site (${page.tasks.names().join(', ')}); showing ${api.task}`);
}

boot().catch((error) => {
  page.status.showError(error);
  page.status.set('error');
});
