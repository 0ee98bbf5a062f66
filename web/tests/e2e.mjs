// End-to-end test of the demo page: serves web/dist, drives Debian's chromium (playwright-core) and
// checks what a user sees — the first prediction drawn (canvas pixels), colour modes and keyframes,
// a dropped PLY (outside the workspace: fitted), a real RLBench episode zipped at test time from
// ../shared/rlbench, a garbage file's error and recovery, the closed loop and the evaluator, no
// request leaving the site, a checkpoint of the authors' size (XL + CLIP) dropped and predicting, a
// dense-control model's closed loop played to its end with the gripper's path drawn — and, where
// the browser offers a WebGPU adapter, WebGPU against the CPU within 1e-3 and `auto` passing over a
// software adapter for the CPU. Screenshots and the measured figures go to web/e2e-output/.
//
//   node --test web/tests/e2e.mjs        (after scripts/build-site.sh)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdirSync, readdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { homedir } from 'node:os';
import { join, relative } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { zipSync } from 'fflate';
import { serve } from '../serve.mjs';

const web = fileURLToPath(new URL('..', import.meta.url));
const dist = join(web, 'dist');
const out = join(web, 'e2e-output');
const shared = join(web, '..', '..', 'shared', 'rlbench');
const ARGS = ['--no-sandbox', '--enable-unsafe-swiftshader', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'];
const figures = {};

let server;
let origin;
mkdirSync(out, { recursive: true });

before(async () => {
  assert.ok(statSync(join(dist, 'index.html')).isFile(), 'web/dist is missing: run scripts/build-site.sh first');
  server = await serve(dist, 0);
  origin = `http://127.0.0.1:${server.address().port}`;
});

after(() => {
  server?.close();
  writeFileSync(join(out, 'figures.json'), `${JSON.stringify(figures, null, 2)}\n`);
  console.log('figures:', JSON.stringify(figures, null, 2));
});

async function open(browser, query) {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  const requests = [];
  const errors = [];
  page.on('request', (r) => requests.push(r));
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(`${origin}/?${query}`);
  await page.waitForFunction(() => window.sgrv2 && (window.sgrv2.status === 'error' || window.sgrv2.firstPredictionMs !== null), null, { timeout: 120000 });
  const status = await page.evaluate(() => window.sgrv2.status);
  assert.notEqual(status, 'error', `the page failed to start: ${await page.evaluate(() => window.sgrv2.lastError)}`);
  return { page, requests, errors };
}

// Fraction of the view's pixels that are not the background, and how many distinct colours.
async function canvasStats(page) {
  return page.evaluate(() => {
    const canvas = document.getElementById('view');
    const copy = Object.assign(document.createElement('canvas'), { width: canvas.width, height: canvas.height });
    const ctx = copy.getContext('2d');
    ctx.drawImage(canvas, 0, 0);
    const { data } = ctx.getImageData(0, 0, copy.width, copy.height);
    let drawn = 0;
    const colours = new Set();
    let hash = 0;
    for (let i = 0; i < data.length; i += 4) {
      const [r, g, b] = [data[i], data[i + 1], data[i + 2]];
      if (Math.abs(r - 247) + Math.abs(g - 247) + Math.abs(b - 250) > 12) drawn += 1;
      colours.add((r >> 3) << 10 | (g >> 3) << 5 | (b >> 3));
      hash = (hash * 31 + r + 7 * g + 13 * b) | 0;
    }
    return { drawn: drawn / (data.length / 4), colours: colours.size, hash };
  });
}

async function nextFrame(page) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
}

// The pitch of the table in plyInCameraFrame (degrees).
const TABLE_PITCH = 40;

function plyInCameraFrame() {
  // A 40 x 40 cm table patch with a red 5.5 cm box on it, 2.5 m in front of a camera (its own frame:
  // z forward) and pitched by TABLE_PITCH, so it misses the workspace (z up to 1.6 m) and must be
  // levelled: its plane turned by 180 - TABLE_PITCH degrees to face up.
  const a = (TABLE_PITCH * Math.PI) / 180;
  // u along x, v up the pitched plane, h off it towards the camera.
  const at = (u, v, h) => [u, v * Math.cos(a) + h * Math.sin(a), 2.5 + v * Math.sin(a) - h * Math.cos(a)];
  const lines = [];
  for (let i = 0; i < 60; i++) {
    for (let j = 0; j < 60; j++) lines.push(`${at((i / 59 - 0.5) * 0.4, (j / 59 - 0.5) * 0.4, 0).join(' ')} 200 190 170`);
  }
  for (let i = 0; i < 12; i++) {
    for (let j = 0; j < 12; j++) {
      for (const k of [0, 11]) lines.push(`${at(i * 0.005, j * 0.005, k * 0.005).join(' ')} 220 30 30`);
    }
  }
  const header = ['ply', 'format ascii 1.0', `element vertex ${lines.length}`, 'property float x', 'property float y',
    'property float z', 'property uchar red', 'property uchar green', 'property uchar blue', 'end_header'];
  return Buffer.from(`${header.join('\n')}\n${lines.join('\n')}\n`);
}

function zipRealEpisode() {
  const episode = join(shared, 'reach_target', 'variation0', 'episodes', 'episode0');
  const files = {};
  const walk = (dir) => {
    for (const name of readdirSync(dir)) {
      const path = join(dir, name);
      if (statSync(path).isDirectory()) walk(path);
      else files[`reach_target/variation0/episodes/episode0/${relative(episode, path)}`] = readFileSync(path);
    }
  };
  walk(episode);
  const path = join(out, 'reach_target_episode0.zip');
  writeFileSync(path, zipSync(files, { level: 0 }));
  return path;
}

test('the page on the CPU backend: first prediction, view, timeline, drops, errors, closed loop, evaluator', async () => {
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ARGS });
  try {
    const { page, requests, errors } = await open(browser, 'backend=cpu');
    const api = await page.evaluate(() => ({ ...window.sgrv2 }));
    figures.cpuFirstPredictionMs = Math.round(api.firstPredictionMs);
    assert.equal(api.backend, 'cpu');
    assert.equal(api.status, 'ready');
    assert.equal(api.lastPrediction.points, 1024);
    assert.ok(api.lastPrediction.error.positionM < 0.2, `first keyframe off by ${api.lastPrediction.error.positionM} m`);
    const rgb = await canvasStats(page);
    assert.ok(rgb.drawn > 0.02 && rgb.colours > 20, `the view looks blank: ${JSON.stringify(rgb)}`);
    const cameras = await page.locator('#cameras canvas').count();
    assert.equal(cameras, 4, 'the four camera images');
    await page.screenshot({ path: join(out, 'page-rgb.png') });

    // Bytes of the first load: the wasm, one model, one episode, the page.
    const sizes = await Promise.all(requests.map(async (r) => {
      const s = await r.sizes().catch(() => null);
      return { url: r.url(), bytes: s ? s.responseBodySize + s.responseHeadersSize : 0 };
    }));
    figures.firstLoadBytes = sizes.reduce((sum, s) => sum + s.bytes, 0);
    figures.firstLoadRequests = sizes.length;

    await page.selectOption('#color-mode', 'translation');
    await nextFrame(page);
    const weights = await canvasStats(page);
    assert.notEqual(weights.hash, rgb.hash, 'the weight colours changed the view');
    assert.ok(await page.locator('#scale').isVisible(), 'the colour scale is shown');
    await page.check('#votes');
    await nextFrame(page);
    await page.screenshot({ path: join(out, 'page-weights.png') });

    const first = api.lastPrediction.source;
    await page.locator('#timeline button').nth(1).click();
    await page.waitForFunction((s) => window.sgrv2.lastPrediction.source !== s && window.sgrv2.status === 'ready', first);
    const second = await page.evaluate(() => window.sgrv2.lastPrediction);
    assert.ok(second.error, 'the second keyframe has its errors');

    // A PLY dropped on the window, in its camera's frame: fitted into the workspace.
    const ply = plyInCameraFrame();
    await page.evaluate(async (bytes) => {
      const transfer = new DataTransfer();
      transfer.items.add(new File([new Uint8Array(bytes)], 'table_scan.ply'));
      window.dispatchEvent(new DragEvent('drop', { dataTransfer: transfer, bubbles: true, cancelable: true }));
    }, [...ply]);
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastPrediction.source.includes('table_scan.ply'), null, { timeout: 60000 });
    const scan = await page.evaluate(() => window.sgrv2.lastPrediction);
    assert.ok(scan.fit?.planePoints >= 3600, `the camera-frame cloud was levelled on its table: ${JSON.stringify(scan.fit)}`);
    assert.ok(Math.abs(scan.fit.turnedDegrees - (180 - TABLE_PITCH)) < 1, `turned by ${scan.fit.turnedDegrees}°`);
    assert.ok(scan.inSceneFrame && scan.inSceneFrame.position.some((v, i) => Math.abs(v - scan.position[i]) > 0.1),
      'the prediction is reported in the scan\'s own frame too');
    assert.equal(await page.locator('#fit-label').textContent(), scan.fit.summary);
    assert.ok(await page.locator('#fit-toggle').isVisible(), 'the fit is shown and can be undone');
    await nextFrame(page);
    const fitted = await canvasStats(page);
    await page.uncheck('#fit');
    await nextFrame(page);
    const unfitted = await canvasStats(page);
    assert.notEqual(unfitted.hash, fitted.hash, 'undoing the fit moves the scan in the view');
    await page.check('#fit');
    await page.screenshot({ path: join(out, 'page-ply.png') });

    // A real RLBench episode, zipped now from ../shared, through the file picker.
    await page.setInputFiles('#file-input', zipRealEpisode());
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastPrediction.source.startsWith('reach_target'), null, { timeout: 120000 });
    const real = await page.evaluate(() => window.sgrv2.lastPrediction);
    assert.ok(real.error, 'the real episode has its demonstrated keyframe');
    // Only the timeline's frames are decoded (frame 0 of this one-keyframe episode's 70).
    figures.realEpisodeDecodeMs = Math.round(real.timings.decodeMs);

    // Garbage: a clear message, then the next valid file works.
    const garbage = join(out, 'garbage.bin');
    writeFileSync(garbage, Buffer.from('this is not a scan \u0000\u0001\u0002'));
    const before = await page.evaluate(() => window.sgrv2.lastPrediction.source);
    await page.setInputFiles('#file-input', garbage);
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastError?.includes('garbage.bin'), null, { timeout: 30000 });
    assert.ok(await page.locator('#error').isVisible(), 'the error is shown');
    assert.equal(await page.evaluate(() => window.sgrv2.lastPrediction.source), before, 'the last prediction is kept');
    await page.evaluate((bytes) => window.sgrv2.predictFiles([{ path: 'again.ply', bytes: new Uint8Array(bytes) }]), [...ply]);
    assert.ok((await page.evaluate(() => window.sgrv2.lastPrediction.source)).includes('again.ply'));
    assert.ok(await page.locator('#error').isHidden(), 'the error is cleared');
    assert.equal(await page.evaluate(() => window.sgrv2.lastError), null, 'lastError is cleared');

    // Unknown names are refused with the valid ones listed; nothing changes.
    const refusal = (call) => page.evaluate((c) => window.sgrv2[c.name](c.arg).then(() => 'accepted', (e) => e.message), call);
    const shownMode = await page.locator('#color-mode').inputValue();
    const mode = await refusal({ name: 'setColorMode', arg: 'weights: rotation' });
    assert.ok(mode.includes('rgb, translation, rotation, gripper, collision'), mode);
    assert.equal(await page.locator('#color-mode').inputValue(), shownMode, 'the colour selector is kept');
    const backend = await refusal({ name: 'setBackend', arg: 'gpu' });
    assert.ok(backend.includes('auto, webgpu, cpu'), backend);
    const task = await refusal({ name: 'selectTask', arg: 'fold_laundry' });
    assert.ok(task.includes('reach_target') && task.includes('push_button'), task);

    // The closed loop in the page, on the sample task.
    await page.evaluate(() => window.sgrv2.selectTask('push_button'));
    await page.click('#sim-reset');
    await page.waitForFunction(() => !document.getElementById('sim-run').disabled);
    await page.click('#sim-run');
    await page.waitForFunction(() => document.querySelector('#sim-log .success, #sim-log .failure'), null, { timeout: 120000 });
    figures.closedLoopPushButtonSeed100000 = await page.locator('#sim-log li').last().textContent();
    await page.screenshot({ path: join(out, 'page-closed-loop.png') });

    // The evaluator on the selected model, 2 seeds.
    const evaluation = await page.evaluate(() => window.sgrv2.evaluate({ models: 'selected', seeds: 2 }));
    assert.equal(evaluation.tasks.length, 1);
    assert.equal(evaluation.tasks[0].episodes.length, 2);
    assert.ok(await page.locator('#eval-results table').isVisible());
    assert.ok(await page.locator('#eval-results svg').isVisible());

    // CPU latency of the network, 5 fresh predictions of the first keyframe.
    figures.cpuNetworkMs = await page.evaluate(() => window.sgrv2.benchmark(5));

    // The task's semantic model, chosen in the model selector: it predicts on the same keyframe.
    const offered = await page.locator('#model-select option').evaluateAll((options) => options.map((o) => o.value));
    assert.ok(offered.includes('push_button') && offered.includes('push_button_mobilenet_v2'), `push_button and its semantic model: ${offered}`);
    await page.selectOption('#model-select', 'push_button_mobilenet_v2');
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastPrediction.model === 'push_button_mobilenet_v2', null, { timeout: 120000 });
    const semantic = await page.evaluate(() => window.sgrv2.lastPrediction);
    assert.ok(semantic.error.positionM < 0.2, `the semantic model's first keyframe is off by ${semantic.error.positionM} m`);
    figures.cpuSemanticNetworkMs = await page.evaluate(() => window.sgrv2.benchmark(3));
    // Its per-point semantic features as colours: one RGB per point, and a view unlike RGB's.
    const semanticColours = await page.evaluate(() => window.sgrv2.lastPredictionData.cloud.semantic.length);
    assert.equal(semanticColours, 3 * semantic.points);
    await page.evaluate(() => window.sgrv2.setColorMode('rgb'));
    await nextFrame(page);
    const semanticRgb = await canvasStats(page);
    await page.evaluate(() => window.sgrv2.setColorMode('semantic'));
    await nextFrame(page);
    const semanticView = await canvasStats(page);
    assert.notEqual(semanticView.hash, semanticRgb.hash, 'the semantic colours changed the view');
    assert.ok(await page.locator('#semantic-note').isHidden(), 'no "no semantic branch" note for a semantic model');
    await page.screenshot({ path: join(out, 'page-semantic.png') });
    await page.evaluate(() => window.sgrv2.selectModel('push_button'));
    assert.ok(await page.locator('#semantic-note').isVisible(), 'the geometric model says it has no semantic features');
    await page.evaluate(() => window.sgrv2.setColorMode('rgb'));
    const semanticModel = await refusal({ name: 'selectModel', arg: 'push_button_clip' });
    assert.match(semanticModel, /unknown; the models are push_button, (.+, )?push_button_mobilenet_v2/, semanticModel);

    // The authors' S checkpoint (a torch.save'd state dict from ../shared) dropped through the file
    // picker, run as `s`: a model of its own, predicting on the keyframe shown.
    await page.selectOption('#checkpoint-preset', 's');
    await page.setInputFiles('#file-input', join(web, '..', '..', 'shared', 'reference', 'checkpoints', 's_state_dict.pth'));
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastPrediction.model === 's_state_dict.pth', null, { timeout: 120000 });
    const dropped = await page.evaluate(() => window.sgrv2.lastPrediction);
    assert.equal(dropped.points, 4096);
    assert.equal(await page.locator('#model-select').inputValue(), 's_state_dict.pth');
    figures.droppedCheckpoint = await page.locator('#model-select option:checked').textContent();
    figures.droppedCheckpointNetworkMs = Math.round(dropped.timings.networkMs);
    await page.evaluate(() => window.sgrv2.selectModel('push_button'));

    const outside = requests.map((r) => r.url()).filter((u) => !u.startsWith(origin) && !u.startsWith('blob:') && !u.startsWith('data:'));
    assert.deepEqual(outside, [], 'no request leaves the site');
    assert.deepEqual(errors.filter((e) => !e.includes('garbage.bin')), [], 'no other console errors');
  } finally {
    await browser.close();
  }
});

// The last prediction's record, its arrays as plain arrays (no cameras).
function plainPrediction(page) {
  return page.evaluate(() => {
    const p = window.sgrv2.lastPredictionData;
    const weights = Object.fromEntries(Object.entries(p.cloud.weights).map(([k, v]) => [k, Array.from(v)]));
    return { ...p, cloud: { xyz: Array.from(p.cloud.xyz), targets: Array.from(p.cloud.targets), weights }, cameras: [] };
  });
}

// The largest difference of two predictions' outputs: the action, the probabilities, every head's
// weights and every point's vote.
function maxDifference(gpu, cpu) {
  let worst = 0;
  const compare = (a, b) => {
    assert.equal(a.length, b.length);
    for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
  };
  compare(gpu.position, cpu.position);
  compare(gpu.quaternion, cpu.quaternion);
  compare([gpu.gripperOpenProbability, gpu.ignoreCollisionsProbability], [cpu.gripperOpenProbability, cpu.ignoreCollisionsProbability]);
  for (const head of ['translation', 'rotation', 'gripper', 'collision']) compare(gpu.cloud.weights[head], cpu.cloud.weights[head]);
  compare(gpu.cloud.targets, cpu.cloud.targets);
  return worst;
}

// A checkpoint of the authors' network's size: PointNeXt-XL with the CLIP ResNet-50 trunk, its
// seeded initial weights written by the native tool (`sgrv2 info --save-weights`, built by
// scripts/build-site.sh into $CARGO_TARGET_DIR).
function xlClipCheckpoint() {
  const target = process.env.CARGO_TARGET_DIR ?? join(homedir(), '.cache', 'sgrv2', 'target');
  const path = join(out, 'xl_clip.safetensors');
  execFileSync(join(target, 'release', 'sgrv2'), ['info', '--preset', 'xl', '--semantic', 'clip', '--save-weights', path], { stdio: ['ignore', 'ignore', 'inherit'] });
  return path;
}

// On WebGPU too with SGRV2_E2E_XL_WEBGPU=1: headless Chromium's adapter here is SwiftShader, on
// which the prediction takes about 6 minutes.
test('a checkpoint of the authors\' size (XL + CLIP, 66 M parameters) dropped: it loads and predicts on the CPU backend, with its load time and memory', async () => {
  const checkpoint = xlClipCheckpoint();
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: [...ARGS, '--enable-unsafe-webgpu'] });
  try {
    const { page, errors } = await open(browser, 'backend=cpu&task=push_button');
    const before = await page.evaluate(() => window.sgrv2.lastPrediction);
    await page.selectOption('#checkpoint-preset', 'xl');
    await page.selectOption('#checkpoint-semantic', 'clip');
    const started = Date.now();
    await page.setInputFiles('#file-input', checkpoint);
    await page.waitForFunction(() => window.sgrv2.lastError || (window.sgrv2.status === 'ready' && window.sgrv2.lastPrediction.model === 'xl_clip.safetensors'), null, { timeout: 600000 });
    const drawnMs = Date.now() - started;
    assert.equal(await page.evaluate(() => window.sgrv2.lastError), null);
    const info = await page.evaluate(() => window.sgrv2.lastCheckpoint);
    assert.equal(info.network, 'xl');
    assert.equal(info.semantic, 'clip');
    // 42,900,931 network and 23,527,264 frozen trunk parameters (`sgrv2 info`), none left unused.
    assert.equal(info.parameters, 42900931 + 23527264);
    assert.equal(info.unusedTensors, 0);
    assert.ok(info.engineMemoryBytes > info.bytes, `the engine holds the weights: ${info.engineMemoryBytes} bytes of memory for a ${info.bytes}-byte file`);
    const prediction = await page.evaluate(() => window.sgrv2.lastPrediction);
    assert.equal(prediction.points, 4096);
    assert.equal(prediction.source, before.source, 'the XL model predicts on what was shown');
    assert.ok(prediction.position.every(Number.isFinite), `position ${prediction.position}`);
    figures.xlClipCheckpointMB = +(info.bytes / 1e6).toFixed(1);
    figures.xlClipLoadSeconds = +info.loadSeconds.toFixed(1);
    figures.xlClipEngineMemoryMB = Math.round(info.engineMemoryBytes / 1e6);
    figures.xlClipDropToDrawnSeconds = +(drawnMs / 1000).toFixed(1);
    figures.xlClipNetworkMs = Math.round(prediction.timings.networkMs);
    const heap = await page.evaluate(() => performance.memory?.usedJSHeapSize ?? null);
    if (heap !== null) figures.xlClipPageHeapMB = Math.round(heap / 1e6);
    await page.screenshot({ path: join(out, 'page-xl-clip.png') });
    if (process.env.SGRV2_E2E_XL_WEBGPU) {
      const cpu = await plainPrediction(page);
      const switched = Date.now();
      await page.evaluate(() => window.sgrv2.setBackend('webgpu'));
      await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastPrediction.backend === 'webgpu', null, { timeout: 1200000, polling: 2000 });
      const gpu = await plainPrediction(page);
      figures.xlClipWebgpuSwitchToDrawnSeconds = +((Date.now() - switched) / 1000).toFixed(1);
      figures.xlClipWebgpuNetworkMs = Math.round(gpu.timings.networkMs);
      figures.xlClipWebgpuVsCpuMaxDifference = maxDifference(gpu, cpu);
      assert.ok(figures.xlClipWebgpuVsCpuMaxDifference <= 1e-3, `WebGPU and CPU differ by ${figures.xlClipWebgpuVsCpuMaxDifference}`);
    }
    assert.deepEqual(errors, [], 'no console errors');
  } finally {
    await browser.close();
  }
});

test('a dense-control model: chosen beside the keyframe ones, its closed loop played to the end with the path drawn, and evaluated', async () => {
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ARGS });
  try {
    const { page, requests, errors } = await open(browser, 'backend=cpu&task=reach_target');
    const offered = await page.locator('#model-select option').evaluateAll((options) => options.map((o) => o.value));
    assert.ok(offered.includes('reach_target') && offered.includes('reach_target_dense'), `reach_target's models: ${offered}`);
    await page.selectOption('#model-select', 'reach_target_dense');
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.model === 'reach_target_dense', null, { timeout: 60000 });
    assert.match(await page.locator('#timeline').textContent(), /dense-control model/, 'the timeline says a dense model predicts no keyframes');
    await page.selectOption('#color-mode', 'direction');
    // A keyframe prediction asked of it is refused, naming it; the page stays as it is.
    const refused = await page.evaluate(() => window.sgrv2.selectKeyframe(0).then(() => 'accepted', (e) => e.message));
    assert.match(refused, /reach_target_dense.*dense-control/, refused);
    await page.check('#votes');

    await page.click('#sim-reset');
    await page.waitForFunction(() => !document.getElementById('sim-run').disabled);
    assert.match(await page.locator('#sim-log li').first().textContent(), /dense control \(up to 80 steps\): reset/);
    assert.equal(await page.locator('#view').getAttribute('data-path-points'), '1', 'the path starts at the gripper');
    const started = Date.now();
    await page.click('#sim-run');
    await page.waitForFunction(() => document.querySelector('#sim-log li').nextElementSibling, null, { timeout: 60000 });
    figures.denseFirstStepMs = Date.now() - started;
    await page.waitForFunction(() => document.querySelector('#sim-log .success, #sim-log .failure'), null, { timeout: 300000 });
    await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastRun);
    figures.denseRolloutWallMs = Date.now() - started;
    const run = await page.evaluate(() => window.sgrv2.lastRun);
    const last = await page.evaluate(() => window.sgrv2.lastDenseStep);
    figures.denseRollout = `${await page.locator('#sim-log li').last().textContent()} (${run.wallMs} ms in the page)`;
    figures.denseStepNetworkMs = Math.round(last.networkMs);
    figures.denseStepEngineMs = Math.round(last.stepMs);
    assert.ok(run.dense && run.steps > 1, `the dense run took ${run.steps} steps`);
    assert.equal(last.result.steps, run.steps);
    assert.ok(last.result.done, 'the run ended');
    assert.equal(await page.locator('#sim-log li').count(), run.steps + 2, 'a reset line, a line per step, the end line');
    assert.equal(Number(await page.locator('#view').getAttribute('data-path-points')), run.steps + 1, 'the path: the start and every step');
    const sizes = await page.evaluate(() => {
      const { cloud } = window.sgrv2.lastDenseStepData;
      return { points: cloud.xyz.length / 3, weights: cloud.weights.direction.length, targets: cloud.targets.length / 3 };
    });
    assert.deepEqual(sizes, { points: last.points, weights: last.points, targets: last.points });
    await nextFrame(page);
    const withPath = await canvasStats(page);
    assert.ok(withPath.drawn > 0.02 && withPath.colours > 20, `the view looks blank: ${JSON.stringify(withPath)}`);
    await page.screenshot({ path: join(out, 'page-dense.png') });
    await page.uncheck('#votes');
    await nextFrame(page);
    const withoutVotes = await canvasStats(page);
    assert.notEqual(withoutVotes.hash, withPath.hash, 'the votes were drawn');
    await page.selectOption('#color-mode', 'rgb');
    await nextFrame(page);
    assert.notEqual((await canvasStats(page)).hash, withoutVotes.hash, 'the direction weights coloured the points');

    // The evaluator runs the dense closed loop, and the offline errors on the 5 held-out
    // demonstrations the page's expert makes are those `sgrv2 eval` wrote to the model's card.
    const evalStarted = Date.now();
    const evaluation = await page.evaluate(() => window.sgrv2.evaluate({ models: 'selected', seeds: 1, heldout: 5 }));
    figures.denseEvaluatorWallMs = Date.now() - evalStarted;
    const row = evaluation.tasks[0];
    assert.equal(row.control, 'dense');
    assert.equal(row.episodes.length, 1);
    assert.equal(row.offline, null);
    figures.denseEvaluatorSeed100000 = row.episodes[0];
    const card = JSON.parse(readFileSync(join(web, '..', 'models', 'reach_target_dense', 'eval.json'), 'utf8')).model.policies[0].offline;
    const page5 = row.denseOffline;
    figures.denseEvaluatorOffline = page5;
    assert.deepEqual(page5.seeds, [200000, 200001, 200002, 200003, 200004]);
    assert.equal(page5.count, card.count, 'the frames compared');
    assert.equal(page5.openAccuracy, card.open_accuracy);
    for (const [mine, theirs] of [['directionErrorDeg', 'direction_error_deg'], ['magnitudeErrorMm', 'magnitude_error_mm'], ['rotationErrorDeg', 'rotation_error_deg']]) {
      assert.ok(Math.abs(page5[mine] - card[theirs]) <= 1e-3 * Math.max(1, Math.abs(card[theirs])), `${mine}: the page ${page5[mine]}, sgrv2 eval ${card[theirs]}`);
    }
    assert.match(await page.locator('#eval-results table').textContent(), /direction \d+\.\d° · step \d+\.\d+ mm/);

    // Back to the keyframe model: it predicts on the sample episode again, the path is gone; the
    // colour mode that named the dense weights names the translation head's.
    await page.selectOption('#color-mode', 'direction');
    await page.evaluate(() => window.sgrv2.selectModel('reach_target'));
    assert.equal(await page.locator('#color-mode').inputValue(), 'translation');
    assert.equal(await page.evaluate(() => window.sgrv2.lastPrediction.model), 'reach_target');
    assert.equal(await page.locator('#view').getAttribute('data-path-points'), '0');
    const outside = requests.map((r) => r.url()).filter((u) => !u.startsWith(origin) && !u.startsWith('blob:') && !u.startsWith('data:'));
    assert.deepEqual(outside, [], 'no request leaves the site');
    assert.deepEqual(errors.filter((e) => !e.includes('reach_target_dense` is a dense-control model')), [], 'no other console errors');
  } finally {
    await browser.close();
  }
});

test('auto passes over a software WebGPU adapter for the CPU, says why, and the selector still switches', async (t) => {
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: [...ARGS, '--enable-unsafe-webgpu'] });
  try {
    const { page } = await open(browser, '');
    const adapter = await page.evaluate(async () => {
      const a = await navigator.gpu?.requestAdapter();
      return a ? `${a.info?.vendor ?? ''} ${a.info?.architecture ?? ''} ${a.info?.description ?? ''}`.toLowerCase() : null;
    });
    if (!adapter || !/swiftshader|llvmpipe|lavapipe/.test(adapter)) {
      t.skip(`the adapter here is not a known software one: ${adapter}`);
      return;
    }
    assert.equal(await page.evaluate(() => window.sgrv2.backend), 'cpu');
    const header = await page.locator('#backend').textContent();
    assert.match(header, /^CPU \(the WebGPU adapter is a software one \(.*(swiftshader|llvmpipe|lavapipe).*\), slower than the CPU backend\)$/i, header);
    figures.autoFirstPredictionMs = Math.round(await page.evaluate(() => window.sgrv2.firstPredictionMs));
    await page.evaluate(() => window.sgrv2.setBackend('webgpu'));
    assert.equal(await page.evaluate(() => window.sgrv2.backend), 'webgpu');
    assert.equal(await page.locator('#backend').textContent(), 'WebGPU');
    assert.equal(await page.locator('#backend-select').inputValue(), 'webgpu');
  } finally {
    await browser.close();
  }
});

test('WebGPU (when headless Chromium offers an adapter) matches the CPU within 1e-3', async (t) => {
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: [...ARGS, '--enable-unsafe-webgpu'] });
  try {
    const { page } = await open(browser, 'backend=webgpu');
    const backend = await page.evaluate(() => window.sgrv2.backend);
    if (backend !== 'webgpu') {
      t.skip(`no WebGPU adapter here: ${await page.locator('#backend').textContent()}`);
      return;
    }
    figures.webgpuFirstPredictionMs = Math.round(await page.evaluate(() => window.sgrv2.firstPredictionMs));
    const plain = () => plainPrediction(page);
    const gpu = await plain();
    figures.webgpuNetworkMs = await page.evaluate(() => window.sgrv2.benchmark(5));
    await page.evaluate(() => window.sgrv2.setBackend('cpu'));
    const cpu = await plain();
    assert.equal(cpu.backend, 'cpu');
    const worst = maxDifference(gpu, cpu);
    figures.webgpuVsCpuMaxDifference = worst;
    assert.ok(worst <= 1e-3, `WebGPU and CPU differ by ${worst}`);

    // The task's semantic model (the MobileNetV2 trunk on the four cameras) on both backends.
    const task = await page.evaluate(() => window.sgrv2.task);
    const semantic = await page.evaluate((t) => window.sgrv2.selectModel(`${t}_mobilenet_v2`).then(() => window.sgrv2.model), task);
    assert.equal(semantic, `${task}_mobilenet_v2`);
    const semanticCpu = await plain();
    await page.evaluate(() => window.sgrv2.setBackend('webgpu'));
    const semanticGpu = await plain();
    assert.equal(semanticGpu.backend, 'webgpu');
    assert.equal(semanticGpu.model, semantic);
    figures.webgpuSemanticNetworkMs = await page.evaluate(() => window.sgrv2.benchmark(3));
    const semanticWorst = maxDifference(semanticGpu, semanticCpu);
    figures.webgpuVsCpuSemanticMaxDifference = semanticWorst;
    assert.ok(semanticWorst <= 1e-3, `WebGPU and CPU differ by ${semanticWorst} on ${semantic}`);

    // reach_target's dense-control model: one step of its closed loop (the same scene and points) on
    // both backends, its action, direction weights and votes compared.
    await page.evaluate(() => window.sgrv2.selectTask('reach_target'));
    await page.evaluate(() => window.sgrv2.selectModel('reach_target_dense'));
    const denseStep = async () => {
      await page.evaluate(() => { window.sgrv2.lastDenseStep = null; });
      await page.click('#sim-reset');
      await page.waitForFunction(() => window.sgrv2.status === 'ready' && !document.getElementById('sim-step').disabled);
      await page.click('#sim-step');
      await page.waitForFunction(() => window.sgrv2.status === 'ready' && window.sgrv2.lastDenseStep, null, { timeout: 120000 });
      return page.evaluate(() => {
        const d = window.sgrv2.lastDenseStepData;
        return { backend: d.backend, networkMs: d.networkMs, values: [...d.action.translation, ...d.action.rotation, ...d.direction, ...d.cloud.weights.direction, ...d.cloud.targets] };
      });
    };
    const denseGpu = await denseStep();
    assert.equal(denseGpu.backend, 'webgpu');
    figures.webgpuDenseNetworkMs = Math.round(denseGpu.networkMs);
    await page.evaluate(() => window.sgrv2.setBackend('cpu'));
    const denseCpu = await denseStep();
    assert.equal(denseCpu.backend, 'cpu');
    assert.equal(denseGpu.values.length, denseCpu.values.length);
    const denseWorst = denseGpu.values.reduce((worst, v, i) => Math.max(worst, Math.abs(v - denseCpu.values[i])), 0);
    figures.webgpuVsCpuDenseMaxDifference = denseWorst;
    assert.ok(denseWorst <= 1e-3, `WebGPU and CPU differ by ${denseWorst} on a dense step`);
  } finally {
    await browser.close();
  }
});
