// The task / episode / timeline controller: what the view shows — a task's sample episode, a dropped
// episode or a dropped scan — with its keyframe timeline and the prediction of each entry (cached per
// backend, model and episode); switching the task, its model or the backend; the benchmark. Only the latest
// request draws: a slow reply to an earlier click never overwrites a later one. A dense-control model
// predicts no keyframes: with one selected the timeline says so, and it acts in the closed loop.
import { $ } from './dom.js';
import { withBytes } from './drop.js';
import { showPrediction } from './prediction.js';

export class Episodes {
  constructor(page) {
    this.page = page;
    this.episodeId = null;
    this.entries = [];
    this.index = 0;
    this.scanShown = false;
    this.cache = new Map();
    this.latest = 0;
  }

  // A token for a request that will draw; any later token supersedes it.
  supersede() {
    this.latest += 1;
    return this.latest;
  }

  drawIfLatest(token, record) {
    if (token === this.latest) showPrediction(this.page, record);
  }

  // A new engine: nothing cached stays valid.
  forget() {
    this.cache.clear();
  }

  cacheKey(index) {
    const { api } = this.page;
    return `${api.backend}|${api.model}|${this.episodeId}|${index}`;
  }

  async predictEntry(index) {
    const key = this.cacheKey(index);
    if (!this.cache.has(key)) {
      this.cache.set(key, await this.page.engine.predictKeyframe(this.page.api.model, this.episodeId, index));
    }
    return this.cache.get(key);
  }

  // Whether the selected model is a dense-control one.
  denseSelected() {
    const { api, tasks } = this.page;
    return api.task !== null && tasks.isDense(api.task, api.model);
  }

  renderTimeline() {
    if (this.denseSelected()) {
      $('timeline').replaceChildren(Object.assign(document.createElement('span'), {
        className: 'muted',
        textContent: `${this.page.api.model} is a dense-control model: it predicts no keyframes, it acts one step at a time — reset and run it in the closed-loop panel.`,
      }));
      return;
    }
    $('timeline').replaceChildren(...this.entries.map((frame, i) => {
      const button = document.createElement('button');
      button.type = 'button';
      button.dataset.index = i;
      button.className = i === this.index ? 'current' : '';
      button.textContent = `K${i + 1}`;
      button.title = `input frame ${frame}`;
      const error = this.cache.get(this.cacheKey(i))?.error;
      if (error) {
        button.append(Object.assign(document.createElement('small'), {
          textContent: `${(error.positionM * 100).toFixed(1)} cm`,
          className: error.gripperRight && error.collisionRight ? '' : 'wrong',
        }));
      }
      button.addEventListener('click', () => this.selectKeyframe(i).catch(() => {}));
      return button;
    }));
  }

  // An `EpisodeInfo` reply becomes what the timeline shows.
  showEpisode(info, label) {
    this.episodeId = info.id;
    this.entries = info.inputFrames;
    this.index = 0;
    this.scanShown = false;
    $('fit-toggle').hidden = true;
    $('task-info').textContent = `${label}: ${info.frames} frames, keyframes at ${info.keyframes.join(', ')}` +
      (info.warnings.length ? ` (warnings: ${info.warnings.join('; ')})` : '');
    this.renderTimeline();
  }

  // A `ScanInfo` reply: no timeline, the fit shown and undoable.
  showScan(scan) {
    this.episodeId = null;
    this.entries = [];
    this.scanShown = true;
    this.renderTimeline();
    $('task-info').textContent = `${scan.summary}; ${scan.pointsInBounds} of ${scan.points} points inside the workspace`;
    $('fit-toggle').hidden = !scan.fit;
    $('fit').checked = true;
    this.page.view.fitApplied = true;
    if (scan.fit) $('fit-label').textContent = scan.fit.summary;
  }

  selectKeyframe(index) {
    return this.page.status.action(async () => {
      if (index < 0 || index >= this.entries.length) {
        throw new Error(`keyframe ${index + 1}: this episode has ${this.entries.length}`);
      }
      this.index = index;
      const token = this.supersede();
      this.renderTimeline();
      this.drawIfLatest(token, await this.predictEntry(index));
      return this.page.api.lastPrediction;
    });
  }

  // Predicts what is shown again (the episode's current entry, or the scan) with the selected model
  // on the active backend, and draws it if `token` is still the latest.
  async redrawShown(token) {
    if (this.denseSelected()) this.renderTimeline();
    else if (this.episodeId) this.drawIfLatest(token, await this.predictEntry(this.index));
    else if (this.scanShown) this.drawIfLatest(token, await this.page.engine.predictScan(this.page.api.model));
    this.renderTimeline();
  }

  // `task` and its model `model` become the selected ones, the model selector listing the task's.
  useTask(task, model = task) {
    const { api, tasks } = this.page;
    api.task = task;
    api.model = model;
    $('task-select').value = task;
    $('model-select').replaceChildren(...tasks.models(task).map((m) => new Option(m.label, m.name)));
    $('model-select').value = model;
  }

  // Shows `task`'s sample episode with its own model.
  selectTask(task) {
    const { api, tasks } = this.page;
    return this.page.status.action(async () => {
      const token = this.supersede();
      let info;
      try {
        info = await tasks.ensure(task);
      } catch (error) {
        $('task-select').value = api.task ?? '';
        throw error;
      }
      this.useTask(task);
      this.colourModeFor(task);
      this.showEpisode(info, `sample episode (seed ${tasks.entry(task).episodeSeed})`);
      this.drawIfLatest(token, await this.predictEntry(0));
      return api.lastPrediction;
    });
  }

  // Predicts what is shown (the episode's current entry, or the scan) with the selected task's model
  // `name` (the task's own or one of its variants).
  selectModel(name) {
    const { api, tasks } = this.page;
    return this.page.status.action(async () => {
      const token = this.supersede();
      try {
        await tasks.ensureModel(api.task, name);
      } finally {
        $('model-select').value = api.model;
      }
      this.useTask(api.task, name);
      this.colourModeFor(name);
      await this.redrawShown(token);
      return api.lastPrediction;
    });
  }

  // A dense model's points are coloured by its direction weights, a keyframe model's by its heads':
  // the colour mode follows when it named the other kind's weights.
  colourModeFor(name) {
    const { api, tasks, view } = this.page;
    const dense = tasks.isDense(api.task, name);
    const mode = $('color-mode').value;
    const swap = dense ? ['translation', 'rotation', 'gripper', 'collision'].includes(mode) && 'direction' : mode === 'direction' && 'translation';
    if (!swap) return;
    $('color-mode').value = swap;
    view.setColorMode(swap);
  }

  // backend: 'auto' | 'webgpu' | 'cpu'; what is shown is predicted again on it.
  switchBackend(backend) {
    const { api, engine, status } = this.page;
    return status.action(async () => {
      const token = this.supersede();
      let info;
      try {
        info = await (backend === 'auto' ? engine.initBackend(backend) : engine.setBackend(backend));
      } finally {
        $('backend-select').value = api.backend;
      }
      status.showBackend(info);
      await this.redrawShown(token);
      return info;
    });
  }

  // Loads a dropped checkpoint (`{path, bytes}`) as a model of its own, run as the network the form
  // names, and makes it the selected model.
  async loadCheckpoint(file) {
    const { api, engine, tasks } = this.page;
    const preset = $('checkpoint-preset').value;
    const semantic = $('checkpoint-semantic').value;
    const name = file.path.split('/').pop();
    const started = performance.now();
    const info = await engine.loadModel(name, await engine.presetConfig(preset, semantic), file.bytes);
    const seconds = (performance.now() - started) / 1000;
    api.lastCheckpoint = { ...info, bytes: file.bytes.length, loadSeconds: seconds };
    const network = info.semantic ? `${info.network} + ${info.semantic}` : info.network;
    tasks.addDropped(name, `${name} (${network}, ${(info.parameters / 1e6).toFixed(2)} M parameters, dropped; loaded in ${seconds.toFixed(1)} s)`);
    this.useTask(api.task, name);
  }

  // What a drop does: `File`s or `{path, bytes}`; an episode shows with its own task's model when
  // the site has one (and it is not the selected task), else the selected model. A checkpoint
  // (`.pth`, `.pt`, `.safetensors`) becomes the selected model, and what is shown is predicted
  // again with it.
  showFiles(files) {
    const { api, engine, manifest, tasks } = this.page;
    return this.page.status.action(async () => {
      const all = await withBytes(files);
      if (all.length === 0) throw new Error('no files were given');
      const isCheckpoint = (f) => /\.(pth|pt|safetensors)$/i.test(f.path);
      const token = this.supersede();
      for (const file of all.filter(isCheckpoint)) await this.loadCheckpoint(file);
      const list = all.filter((f) => !isCheckpoint(f));
      if (list.length === 0) {
        await this.redrawShown(token);
        return api.lastPrediction;
      }
      const result = await engine.importFiles(list, manifest.bounds);
      if (result.type === 'episodes') {
        const info = result.episodes[0];
        if (info.task && info.task !== api.task && tasks.has(info.task)) {
          await tasks.ensure(info.task);
          this.useTask(info.task);
        }
        const more = result.episodes.length > 1 ? ` (first of ${result.episodes.length})` : '';
        this.showEpisode(info, `dropped episode ${info.name}${more}, model ${api.model}`);
        this.drawIfLatest(token, await this.predictEntry(0));
      } else {
        this.showScan(result.scan);
        this.drawIfLatest(token, await engine.predictScan(api.model));
      }
      return api.lastPrediction;
    });
  }

  // Network milliseconds of `runs` fresh predictions of the current keyframe (no cache).
  benchmark(runs = 5) {
    const { api, engine } = this.page;
    return this.page.status.action(async () => {
      if (!this.episodeId) throw new Error('benchmark: select an episode first');
      const times = [];
      for (let k = 0; k < runs; k++) {
        const record = await engine.predictKeyframe(api.model, this.episodeId, this.index);
        times.push(Math.round(record.timings.networkMs * 10) / 10);
      }
      return times;
    });
  }
}
