// The site's tasks (manifest.json, typed in crate/src/site/manifest.rs): each task's shipped model
// and sample episode, fetched with a progress bar and loaded into the engine once (and again after
// the worker is restarted).
import { $ } from './dom.js';
import { fetchBytes, showProgress } from './fetch.js';

export class Tasks {
  constructor(page) {
    this.page = page;
    // The sample episode's `EpisodeInfo` of every task loaded into the current engine.
    this.samples = new Map();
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

  // A new engine has none of them.
  forget() {
    this.samples.clear();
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
    const [config, weights, episode] = await Promise.all([
      fetch(`data/${entry.model}config.json`).then((r) => {
        if (!r.ok) throw new Error(`data/${entry.model}config.json: the server answered ${r.status}`);
        return r.text();
      }),
      fetchBytes(`data/${entry.model}model.safetensors`, entry.modelBytes, (n) => { done.model = n; report(); }),
      fetchBytes(`data/${entry.episode}`, entry.episodeBytes, (n) => { done.episode = n; report(); }),
    ]).finally(() => { progress.hidden = true; });
    const { engine } = this.page;
    await engine.loadModel(task, config, weights);
    const info = await engine.loadEpisodeZip(`sample:${task}`, entry.episode, episode);
    this.samples.set(task, info);
    return info;
  }
}
