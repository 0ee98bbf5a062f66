// Shows a prediction (a `PredictionRecord` of web/src/protocol.rs, as the engine made it) everywhere
// the page shows one: the 3-D view, the prediction card and the stage table beside it, and
// window.sgrv2 — `lastPredictionData` is the record, `lastPrediction` the same without its arrays.
import { $ } from './dom.js';
import { predictionCard, timingsTable } from './panels.js';

export function showPrediction({ api, view, status }, record) {
  view.show(record);
  $('prediction').replaceChildren(predictionCard(record));
  $('timings').replaceChildren(...timingsTable(record.timings));
  const { cloud, cameras, ...scalars } = record;
  api.lastPrediction = scalars;
  api.lastPredictionData = record;
  status.clearError();
}
