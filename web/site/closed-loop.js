// The closed-loop panel: the suite's simulator in the worker, driven by the selected model —
// reset a seed (from the manifest's `evalSeedOffset`, the seeds `sgrv2 eval` uses), step, or run to
// the end; a log line per step. A keyframe model's run draws each step's prediction with the cameras
// after it; a dense-control model's run (one delta action per step, up to the task's step limit)
// draws each step's points, votes and direction with the gripper's path so far.
import { $ } from './dom.js';
import { showDenseStep, showPrediction } from './prediction.js';

export class ClosedLoopPanel {
  constructor(page) {
    this.page = page;
    this.model = null;
    this.dense = false;
    this.done = true;
    this.busy = false;
    $('sim-seed').value = page.manifest.evalSeedOffset;
    $('sim-reset').addEventListener('click', () => this.whileBusy(() => this.reset()));
    $('sim-step').addEventListener('click', () => this.whileBusy(() => this.step()));
    $('sim-run').addEventListener('click', () => this.whileBusy(async () => {
      const started = performance.now();
      while (!this.done) await this.step();
      this.page.api.lastRun = { model: this.model, dense: this.dense, steps: this.steps, wallMs: Math.round(performance.now() - started) };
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

  // A `SimStartRecord` reply (a keyframe model) or a `DenseStartRecord` (a dense one): the run of
  // the selected task at the form's seed.
  async reset() {
    const { api, engine, episodes, tasks, view } = this.page;
    const seed = Number($('sim-seed').value);
    episodes.supersede();
    const colours = $('sim-colours').value;
    const dense = tasks.isDense(api.task, api.model);
    const start = await (dense ? engine.denseReset(api.task, seed, colours) : engine.simReset(api.task, seed, colours));
    this.model = api.model;
    this.dense = dense;
    this.steps = 0;
    $('sim-log').replaceChildren();
    const mode = dense ? `, dense control (up to ${start.stepLimit} steps)` : '';
    this.log(`${start.task} with model ${this.model}, seed ${seed}, ${colours} colours${mode}: reset`);
    if (dense) view.showDense(start);
    else view.showCameras(start.cameras);
    this.done = false;
  }

  async step() {
    const result = await (this.dense ? this.denseStep() : this.keyframeStep());
    this.steps = result.steps;
    this.done = result.done;
    if (result.done) {
      this.log(`${result.success ? 'success' : 'failure'} after ${result.steps} steps`, result.success ? 'success' : 'failure');
    }
  }

  // A `SimStepRecord` reply: its prediction drawn, then the cameras after the step.
  async keyframeStep() {
    const { engine, view } = this.page;
    const { prediction, result, cameras } = await engine.simStep(this.model);
    showPrediction(this.page, prediction);
    view.showCameras(cameras);
    const to = prediction.position.map((v) => v.toFixed(3)).join(', ');
    this.log(`step ${result.steps}: to (${to}), gripper ${prediction.gripperOpen ? 'open' : 'closed'}${result.blocked ? ` — blocked: ${result.blocked}` : ''}`);
    return result;
  }

  // A `DenseStepRecord` reply: the step's points, votes and direction, the path so far.
  async denseStep() {
    const record = await this.page.engine.denseStep(this.model);
    showDenseStep(this.page, record);
    const { action, result } = record;
    this.log(`step ${result.steps}: ${(action.stepM * 100).toFixed(1)} cm, gripper ${action.gripperOpen ? 'open' : 'closed'}${result.blocked ? ` — blocked: ${result.blocked}` : ''}`);
    return result;
  }
}
