// The site's tasks (manifest.json, typed in crate/src/site/manifest.rs): each task's shipped model
// and sample episode, fetched with a progress bar and loaded into the engine once (and again after
// the worker is restarted), and the task's other models (its `variants`: those with a semantic
// branch, and dense-control ones, `control: 'dense'`), fetched when first chosen.
import { $ } from './dom.js';
import { fetchBytes, showProgress } from './fetch.js';

const percent = (success) => (success == null ? 'not evaluated' : `${Math.round(success * 100)} % closed loop`);

export class Tasks {
  constructor(page) {
    this.page = page;
    // The sample episode's `EpisodeInfo` of every task loaded into the current engine.
    this.samples = new Map();
    // The names of the variants loaded into the current engine.
    this.variants = new Set();
    // Checkpoints dropped on the page, offered with every task: `{name, label}`.
    this.dropped = [];
  }

  names() {
    return this.page.manifest.tasks.map((t) => t.task);
  }

  has(task) {
    return this.names().includes(task);
  }

  // The manifest's `SiteTask` of `task`.
  entry(task) {
    const entry = this.page.manifest.tasks.find((t) => t.task === task);
    if (!entry) throw new Error(`task ${task}: not in this site's manifest (${this.names().join(', ')})`);
    return entry;
  }

  // The models of `task`, its own first: `{name, label, model, modelBytes, control}` (`model` the
  // folder, `control` 'keyframe' or 'dense').
  models(task) {
    const entry = this.entry(task);
    const own = { name: task, label: `${entry.network}, geometric (${percent(entry.shippedSuccess)})`, model: entry.model, modelBytes: entry.modelBytes, control: 'keyframe' };
    const variants = (entry.variants ?? []).map((v) => ({
      name: v.name,
      label: v.control === 'dense'
        ? `${v.network}, dense control: step by step in the closed loop (${percent(v.shippedSuccess)})`
        : `${v.network} + ${v.semantic ?? 'no'} semantic branch (${percent(v.shippedSuccess)})`,
      model: v.model,
      modelBytes: v.modelBytes,
      control: v.control ?? 'keyframe',
    }));
    return [own, ...variants, ...this.dropped.map((m) => ({ ...m, control: 'keyframe' }))];
  }

  // Whether `task`'s model `name` is a dense-control one.
  isDense(task, name) {
    return this.models(task).some((m) => m.name === name && m.control === 'dense');
  }

  // A dropped checkpoint loaded into the engine as model `name`, offered from now on.
  addDropped(name, label) {
    this.dropped = [...this.dropped.filter((m) => m.name !== name), { name, label }];
  }

  // Every model of the site as `{task, model}` (the evaluator's `all`).
  allModels() {
    return this.names().flatMap((task) => this.models(task).map((m) => ({ task, model: m.name })));
  }

  // A new engine has none of them.
  forget() {
    this.samples.clear();
    this.variants.clear();
    this.dropped = [];
  }

  // The model folder `model` (`{model, modelBytes}`): its config.json text and its weights,
  // `onBytes(n)` hearing the weights' progress.
  static async fetchModel(model, onBytes) {
    const url = `data/${model.model}config.json`;
    return Promise.all([
      fetch(url).then((r) => {
        if (!r.ok) throw new Error(`${url}: the server answered ${r.status}`);
        return r.text();
      }),
      fetchBytes(`data/${model.model}model.safetensors`, model.modelBytes, onBytes),
    ]);
  }

  // The `EpisodeInfo` of `task`'s sample episode, its model (named after the task) and the episode
  // loaded into the engine first if they are not.
  async ensure(task) {
    if (this.samples.has(task)) return this.samples.get(task);
    const entry = this.entry(task);
    const progress = $('load-progress');
    const total = entry.modelBytes + entry.episodeBytes;
    const done = { model: 0, episode: 0 };
    const report = () => showProgress(progress, done.model + done.episode, total,
      `${task}: ${((done.model + done.episode) / 1e6).toFixed(2)} of ${(total / 1e6).toFixed(2)} MB`);
    const [[config, weights], episode] = await Promise.all([
      Tasks.fetchModel(entry, (n) => { done.model = n; report(); }),
      fetchBytes(`data/${entry.episode}`, entry.episodeBytes, (n) => { done.episode = n; report(); }),
    ]).finally(() => { progress.hidden = true; });
    const { engine } = this.page;
    await engine.loadModel(task, config, weights);
    const info = await engine.loadEpisodeZip(`sample:${task}`, entry.episode, episode);
    this.samples.set(task, info);
    return info;
  }

  // `task`'s sample episode as `ensure` gives it, with `task`'s model `name` loaded too.
  async ensureModel(task, name) {
    const info = await this.ensure(task);
    if (name === task || this.variants.has(name) || this.dropped.some((m) => m.name === name)) return info;
    const model = this.models(task).find((m) => m.name === name);
    if (!model) throw new Error(`model ${name}: not a model of ${task} (${this.models(task).map((m) => m.name).join(', ')})`);
    const progress = $('load-progress');
    const [config, weights] = await Tasks.fetchModel(model, (n) => showProgress(progress, n, model.modelBytes,
      `${name}: ${(n / 1e6).toFixed(2)} of ${(model.modelBytes / 1e6).toFixed(2)} MB`)).finally(() => { progress.hidden = true; });
    await this.page.engine.loadModel(name, config, weights);
    this.variants.add(name);
    return info;
  }
}
