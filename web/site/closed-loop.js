// The closed-loop panel: the suite's simulator in the worker, driven by the selected model —
// reset a seed (from the manifest's `evalSeedOffset`, the seeds `sgrv2 eval` uses), step, or run to
// the end; a log line per step, each step's prediction drawn with the cameras after it.
import { $ } from './dom.js';
import { showPrediction } from './prediction.js';

export class ClosedLoopPanel {
  constructor(page) {
    this.page = page;
    this.model = null;
    this.done = true;
    this.busy = false;
    $('sim-seed').value = page.manifest.evalSeedOffset;
    $('sim-reset').addEventListener('click', () => this.whileBusy(() => this.reset()));
    $('sim-step').addEventListener('click', () => this.whileBusy(() => this.step()));
    $('sim-run').addEventListener('click', () => this.whileBusy(async () => {
      while (!this.done) await this.step();
    }));
  }

  controls() {
    $('sim-reset').disabled = this.busy;
    $('sim-step').disabled = $('sim-run').disabled = this.busy || this.done;
  }

  log(text, className = '') {
    $('sim-log').append(Object.assign(document.createElement('li'), { textContent: text, className }));
  }

  whileBusy(work) {
    return this.page.status.action(async () => {
      this.busy = true;
      this.controls();
      try {
        await work();
      } finally {
        this.busy = false;
        this.controls();
      }
    }).catch(() => {});
  }

  // A `SimStartRecord` reply: the run of the selected task at the form's seed.
  async reset() {
    const { api, engine, episodes, view } = this.page;
    const seed = Number($('sim-seed').value);
    episodes.supersede();
    const colours = $('sim-colours').value;
    const start = await engine.simReset(api.task, seed, colours);
    this.model = api.model;
    $('sim-log').replaceChildren();
    this.log(`${start.task} with model ${this.model}, seed ${seed}, ${colours} colours: reset`);
    view.showCameras(start.cameras);
    this.done = false;
  }

  // A `SimStepRecord` reply: its prediction drawn, then the cameras after the step.
  async step() {
    const { engine, view } = this.page;
    const { prediction, result, cameras } = await engine.simStep(this.model);
    showPrediction(this.page, prediction);
    view.showCameras(cameras);
    const to = prediction.position.map((v) => v.toFixed(3)).join(', ');
    this.log(`step ${result.steps}: to (${to}), gripper ${prediction.gripperOpen ? 'open' : 'closed'}${result.blocked ? ` — blocked: ${result.blocked}` : ''}`);
    this.done = result.done;
    if (result.done) {
      this.log(`${result.success ? 'success' : 'failure'} after ${result.steps} steps`, result.success ? 'success' : 'failure');
    }
  }
}
