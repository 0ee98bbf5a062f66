// The evaluator: a model (or all, every task's own and its variants) over its task's sample episode (offline errors, an `OfflineRecord`
// of web/src/protocol.rs) and over N fresh closed-loop seeds of its task (from the manifest's
// `evalSeedOffset`, the seeds `sgrv2 eval` uses; an `EpisodeOutcome` each), with a progress bar, a
// table in the paper's style, a chart, and JSON / CSV downloads. A dense-control model runs the
// dense closed loop on the same seeds, and its offline errors (direction, step length, turn, open
// state; a `DenseOfflineRecord`) are measured on held-out demonstrations of its task that the
// page's expert makes (seeds from 200,000, as `sgrv2 eval`), not on the sample episode.
import { $ } from './dom.js';
import { showProgress } from './fetch.js';

const SVG = 'http://www.w3.org/2000/svg';

function svg(tag, attributes, text) {
  const element = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attributes)) element.setAttribute(k, v);
  if (text !== undefined) element.textContent = text;
  return element;
}

export class Evaluator {
  constructor(page) {
    this.page = page;
    this.results = null;
    $('eval-run').addEventListener('click', () => this.run().catch(() => {}));
    $('eval-json').addEventListener('click', () => this.download('json'));
    $('eval-csv').addEventListener('click', () => this.download('csv'));
  }

  // options: {models: 'selected' | 'all', seeds: N, colours: 'training' | 'unseen', heldout: K
  // (held-out demonstrations for a dense model's offline errors)}; defaults from the form.
  run(options = {}) {
    const { api, manifest, status, tasks } = this.page;
    const firstSeed = manifest.evalSeedOffset;
    const which = options.models ?? $('eval-models').value;
    const colours = options.colours ?? $('eval-colours').value;
    if (!['training', 'unseen'].includes(colours)) return Promise.reject(new Error(`colours ${JSON.stringify(colours)}: unknown; give training or unseen`));
    const seeds = Math.max(1, Math.min(200, Math.floor(options.seeds ?? Number($('eval-seeds').value) ?? 5)));
    if (!Number.isFinite(seeds)) return Promise.reject(new Error(`closed-loop seeds: ${$('eval-seeds').value} is not a number`));
    const heldout = Math.max(1, Math.min(20, Math.floor(options.heldout ?? Number($('eval-heldout').value) ?? 1)));
    if (!Number.isFinite(heldout)) return Promise.reject(new Error(`held-out demonstrations: ${$('eval-heldout').value} is not a number`));
    const selected = which === 'all' ? tasks.allModels() : [{ task: api.task, model: api.model }];
    return status.action(async () => {
      const progress = $('eval-progress');
      const total = selected.length * (seeds + 1);
      let done = 0;
      const rows = [];
      const started = performance.now();
      for (const { task, model } of selected) {
        showProgress(progress, done, total, `${model}: loading`);
        const sample = await tasks.ensureModel(task, model);
        const dense = tasks.isDense(task, model);
        let offline = { overall: null, perKeyframe: [] };
        let denseOffline = null;
        if (dense) {
          showProgress(progress, done, total, `${model}: offline errors on ${heldout} held-out demonstration${heldout === 1 ? '' : 's'} of ${task}`);
          denseOffline = await this.page.engine.evalDenseOffline(model, task, heldout);
        } else {
          showProgress(progress, done, total, `${model}: offline errors on the sample episode`);
          offline = await this.page.engine.evalOffline(model, sample.id);
        }
        done += 1;
        const episodes = [];
        for (let k = 0; k < seeds; k++) {
          showProgress(progress, done, total, `${model}: closed-loop seed ${firstSeed + k} (${k + 1} of ${seeds})`);
          episodes.push(await this.page.engine.evalClosedLoop(model, task, firstSeed + k, colours));
          done += 1;
        }
        const successes = episodes.filter((e) => e.success).length;
        rows.push({ task, model, control: dense ? 'dense' : 'keyframe', successRate: successes / seeds, seeds: episodes.map((e) => e.seed), episodes, offline: offline.overall, perKeyframe: offline.perKeyframe, denseOffline });
      }
      showProgress(progress, total, total, `done in ${((performance.now() - started) / 1000).toFixed(1)} s`);
      this.results = {
        backend: api.backend,
        seedsPerTask: seeds,
        colours,
        heldout,
        firstSeed,
        average: rows.reduce((s, r) => s + r.successRate, 0) / rows.length,
        tasks: rows,
      };
      api.lastEvaluation = this.results;
      this.render();
      return this.results;
    });
  }

  render() {
    const r = this.results;
    const table = document.createElement('table');
    table.className = 'results';
    const head = document.createElement('tr');
    for (const h of ['model', 'success %', 'position error', 'rotation error', 'gripper', 'collision']) {
      head.append(Object.assign(document.createElement('th'), { textContent: h }));
    }
    table.append(head);
    for (const row of r.tasks) {
      const tr = document.createElement('tr');
      const o = row.offline;
      const d = row.denseOffline;
      const offline = o
        ? [`${(o.positionErrorM * 100).toFixed(1)} cm`, `${o.rotationErrorDeg.toFixed(1)}°`, `${(o.gripperAccuracy * 100).toFixed(0)} %`, `${(o.collisionAccuracy * 100).toFixed(0)} %`]
        : [`direction ${d.directionErrorDeg.toFixed(1)}° · step ${d.magnitudeErrorMm.toFixed(2)} mm`, `turn ${d.rotationErrorDeg.toFixed(2)}° a step`, `open ${(d.openAccuracy * 100).toFixed(0)} %`, '—'];
      for (const cell of [row.model, (row.successRate * 100).toFixed(0), ...offline]) {
        tr.append(Object.assign(document.createElement('td'), { textContent: cell }));
      }
      table.append(tr);
    }
    const avg = document.createElement('tr');
    avg.className = 'average';
    for (const cell of ['average', (r.average * 100).toFixed(1), '', '', '', '']) {
      avg.append(Object.assign(document.createElement('td'), { textContent: cell }));
    }
    table.append(avg);
    const caption = document.createElement('caption');
    caption.textContent = `Success over ${r.seedsPerTask} closed-loop seeds per model (from ${r.firstSeed}, ${r.colours} distractor colours); offline errors on the sample episode (keyframe models), or per step on ${r.heldout} held-out demonstration${r.heldout === 1 ? '' : 's'} of the task from seed 200000 (dense models); ${r.backend === 'webgpu' ? 'WebGPU' : 'CPU'}.`;
    table.prepend(caption);
    $('eval-results').replaceChildren(table, this.chart());
    $('eval-downloads').hidden = false;
  }

  chart() {
    const rows = this.results.tasks;
    const [w, barH, gap, left] = [420, 16, 6, 250];
    const h = rows.length * (barH + gap) + 24;
    const chart = svg('svg', { viewBox: `0 0 ${w} ${h}`, class: 'chart', role: 'img', 'aria-label': 'closed-loop success per model' });
    rows.forEach((row, i) => {
      const y = i * (barH + gap);
      chart.append(svg('text', { x: left - 6, y: y + barH - 4, 'text-anchor': 'end' }, row.model));
      chart.append(svg('rect', { x: left, y, width: w - left - 40, height: barH, class: 'track' }));
      chart.append(svg('rect', { x: left, y, width: (w - left - 40) * row.successRate, height: barH, class: 'fill' }));
      chart.append(svg('text', { x: w - 36, y: y + barH - 4 }, `${(row.successRate * 100).toFixed(0)} %`));
    });
    chart.append(svg('text', { x: left, y: h - 4 }, 'closed-loop success'));
    return chart;
  }

  download(kind) {
    if (!this.results) return;
    let text;
    if (kind === 'json') {
      text = JSON.stringify(this.results, null, 2);
    } else {
      const lines = ['task,model,control,success_rate,seeds,position_error_m,rotation_error_deg,gripper_accuracy,collision_accuracy,dense_direction_error_deg,dense_step_error_mm,dense_turn_error_deg,dense_open_accuracy'];
      for (const r of this.results.tasks) {
        const o = r.offline ?? {};
        const d = r.denseOffline ?? {};
        lines.push([r.task, r.model, r.control, r.successRate, r.seeds.length, o.positionErrorM ?? '', o.rotationErrorDeg ?? '', o.gripperAccuracy ?? '', o.collisionAccuracy ?? '', d.directionErrorDeg ?? '', d.magnitudeErrorMm ?? '', d.rotationErrorDeg ?? '', d.openAccuracy ?? ''].join(','));
      }
      lines.push(`average,,,${this.results.average},,,,,,,,,`);
      text = `${lines.join('\n')}\n`;
    }
    const blob = new Blob([text], { type: kind === 'json' ? 'application/json' : 'text/csv' });
    const link = document.createElement('a');
    link.href = URL.createObjectURL(blob);
    link.download = `sgrv2-evaluation.${kind}`;
    link.click();
    setTimeout(() => URL.revokeObjectURL(link.href), 1000);
  }
}
