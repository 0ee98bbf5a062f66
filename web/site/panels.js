// The text panels beside the view, from a `PredictionRecord`: the prediction against the truth with
// its errors, and the time of every stage; and from a dense step's `DenseStepRecord`, its action.
const fmt = (values, digits = 3) => values.map((v) => v.toFixed(digits)).join(', ');

function row(label, ...cells) {
  const tr = document.createElement('tr');
  tr.append(Object.assign(document.createElement('th'), { textContent: label }));
  for (const cell of cells) {
    const td = document.createElement('td');
    if (cell instanceof Node) td.append(cell);
    else td.textContent = cell;
    tr.append(td);
  }
  return tr;
}

function verdict(right) {
  return Object.assign(document.createElement('span'), {
    textContent: right ? 'right' : 'wrong',
    className: right ? 'right' : 'wrong',
  });
}

export function predictionCard(p) {
  const table = document.createElement('table');
  const head = row('', 'predicted', ...(p.truth ? ['demonstrated'] : []));
  const t = p.truth;
  table.append(
    head,
    row('position (m)', fmt(p.position), ...(t ? [fmt(t.position)] : [])),
    row('quaternion', fmt(p.quaternion), ...(t ? [fmt(t.quaternion)] : [])),
    row('gripper', `${p.gripperOpen ? 'open' : 'closed'} (p open ${p.gripperOpenProbability.toFixed(2)})`, ...(t ? [t.gripperOpen ? 'open' : 'closed'] : [])),
    row('collisions', `${p.ignoreCollisions ? 'ignored' : 'avoided'} (p ignore ${p.ignoreCollisionsProbability.toFixed(2)})`, ...(t ? [t.ignoreCollisions ? 'ignored' : 'avoided'] : [])),
  );
  if (p.error) {
    table.append(
      row('position error', `${(p.error.positionM * 100).toFixed(2)} cm`),
      row('rotation error', `${p.error.rotationDeg.toFixed(1)}°`),
      row('gripper', verdict(p.error.gripperRight)),
      row('collision flag', verdict(p.error.collisionRight)),
    );
  }
  if (p.inSceneFrame) {
    table.append(
      row('position in the scan\'s frame', fmt(p.inSceneFrame.position)),
      row('quaternion in the scan\'s frame', fmt(p.inSceneFrame.quaternion)),
    );
  }
  const caption = document.createElement('caption');
  caption.textContent = `${p.source} — model ${p.model} on ${p.backend === 'webgpu' ? 'WebGPU' : 'the CPU'}, ${p.points} points`;
  table.prepend(caption);
  return table;
}

export function denseCard(d) {
  const table = document.createElement('table');
  const a = d.action;
  table.append(
    row('step', `${(a.stepM * 100).toFixed(2)} cm, direction (${fmt(d.direction, 2)}) in the world`),
    row('turn', `${a.turnDeg.toFixed(2)}°`),
    row('gripper after it', a.gripperOpen ? 'open' : 'closed'),
    row('gripper at', fmt(d.gripper.position)),
    row('outcome', d.result.blocked ? `blocked: ${d.result.blocked}` : (d.result.done ? (d.result.success ? 'success' : 'step limit') : 'going on')),
    row('network', `${d.networkMs.toFixed(1)} ms`),
    row('whole step in the engine', `${d.stepMs.toFixed(0)} ms (cameras, cloud, network, motion)`),
  );
  const caption = document.createElement('caption');
  caption.textContent = `${d.task} seed ${d.seed}: dense step ${d.result.steps} — model ${d.model} on ${d.backend === 'webgpu' ? 'WebGPU' : 'the CPU'}, ${d.points} points`;
  table.prepend(caption);
  return table;
}

export function timingsTable(t) {
  const total = t.cropAndSamplingMs + t.indexPlanMs + t.networkMs + t.decodeActionMs;
  return [
    row('decode input (once)', `${t.decodeMs.toFixed(1)} ms`),
    row('crop + sampling', `${t.cropAndSamplingMs.toFixed(1)} ms`),
    row('index plan (FPS, ball query, 3-NN)', `${t.indexPlanMs.toFixed(1)} ms`),
    row('network', `${t.networkMs.toFixed(1)} ms`),
    row('decode action', `${t.decodeActionMs.toFixed(2)} ms`),
    row('prediction total', `${total.toFixed(1)} ms`),
  ];
}
