// Shows a prediction (a `PredictionRecord` of web/src/protocol.rs, as the engine made it) everywhere
// the page shows one: the 3-D view, the prediction card and the stage table beside it, and
// window.sgrv2 — `lastPredictionData` is the record, `lastPrediction` the same without its arrays.
// A dense step (a `DenseStepRecord`) is shown the same way, as `lastDenseStep(Data)`.
import { $ } from './dom.js';
import { denseCard, predictionCard, timingsTable } from './panels.js';

export function showPrediction({ api, view, status }, record) {
  view.show(record);
  $('prediction').replaceChildren(predictionCard(record));
  $('timings').replaceChildren(...timingsTable(record.timings));
  const { cloud, cameras, ...scalars } = record;
  api.lastPrediction = scalars;
  api.lastPredictionData = record;
  status.clearError();
}

export function showDenseStep({ api, view, status }, record) {
  view.showDense(record);
  $('prediction').replaceChildren(denseCard(record));
  $('timings').replaceChildren();
  const { cloud, cameras, path, ...scalars } = record;
  api.lastDenseStep = { ...scalars, pathPoints: path.length / 3 };
  api.lastDenseStepData = record;
  status.clearError();
}
