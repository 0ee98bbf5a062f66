// The demo page: boots the viewer and the policy worker, loads the bundled sample episode and model of
// the chosen task, draws predictions along the keyframe timeline, runs the closed loop and the
// evaluator, and takes dropped files. Its state is `window.sgrv2` (see the README).
import init, { installPanicHook } from './pkg/sgrv2_web.js';
import { EngineClient } from './engine-client.js';
import { fetchBytes, fetchJson, showProgress } from './fetch.js';
import { View } from './view.js';
import { filesFromDrop, filesFromInput, withBytes } from './drop.js';
import { Evaluator } from './evaluator.js';
import { predictionCard, timingsTable, formatError } from './panels.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);

const api = {
  status: 'loading',
  backend: null,
  lastPrediction: null,
  lastError: null,
  firstPredictionMs: null,
  bootMs: {},
  task: null,
  predictFiles: (files) => predictFiles(files),
  setBackend: (backend) => switchBackend(backend),
  selectTask: (task) => selectTask(task),
  selectKeyframe: (index) => selectKeyframe(index),
  setColorMode: (mode) => { $('color-mode').value = mode; view.setColorMode(mode); },
  evaluate: (options) => evaluator.run(options),
  lastEvaluation: null,
  lastPredictionData: null,
  benchmark: (runs) => benchmark(runs),
};
window.sgrv2 = api;

let engine = null;
let wasmModule = null;

// A policy worker on the compiled module. If one dies after it worked, the page starts another on the
// CPU and reloads what it showed; one that never answered is not restarted (it would fail again).
function startEngine() {
  const client = new EngineClient(wasmModule);
  client.onfail = (error) => {
    showError(error);
    if (!client.answered) {
      setStatus('error');
      return;
    }
    engine = startEngine();
    state.samples.clear();
    state.cache.clear();
    if (evaluator) evaluator.engine = engine;
    engine.call('initBackend', 'cpu')
      .then((info) => { showBackend(info); return api.task ? selectTask(api.task) : null; })
      .then(() => showError(`${error.message} — restarted on the CPU`))
      .catch(showError);
  };
  return client;
}

function showBackend(info) {
  api.backend = info.backend;
  $('backend-select').value = info.backend;
  $('backend').textContent = info.backend === 'webgpu' ? 'WebGPU' : `CPU${info.webgpuError ? ` (no WebGPU: ${info.webgpuError})` : ''}`;
}
let view;
let evaluator;
let manifest;
const state = { episodeId: null, entries: [], index: 0, cache: new Map(), samples: new Map() };

function setStatus(status) {
  api.status = status;
  $('status').textContent = status;
  $('status').dataset.status = status;
}

function showError(error) {
  const message = String(error?.message ?? error);
  api.lastError = message;
  $('error').textContent = message;
  $('error').hidden = false;
  console.error(message);
}

function clearError() {
  $('error').hidden = true;
}

// Runs `work` as one user action: status `running` while any action runs, errors shown, the page
// kept usable.
let running = 0;
async function action(work) {
  running += 1;
  setStatus('running');
  try {
    return await work();
  } catch (error) {
    showError(error);
    throw error;
  } finally {
    running -= 1;
    if (running === 0 && api.status !== 'error') setStatus('ready');
  }
}

// Only the latest request draws: a slow reply to an earlier click never overwrites a later one.
let latest = 0;
function drawIfLatest(token, prediction) {
  if (token === latest) draw(prediction);
}

function summary(p) {
  return {
    source: p.source,
    model: p.model,
    backend: p.backend,
    position: p.action.position,
    quaternion: p.action.quaternion,
    gripperOpen: p.action.gripperOpen,
    ignoreCollisions: p.action.ignoreCollisions,
    gripperOpenProbability: p.gripperOpenProbability,
    ignoreCollisionsProbability: p.ignoreCollisionsProbability,
    truth: p.truth,
    error: p.error,
    fitOffset: p.fitOffset,
    positionInSceneFrame: p.positionInScanFrame,
    points: p.points.length / 3,
    timings: p.timings,
  };
}

function draw(prediction) {
  view.show(prediction);
  $('prediction').replaceChildren(predictionCard(prediction));
  $('timings').replaceChildren(...timingsTable(prediction.timings));
  api.lastPrediction = summary(prediction);
  api.lastPredictionData = prediction;
  clearError();
}

function taskEntry(task) {
  const entry = manifest.tasks.find((t) => t.task === task);
  if (!entry) throw new Error(`task ${task}: not in this site's manifest (${manifest.tasks.map((t) => t.task).join(', ')})`);
  return entry;
}

// Fetches and loads a task's model and sample episode once.
async function ensureTask(task) {
  if (state.samples.has(task)) return;
  const entry = taskEntry(task);
  const progress = $('load-progress');
  const total = entry.modelBytes + entry.episodeBytes;
  const done = { model: 0, episode: 0 };
  const report = () => showProgress(progress, done.model + done.episode, total,
    `${task}: ${((done.model + done.episode) / 1e6).toFixed(2)} of ${(total / 1e6).toFixed(2)} MB`);
  const [config, weights, episode] = await Promise.all([
    fetch(`data/${entry.model}config.json`).then((r) => {
      if (!r.ok) throw new Error(`data/${entry.model}config.json: the server answered ${r.status}`);
      return r.text();
    }),
    fetchBytes(`data/${entry.model}model.safetensors`, entry.modelBytes, (n) => { done.model = n; report(); }),
    fetchBytes(`data/${entry.episode}`, entry.episodeBytes, (n) => { done.episode = n; report(); }),
  ]).finally(() => { progress.hidden = true; });
  await engine.call('loadModel', task, config, weights);
  const info = await engine.call('loadEpisodeZip', `sample:${task}`, entry.episode, episode);
  state.samples.set(task, info);
}

function renderTimeline() {
  const timeline = $('timeline');
  timeline.replaceChildren(...state.entries.map((frame, i) => {
    const button = document.createElement('button');
    button.type = 'button';
    button.dataset.index = i;
    button.className = i === state.index ? 'current' : '';
    const cached = state.cache.get(cacheKey(i));
    const err = cached?.error;
    button.textContent = `K${i + 1}`;
    button.title = `input frame ${frame}`;
    if (err) {
      const right = err.gripper_right && err.collision_right;
      button.append(Object.assign(document.createElement('small'), {
        textContent: `${(err.position_m * 100).toFixed(1)} cm`,
        className: right ? '' : 'wrong',
      }));
    }
    button.addEventListener('click', () => selectKeyframe(i).catch(() => {}));
    return button;
  }));
}

function cacheKey(index) {
  return `${api.backend}|${api.task}|${state.episodeId}|${index}`;
}

async function predictEntry(index) {
  const key = cacheKey(index);
  if (!state.cache.has(key)) {
    state.cache.set(key, await engine.call('predictKeyframe', api.task, state.episodeId, index));
  }
  return state.cache.get(key);
}

async function selectKeyframe(index) {
  return action(async () => {
    if (index < 0 || index >= state.entries.length) {
      throw new Error(`keyframe ${index + 1}: this episode has ${state.entries.length}`);
    }
    state.index = index;
    const token = ++latest;
    renderTimeline();
    drawIfLatest(token, await predictEntry(index));
    return api.lastPrediction;
  });
}

function showEpisode(info, label) {
  state.episodeId = info.id;
  state.entries = info.inputFrames;
  state.index = 0;
  $('task-info').textContent = `${label}: ${info.frames} frames, keyframes at ${info.keyframes.join(', ')}` +
    (info.warnings.length ? ` (warnings: ${info.warnings.join('; ')})` : '');
}

// Network milliseconds of `runs` fresh predictions of the current keyframe (no cache).
async function benchmark(runs = 5) {
  return action(async () => {
    if (!state.episodeId) throw new Error('benchmark: select an episode first');
    const times = [];
    for (let k = 0; k < runs; k++) {
      const p = await engine.call('predictKeyframe', api.task, state.episodeId, state.index);
      times.push(Math.round(p.timings.networkMs * 10) / 10);
    }
    return times;
  });
}

async function selectTask(task) {
  return action(async () => {
    const token = ++latest;
    try {
      await ensureTask(task);
    } catch (error) {
      $('task-select').value = api.task ?? '';
      throw error;
    }
    api.task = task;
    $('task-select').value = task;
    const entry = taskEntry(task);
    showEpisode(state.samples.get(task), `sample episode (seed ${entry.episodeSeed})`);
    $('fit-toggle').hidden = true;
    renderTimeline();
    drawIfLatest(token, await predictEntry(0));
    return api.lastPrediction;
  });
}

async function switchBackend(backend) {
  return action(async () => {
    const token = ++latest;
    let info;
    try {
      info = await engine.call(backend === 'auto' ? 'initBackend' : 'setBackend', backend);
    } finally {
      $('backend-select').value = api.backend;
    }
    showBackend(info);
    if (state.episodeId) drawIfLatest(token, await predictEntry(state.index));
    else if (state.scanShown) drawIfLatest(token, await engine.call('predictScan', api.task));
    renderTimeline();
    return info;
  });
}

async function predictFiles(files) {
  return action(async () => {
    const list = await withBytes(files);
    if (list.length === 0) throw new Error('no files were given');
    const token = ++latest;
    const result = await engine.call('importFiles', list, JSON.stringify(manifest.bounds));
    if (result.type === 'episodes') {
      const info = result.episodes[0];
      // The episode's own task's model when the site has one, else the selected model.
      if (info.task && info.task !== api.task && manifest.tasks.some((t) => t.task === info.task)) {
        await ensureTask(info.task);
        api.task = info.task;
        $('task-select').value = info.task;
      }
      state.scanShown = false;
      showEpisode(info, `dropped episode ${info.name}${result.episodes.length > 1 ? ` (first of ${result.episodes.length})` : ''}, model ${api.task}`);
      $('fit-toggle').hidden = true;
      renderTimeline();
      drawIfLatest(token, await predictEntry(0));
    } else {
      const scan = result.scan;
      state.episodeId = null;
      state.entries = [];
      state.scanShown = true;
      renderTimeline();
      $('task-info').textContent = `${scan.summary}; ${scan.pointsInBounds} of ${scan.points} points inside the workspace`;
      const offset = scan.fitOffset;
      $('fit-toggle').hidden = !offset;
      $('fit').checked = true;
      view.fitApplied = true;
      if (offset) $('fit-label').textContent = `fitted into the workspace (moved by ${offset.map((v) => v.toFixed(3)).join(', ')} m)`;
      drawIfLatest(token, await engine.call('predictScan', api.task));
    }
    return api.lastPrediction;
  });
}

async function boot() {
  setStatus('loading');
  const mark = (name) => { api.bootMs[name] = Math.round(performance.now()); };
  wasmModule = await WebAssembly.compileStreaming(fetch(new URL('./pkg/sgrv2_web_bg.wasm', import.meta.url)));
  mark('wasmCompiled');
  await init({ module_or_path: wasmModule });
  installPanicHook();
  mark('viewerReady');
  engine = startEngine();
  manifest = await fetchJson('data/manifest.json');
  view = new View($('view'), $('cameras'), manifest.bounds);
  view.onDrawn = () => {
    if (api.firstPredictionMs === null && api.lastPrediction) api.firstPredictionMs = performance.now();
  };
  $('task-select').replaceChildren(...manifest.tasks.map((t) => new Option(`${t.task} (${t.shippedSuccess == null ? 'not evaluated' : `${Math.round(t.shippedSuccess * 100)} % closed loop`})`, t.task)));
  const preference = params.get('backend') || 'auto';
  showBackend(await engine.call('initBackend', preference));
  mark('workerReady');
  $('backend-select').value = preference;
  evaluator = new Evaluator({ engine, manifest, ensureTask, api, action, $ });
  bindControls();
  const asked = params.get('task');
  const known = manifest.tasks.some((t) => t.task === asked);
  await selectTask(known ? asked : manifest.defaultTask || manifest.tasks[0].task);
  mark('firstPrediction');
  if (asked && !known) showError(`?task=${asked}: not on this site (${manifest.tasks.map((t) => t.task).join(', ')}); showing ${api.task}`);
}

function bindControls() {
  $('task-select').addEventListener('change', (e) => selectTask(e.target.value).catch(() => {}));
  $('backend-select').addEventListener('change', (e) => switchBackend(e.target.value).catch(() => {}));
  $('color-mode').addEventListener('change', (e) => view.setColorMode(e.target.value));
  $('votes').addEventListener('change', (e) => view.setVotes(e.target.checked));
  $('fit').addEventListener('change', (e) => view.setFitApplied(e.target.checked));
  $('reset-view').addEventListener('click', () => view.resetView());
  for (const id of ['file-input', 'folder-input']) {
    $(id).addEventListener('change', async (e) => {
      const files = filesFromInput(e.target);
      const picked = await withBytes(files).catch((error) => { showError(error); return null; });
      e.target.value = '';
      if (picked) predictFiles(picked).catch(() => {});
    });
  }
  window.addEventListener('dragover', (e) => { e.preventDefault(); document.body.classList.add('dragging'); });
  window.addEventListener('dragleave', () => document.body.classList.remove('dragging'));
  window.addEventListener('drop', async (e) => {
    e.preventDefault();
    document.body.classList.remove('dragging');
    try {
      await predictFiles(await filesFromDrop(e.dataTransfer));
    } catch {
      // shown by predictFiles
    }
  });
  bindSim();
}

function bindSim() {
  const log = $('sim-log');
  const [reset, step, run] = [$('sim-reset'), $('sim-step'), $('sim-run')];
  const sim = { task: null, done: true, busy: false };
  const controls = () => {
    reset.disabled = sim.busy;
    step.disabled = run.disabled = sim.busy || sim.done;
  };
  const entry = (text, cls) => log.append(Object.assign(document.createElement('li'), { textContent: text, className: cls || '' }));
  const stepOnce = async () => {
    const result = await engine.call('simStep', sim.task);
    draw(result.prediction);
    view.showCameras(result.cameras);
    const r = result.result;
    const p = result.prediction.action.position.map((v) => v.toFixed(3)).join(', ');
    entry(`step ${r.steps}: to (${p}), gripper ${result.prediction.action.gripperOpen ? 'open' : 'closed'}${r.blocked ? ` — blocked: ${r.blocked}` : ''}`);
    sim.done = r.done;
    if (r.done) entry(r.success ? `success after ${r.steps} steps` : `failure after ${r.steps} steps`, r.success ? 'success' : 'failure');
    return r;
  };
  const busy = (work) => action(async () => {
    sim.busy = true;
    controls();
    try {
      await work();
    } finally {
      sim.busy = false;
      controls();
    }
  }).catch(() => {});
  reset.addEventListener('click', () => busy(async () => {
    const seed = Number($('sim-seed').value);
    latest += 1;
    const result = await engine.call('simReset', api.task, seed);
    sim.task = api.task;
    log.replaceChildren();
    entry(`${result.task} with model ${sim.task}, seed ${seed}: reset`);
    view.showCameras(result.cameras);
    sim.done = false;
  }));
  step.addEventListener('click', () => busy(stepOnce));
  run.addEventListener('click', () => busy(async () => {
    while (!sim.done) await stepOnce();
  }));
}

boot().catch((error) => {
  showError(error);
  setStatus('error');
});
