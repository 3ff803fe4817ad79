// Browser end-to-end tests of the imulab web build.
//
// Headless Debian Chromium (/usr/bin/chromium, SwiftShader WebGL) driven by playwright-core,
// against web/dist served by the project's own `imulab-serve` on a free port.
//
//   node tests/e2e/run.mjs [--grep SUBSTRING]
//
// Env: IMULAB_DIST (default web/dist), IMULAB_CHROMIUM (default /usr/bin/chromium),
// IMULAB_SERVE (a built imulab-serve binary; default: `cargo run --release` it),
// IMULAB_DATA (default ../shared/data relative to the repository).
//
// Prints one line per test, measurements as `e2e: metric NAME=VALUE`, and a final line
// `e2e: N passed, N failed`; exits non-zero on any failure. Screenshots go to tests/e2e/out/.

import { execFileSync, spawn } from 'node:child_process';
import crypto from 'node:crypto';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';
import { chromium } from 'playwright-core';
import { decodePng, pixelStats } from './png.mjs';
import { paletted } from './png_palette.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..');
const DIST = path.resolve(process.env.IMULAB_DIST || path.join(REPO, 'web', 'dist'));
const CHROMIUM = process.env.IMULAB_CHROMIUM || '/usr/bin/chromium';
const DATA = findData();
const OUT = path.join(HERE, 'out');

// The product's targets: the first frame within 3 s.
const FIRST_FRAME_MAX_MS = 3000;
// The frame-rate target (>= 30 fps while playing the demo) is a benchmark, reported as a
// metric and recorded in BENCHMARKS.md, not a pass/fail test (tests never time things: the CI
// machine's load decides the number). The test only asserts that frames keep coming.
const TARGET_FPS = 30;
const MIN_ANIMATING_FPS = 1;
const MAX_WASM_BYTES = 4 * 1000 * 1000;
const NATIVE_PARSE_ROWS_PER_SEC = 2e6;
const MIN_BROWSER_PARSE_ROWS_PER_SEC = NATIVE_PARSE_ROWS_PER_SEC / 2;

const CHROMIUM_FLAGS = [
  '--no-sandbox',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--disable-default-apps',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  // WebGL still renders on SwiftShader; the page is composited in software instead of a second
  // time through SwiftShader, which costs ~15-20 ms of CPU a frame at 1280x800 on a 2-core CI VM
  // (measured with tests/e2e/fps_probe.mjs: GPU-process CPU time per frame).
  '--disable-gpu-compositing',
];

const grepIndex = process.argv.indexOf('--grep');
const GREP = grepIndex >= 0 ? process.argv[grepIndex + 1] : null;

/**
 * `../shared/data` next to the repository; from a git worktree, next to the main checkout.
 */
function findData() {
  if (process.env.IMULAB_DATA) return path.resolve(process.env.IMULAB_DATA);
  const candidates = [path.join(REPO, '..', 'shared', 'data')];
  try {
    const common = execFileSync('git', ['rev-parse', '--path-format=absolute', '--git-common-dir'], {
      cwd: REPO, encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'],
    }).trim();
    candidates.push(path.join(path.dirname(common), '..', 'shared', 'data'));
  } catch {
    // Not a git checkout: only the first candidate.
  }
  return path.resolve(candidates.find((c) => fs.existsSync(c)) || candidates[0]);
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

function assert(condition, message) {
  if (!condition) throw new Error(message);
}

function metric(name, value, unit = '') {
  console.log(`e2e: metric ${name}=${value}${unit ? ` ${unit}` : ''}`);
}

/** Poll `fn` (async) until it returns a truthy value; throw with `what` (and the last value). */
async function waitFor(what, fn, timeoutMs = 20000, intervalMs = 100) {
  const deadline = Date.now() + timeoutMs;
  let last;
  for (;;) {
    try {
      last = await fn();
      if (last) return last;
    } catch (err) {
      last = err;
    }
    if (Date.now() > deadline) {
      const detail = last instanceof Error ? last.message : JSON.stringify(last);
      throw new Error(`timed out after ${timeoutMs} ms waiting for ${what} (last: ${detail})`);
    }
    await sleep(intervalMs);
  }
}

// ---------------------------------------------------------------------------------------------
// Test data

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'imulab-e2e-'));
const GEN = path.join(tmp, 'gen');
fs.mkdirSync(GEN);

const XIO_HEADER =
  'Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),' +
  'Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),' +
  'Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)';

/** A deterministic x-io CSV of `rows` samples at 100 Hz (slow rotation about z, at rest). */
function xioCsv(rows) {
  const lines = [XIO_HEADER];
  for (let i = 0; i < rows; i++) {
    const t = i / 100;
    const yaw = 0.2 * t;
    const n = Math.sin(i * 12.9898) * 0.01; // deterministic "noise"
    lines.push([
      t.toFixed(6),
      (0.01 + n).toPrecision(7), (-0.02 - n).toPrecision(7), (11.459156 + n).toPrecision(8),
      (0.001 + n).toPrecision(7), (-0.002 + n).toPrecision(7), (0.99971 - n).toPrecision(7),
      (20 * Math.cos(yaw)).toPrecision(7), (-20 * Math.sin(yaw)).toPrecision(7), (-41.06 + n).toPrecision(7),
    ].join(','));
  }
  return `${lines.join('\n')}\n`;
}

/** An x-io CSV whose magnetometer sweeps a whole sphere (a dense calibration cloud). */
function sphereCloudCsv(rows) {
  const lines = [XIO_HEADER];
  for (let i = 0; i < rows; i++) {
    const z = 1 - (2 * (i + 0.5)) / rows;
    const r = Math.sqrt(1 - z * z);
    const phi = i * 2.399963229728653;
    lines.push([
      (i / 100).toFixed(4), '0.1', '-0.2', '0.3', '0', '0', '1',
      (12 + 48 * r * Math.cos(phi)).toFixed(3), (-8 + 48 * r * Math.sin(phi)).toFixed(3), (25 + 48 * z).toFixed(3),
    ].join(','));
  }
  return `${lines.join('\n')}\n`;
}
const CLOUD_ROWS = 50000;
fs.writeFileSync(path.join(GEN, 'cloud_50k.csv'), sphereCloudCsv(CLOUD_ROWS));

const REAL_NAME = 'xio_fusion_sensor_data.csv';
const REAL_PATH = path.join(DATA, 'real', REAL_NAME);
let recording;
if (fs.existsSync(REAL_PATH)) {
  recording = { name: REAL_NAME, path: REAL_PATH, url: `/data/real/${REAL_NAME}`, samples: 13514, real: true };
} else {
  const rows = 2000;
  const name = 'generated_xio.csv';
  fs.writeFileSync(path.join(GEN, name), xioCsv(rows));
  recording = { name, path: path.join(GEN, name), url: `/gen/${name}`, samples: rows, real: false };
  console.log(`e2e: notice: ${REAL_PATH} not found; using a generated x-io CSV of ${rows} rows`);
}

// Binary garbage (deterministic xorshift), with NULs and invalid UTF-8.
const garbage = Buffer.alloc(64 * 1024);
{
  let x = 0x12345678;
  for (let i = 0; i < garbage.length; i++) {
    x ^= x << 13; x ^= x >>> 17; x ^= x << 5;
    garbage[i] = x & 255;
  }
}
fs.writeFileSync(path.join(GEN, 'garbage.csv'), garbage);

const BENCH_ROWS = 200000;
fs.writeFileSync(path.join(GEN, 'bench_xio.csv'), xioCsv(BENCH_ROWS));

// ---------------------------------------------------------------------------------------------
// Server

async function startServer() {
  const args = ['--dir', DIST, '--port', '0', '--quiet', '--mount', `/gen=${GEN}`];
  if (fs.existsSync(DATA)) args.push('--mount', `/data=${DATA}`);
  const [cmd, cmdArgs] = process.env.IMULAB_SERVE
    ? [process.env.IMULAB_SERVE, args]
    : ['cargo', ['run', '-q', '-p', 'imulab_web', '--bin', 'imulab-serve', '--release', '--', ...args]];
  const child = spawn(cmd, cmdArgs, { cwd: REPO, stdio: ['ignore', 'pipe', 'inherit'] });
  const url = await new Promise((resolve, reject) => {
    let out = '';
    const timer = setTimeout(() => reject(new Error('imulab-serve did not start within 10 min')), 600000);
    child.stdout.on('data', (chunk) => {
      out += chunk;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) {
        clearTimeout(timer);
        resolve(m[0]);
      }
    });
    child.on('exit', (code) => reject(new Error(`imulab-serve exited with ${code}`)));
  });
  return { child, url };
}

// ---------------------------------------------------------------------------------------------
// Browser helpers

let context;
let BASE;

/**
 * Open a page at `query` ('' or '?data=…'), collecting console errors, page errors and any
 * request that leaves 127.0.0.1.
 */
async function openApp(query = '') {
  const page = await context.newPage();
  const errors = [];
  const external = [];
  page.on('console', (msg) => {
    if (msg.type() === 'error') errors.push(`console.error: ${msg.text()}`);
  });
  page.on('pageerror', (err) => errors.push(`pageerror: ${err.message}`));
  page.on('request', (req) => {
    const u = new URL(req.url());
    if (!['127.0.0.1', ''].includes(u.hostname) && !['data:', 'blob:'].includes(u.protocol)) {
      external.push(req.url());
    }
  });
  await page.goto(`${BASE}${query}`, { waitUntil: 'load' });
  await waitFor('window.imulab', () => page.evaluate(() => typeof window.imulab === 'object'), 30000);
  return { page, errors, external };
}

const status = (page) => page.evaluate(() => window.imulab.status());

/** Wait until the app has published a status (its first frame). */
const waitForApp = (page) =>
  waitFor('the app to publish a status (status().frame_count > 0)', async () => (await status(page)).frame_count > 0, 30000);

/** Wait until egui has drawn frames (works without the app's status). */
const waitForFrames = (page, n = 2) =>
  waitFor(`egui to draw ${n} frames`, () => page.evaluate((k) => window.imulab.frames() >= k, n), 30000);

const qNorm = (q) => Math.hypot(...q);

async function fpsOver(page, ms) {
  const a = await page.evaluate(() => ({ t: performance.now(), s: window.imulab.status(), f: window.imulab.frames() }));
  await sleep(ms);
  const b = await page.evaluate(() => ({ t: performance.now(), s: window.imulab.status(), f: window.imulab.frames() }));
  const secs = (b.t - a.t) / 1000;
  return {
    appFps: (b.s.frame_count - a.s.frame_count) / secs,
    eguiFps: (b.f - a.f) / secs,
    a: a.s,
    b: b.s,
  };
}

/** Load a recording through `window.imulab.loadBytes`, bytes fetched by the page itself. */
async function loadViaApi(page, url, name) {
  return page.evaluate(async ([u, n]) => {
    const r = await fetch(u);
    if (!r.ok) throw new Error(`fetch ${u}: ${r.status}`);
    window.imulab.loadBytes(n, new Uint8Array(await r.arrayBuffer()));
  }, [url, name]);
}

async function waitForRecording(page, name, samples) {
  return waitFor(
    `status() to show ${name} with ${samples} samples`,
    async () => {
      const s = await status(page);
      return s.file_name === name && s.samples === samples && s.loading_progress == null ? s : null;
    },
    30000,
  );
}

// ---------------------------------------------------------------------------------------------
// Tests

const tests = [];
const test = (name, fn) => tests.push({ name, fn });

test('release .wasm within the 4 MB budget', async () => {
  const wasm = path.join(DIST, 'imulab_web_bg.wasm');
  const bytes = fs.readFileSync(wasm);
  const gz = zlib.gzipSync(bytes, { level: 9 }).length;
  metric('wasm_raw_bytes', bytes.length);
  metric('wasm_gzip_bytes', gz);
  assert(bytes.length <= MAX_WASM_BYTES, `${bytes.length} bytes > ${MAX_WASM_BYTES}`);
});

test('page loads with no console errors, no external requests, first frame in time', async () => {
  const { page, errors, external } = await openApp();
  const firstFrameMs = await waitFor('the first frame (imulab.firstFrameMs())', () =>
    page.evaluate(() => window.imulab.firstFrameMs()), 30000);
  metric('first_frame_ms', firstFrameMs.toFixed(0), 'ms after navigation start');
  await waitForFrames(page);
  await sleep(2000);
  const overlay = await page.evaluate(() => ({
    loading: !!document.getElementById('imulab-loading'),
    errorHidden: document.getElementById('imulab-error').hidden,
    state: document.body.dataset.imulabState || null,
  }));
  await page.close();
  assert(errors.length === 0, `errors on the page:\n  ${errors.join('\n  ')}`);
  assert(external.length === 0, `requests outside 127.0.0.1: ${external.join(', ')}`);
  assert(!overlay.loading, 'the loading text is still on the page');
  assert(overlay.errorHidden && overlay.state !== 'crashed', 'the error overlay is showing');
  assert(firstFrameMs <= FIRST_FRAME_MAX_MS, `first frame after ${firstFrameMs.toFixed(0)} ms > ${FIRST_FRAME_MAX_MS} ms`);
});

test('the canvas is not blank (screenshot)', async () => {
  const { page } = await openApp();
  await waitForFrames(page);
  await sleep(1500);
  fs.mkdirSync(OUT, { recursive: true });
  const shot = path.join(OUT, 'app.png');
  await page.screenshot({ path: shot });
  const png = await page.locator('#imulab-canvas').screenshot();
  await page.close();
  const stats = pixelStats(decodePng(png));
  metric('canvas_luma_std', stats.std.toFixed(1));
  metric('canvas_distinct_colours', stats.distinctColours);
  console.log(`e2e: screenshot ${path.relative(REPO, shot)}`);
  assert(stats.std > 3, `canvas looks blank: luminance std ${stats.std.toFixed(2)}`);
  assert(stats.distinctColours >= 16, `canvas looks blank: ${stats.distinctColours} distinct colours`);
});

test('status() shows the embedded demo playing', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  await sleep(500);
  const a = await status(page);
  await sleep(2500);
  const b = await status(page);
  await page.close();
  console.log(`e2e: demo status ${JSON.stringify({ ...b, warnings: b.warnings.length })}`);
  assert(typeof a.file_name === 'string' && a.file_name.length > 0, `no demo file name: ${a.file_name}`);
  assert(a.samples > 0, `demo has ${a.samples} samples`);
  assert(a.rate_hz > 0, `demo rate_hz ${a.rate_hz}`);
  assert(a.playing && b.playing, 'the demo is not playing');
  assert(a.last_error == null, `last_error: ${a.last_error}`);
  const dt = b.playback_time_secs - a.playback_time_secs;
  // 2.5 s of wall time at the playback speed; allow for slow frames (eframe caps a frame's dt
  // at 0.1 s, so at a few fps playback runs slow) and for a loop back to 0.
  assert(dt > 0.1 * b.playback_speed || b.playback_time_secs < a.playback_time_secs,
    `playback time did not advance: ${a.playback_time_secs} -> ${b.playback_time_secs}`);
  for (const s of [a, b]) {
    assert(Math.abs(qNorm(s.quaternion_wxyz) - 1) < 1e-6, `quaternion not unit: ${s.quaternion_wxyz}`);
  }
  const change = Math.hypot(...a.quaternion_wxyz.map((v, i) => v - b.quaternion_wxyz[i]));
  // The demo starts with a slow rotation: any change beyond rounding noise shows it is moving.
  assert(change > 1e-4, `quaternion did not change while playing: ${a.quaternion_wxyz} -> ${b.quaternion_wxyz}`);
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('frames keep coming while playing the demo (frame rate reported)', async () => {
  const { page } = await openApp();
  await waitForApp(page);
  await sleep(1000);
  const r = await fpsOver(page, 5000);
  await page.close();
  metric('fps_demo', r.appFps.toFixed(1), 'frames/s from status().frame_count over 5 s');
  metric('fps_egui', r.eguiFps.toFixed(1), 'frames/s from imulab.frames()');
  assert(r.b.playing, 'the demo is not playing');
  metric('fps_target', TARGET_FPS, r.appFps >= TARGET_FPS ? 'met' : 'NOT met (see BENCHMARKS.md)');
  assert(r.appFps >= MIN_ANIMATING_FPS, `${r.appFps.toFixed(1)} fps: the app is not animating`);
});

test(`loadBytes loads a recording (${recording.name})`, async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  await loadViaApi(page, recording.url, recording.name);
  const s = await waitForRecording(page, recording.name, recording.samples);
  await page.close();
  assert(s.last_error == null, `last_error: ${s.last_error}`);
  assert(s.rate_hz > 90 && s.rate_hz < 110, `rate_hz ${s.rate_hz}, expected about 100`);
  if (recording.real) assert(Math.abs(s.duration_secs - 135) < 2, `duration ${s.duration_secs} s, expected about 135`);
  assert(Math.abs(qNorm(s.quaternion_wxyz) - 1) < 1e-6, `quaternion not unit: ${s.quaternion_wxyz}`);
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('the file picker loads a file', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  await page.setInputFiles('#imulab-file-input', recording.path);
  await waitForRecording(page, recording.name, recording.samples);
  await page.close();
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('dropping a file on the canvas loads it (drag and drop)', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  // What a user's drop delivers: a DataTransfer holding the File, dispatched as dragover then
  // drop on the canvas (eframe listens there).
  const transfer = await page.evaluateHandle(async ([u, n]) => {
    const r = await fetch(u);
    if (!r.ok) throw new Error(`fetch ${u}: ${r.status}`);
    const dt = new DataTransfer();
    dt.items.add(new File([await r.arrayBuffer()], n, { type: 'text/csv' }));
    return dt;
  }, [recording.url, recording.name]);
  await page.dispatchEvent('canvas', 'dragover', { dataTransfer: transfer });
  await page.dispatchEvent('canvas', 'drop', { dataTransfer: transfer });
  await waitForRecording(page, recording.name, recording.samples);
  await page.close();
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('a garbage file shows an error and the app keeps running', async () => {
  const { page } = await openApp();
  await waitForApp(page);
  const before = await status(page);
  await loadViaApi(page, '/gen/garbage.csv', 'garbage.csv');
  const s = await waitFor('last_error after loading garbage', async () => {
    const st = await status(page);
    return st.last_error ? st : null;
  });
  console.log(`e2e: garbage error: ${s.last_error}`);
  const a = await status(page);
  await sleep(1000);
  const b = await status(page);
  const crashed = await page.evaluate(() => document.body.dataset.imulabState === 'crashed');
  // And a good file still loads afterwards.
  await loadViaApi(page, recording.url, recording.name);
  await waitForRecording(page, recording.name, recording.samples);
  await page.close();
  assert(!crashed, 'the app crashed');
  assert(b.frame_count > a.frame_count, `frame_count stuck at ${a.frame_count}`);
  assert(before.samples === 0 || s.samples > 0, 'the previous recording was dropped');
});

/**
 * The small cases of the malformed-file corpus (the CLI runs the same ones and the big
 * ones in app/tests/cli_malformed.rs): bytes built here, loaded through `loadBytes`.
 */
function malformedCorpus() {
  const text = sphereCloudCsv(400);
  const utf16 = (str, bigEndian, bom) => {
    const out = [];
    if (bom) out.push(...(bigEndian ? [0xfe, 0xff] : [0xff, 0xfe]));
    for (let i = 0; i < str.length; i++) {
      const u = str.charCodeAt(i);
      out.push(...(bigEndian ? [u >> 8, u & 255] : [u & 255, u >> 8]));
    }
    return out;
  };
  const bytes = (str) => [...Buffer.from(str, 'utf8')];
  const gz = [...zlib.gzipSync(Buffer.from(text, 'utf8'))];
  const lines = text.split('\n');
  const mixed = lines.map((l, i) => (i > 0 && i % 5 === 3 ? l.replaceAll(',', ';') : l)).join('\n');
  return [
    { name: 'empty.csv', bytes: [], error: ['empty input'] },
    { name: 'binary.bin', bytes: [...garbage.subarray(0, 4096)], error: ['binary data'] },
    // UTF-16 with a byte-order mark is read (core transcodes it); Excel's "Unicode text" is
    // UTF-16 LE, tab-delimited, CRLF.
    { name: 'utf16le.csv', bytes: utf16(text, false, true), samples: 400 },
    { name: 'utf16be.csv', bytes: utf16(text, true, true), samples: 400 },
    { name: 'utf16le-tabs.csv', bytes: utf16(text.replaceAll(',', '\t').replaceAll('\n', '\r\n'), false, true), samples: 400 },
    { name: 'utf16-nobom.csv', bytes: utf16(text, false, false), error: ['UTF-16', 'no byte-order mark'] },
    { name: 'header-only.csv', bytes: bytes(`${XIO_HEADER}\n`), error: ['no samples could be read'] },
    { name: 'long-line.csv', bytes: bytes(`${'7'.repeat(65537)}\n${text}`), error: ['line 1 is longer than the 65536-byte line limit'] },
    { name: 'truncated-header.csv.gz', bytes: gz.slice(0, 12), error: ['corrupt gzip data'] },
    { name: 'utf8-bom.csv', bytes: [0xef, 0xbb, 0xbf, ...bytes(text)], samples: 400 },
    { name: 'crlf.csv', bytes: bytes(text.replaceAll('\n', '\r\n')), samples: 400 },
    { name: 'mixed.csv', bytes: bytes(mixed), samples: 320, warning: "separated by ';'" },
    { name: 'truncated.csv.gz', bytes: gz.slice(0, Math.floor((gz.length * 2) / 3)), warning: 'gzip stream is truncated' },
  ];
}

test('malformed files through loadBytes: a clear error or what was skipped, never a crash', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  const seen = [];
  for (const c of malformedCorpus()) {
    await page.evaluate(([n, b]) => window.imulab.loadBytes(n, new Uint8Array(b)), [c.name, c.bytes]);
    if (c.error) {
      const s = await waitFor(`${c.name}: last_error`, async () => {
        const st = await status(page);
        return st.last_error && st.last_error.startsWith(`Could not load ${c.name}:`) ? st : null;
      });
      for (const f of c.error) assert(s.last_error.includes(f), `${c.name}: "${f}" not in "${s.last_error}"`);
      assert(!s.last_error.includes('\n'), `${c.name}: more than one line`);
      seen.push(`${c.name}: ${s.last_error}`);
    } else {
      const s = await waitFor(`${c.name} loaded`, async () => {
        const st = await status(page);
        return st.file_name === c.name && st.loading_progress == null && st.samples > 0 ? st : null;
      });
      if (c.samples) assert(s.samples === c.samples, `${c.name}: ${s.samples} samples, expected ${c.samples}`);
      if (c.warning) {
        assert(s.warnings.some((w) => w.includes(c.warning)), `${c.name}: "${c.warning}" not in ${JSON.stringify(s.warnings)}`);
      }
      seen.push(`${c.name}: ${s.samples} samples, ${s.warnings.length} warning(s)${c.warning ? ` (${s.warnings.find((w) => w.includes(c.warning))})` : ''}`);
    }
    const crashed = await page.evaluate(() => document.body.dataset.imulabState === 'crashed');
    assert(!crashed, `the app crashed on ${c.name}`);
  }
  for (const line of seen) console.log(`e2e: malformed: ${line}`);
  const a = await status(page);
  await sleep(500);
  const b = await status(page);
  await page.close();
  assert(b.frame_count > a.frame_count, 'the app stopped drawing');
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('?data=URL loads a recording at start', async () => {
  const { page, errors } = await openApp(`?data=${recording.url.slice(1)}`);
  await waitForRecording(page, recording.name, recording.samples);
  await page.close();
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('?data= with a missing file shows a notice and keeps the app running', async () => {
  const { page } = await openApp('?data=gen/does-not-exist.csv');
  await waitForApp(page);
  const notice = await waitFor('the notice', () => page.evaluate(() => {
    const el = document.getElementById('imulab-notice');
    return el && !el.hidden ? el.textContent : null;
  }));
  const a = await status(page);
  await sleep(800);
  const b = await status(page);
  await page.close();
  assert(/404/.test(notice), `notice does not say 404: ${notice}`);
  assert(b.frame_count > a.frame_count, 'the app stopped drawing');
});

test('parse speed in the browser (benchParse)', async () => {
  const { page } = await openApp();
  const bench = async (url) => page.evaluate(async (u) => {
    const r = await fetch(u);
    return window.imulab.benchParse(new Uint8Array(await r.arrayBuffer()));
  }, url);
  const big = await bench('/gen/bench_xio.csv');
  metric('browser_parse_rows_per_sec', Math.round(big.rows_per_sec),
    `median of ${big.iterations} parses of ${big.rows} generated x-io rows (${(big.bytes / 1e6).toFixed(1)} MB), best ${Math.round(big.best_rows_per_sec)}`);
  let real = null;
  if (recording.real) {
    real = await bench(recording.url);
    metric('browser_parse_rows_per_sec_real', Math.round(real.rows_per_sec),
      `median of ${real.iterations} parses of ${recording.name} (${real.rows} rows)`);
  }
  await page.close();
  assert(big.rows === BENCH_ROWS, `parsed ${big.rows} rows, expected ${BENCH_ROWS}`);
  if (real) assert(real.rows === recording.samples, `parsed ${real.rows} rows of ${recording.name}`);
  // Judged on the best parse: the median moves with whatever else the 2 shared cores run.
  assert(big.best_rows_per_sec >= MIN_BROWSER_PARSE_ROWS_PER_SEC,
    `best ${Math.round(big.best_rows_per_sec)} rows/s < ${MIN_BROWSER_PARSE_ROWS_PER_SEC} (half of native 2 M rows/s)`);
});

for (const mode of ['Calibrate', 'Learn']) {
  test(`the ${mode} mode runs in the browser (screenshot, frames, no errors)`, async () => {
    const { page, errors } = await openApp();
    await waitForApp(page);
    await page.evaluate((m) => window.imulab.setMode(m), mode);
    await waitFor(`status().mode to be ${mode}`, async () => (await status(page)).mode === mode);
    // Calibrate fits the demo on entering; Learn opens its first tab. Give it a moment.
    await sleep(2500);
    const r = await fpsOver(page, 3000);
    const png = await page.screenshot({ path: path.join(OUT, `mode_${mode.toLowerCase()}.png`) });
    const st = await status(page);
    await page.evaluate(() => window.imulab.setMode('Orientation'));
    await page.close();
    metric(`fps_${mode.toLowerCase()}`, r.appFps.toFixed(1), `frames/s in the ${mode} mode`);
    const stats = pixelStats(decodePng(png));
    assert(stats.distinctColours >= 16, `the ${mode} screenshot looks blank (${stats.distinctColours} colours)`);
    assert(r.appFps >= MIN_ANIMATING_FPS, `${r.appFps.toFixed(1)} fps in ${mode}`);
    assert(st.last_error == null, `last_error: ${st.last_error}`);
    assert(errors.length === 0, `errors: ${errors.join('; ')}`);
  });
}

test('a 50,000-point magnetometer cloud plays (frame rate reported)', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  await loadViaApi(page, '/gen/cloud_50k.csv', 'cloud_50k.csv');
  await waitForRecording(page, 'cloud_50k.csv', CLOUD_ROWS);
  await page.evaluate(() => window.imulab.play());
  await sleep(1500);
  const r = await fpsOver(page, 5000);
  await page.close();
  metric('fps_cloud_50k', r.appFps.toFixed(1), `frames/s playing a recording with ${CLOUD_ROWS} magnetometer points`);
  assert(r.appFps >= MIN_ANIMATING_FPS, `${r.appFps.toFixed(1)} fps with a 50k cloud`);
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('live calibration refit speed in the browser (benchRefit)', async () => {
  const { page } = await openApp();
  await waitForApp(page);
  const r = await page.evaluate(() => window.imulab.benchRefit());
  await page.close();
  metric('browser_live_refit_ms', r.mean_ms.toFixed(3),
    `mean of ${r.iterations} push + refit of a ${r.readings}-reading live buffer (median ${r.median_ms.toFixed(3)} ms, best ${r.best_ms.toFixed(3)} ms; target <= 0.5 ms)`);
  assert(r.readings >= 150, `the buffer holds only ${r.readings} readings`);
  // The demo's hard iron is known (core sim demo_config); the live fit must find it.
  const err = Math.hypot(...r.hard_iron_ut.map((v, i) => v - r.true_hard_iron_ut[i]));
  metric('browser_live_refit_hard_iron_error_ut', err.toFixed(2), `vs truth ${r.true_hard_iron_ut.map((v) => v.toFixed(1))}`);
  assert(err < 0.05 * r.field_strength_ut, `hard iron ${r.hard_iron_ut} vs truth ${r.true_hard_iron_ut}`);
});

test('filter speed in the browser (benchFilters)', async () => {
  const { page } = await openApp();
  await waitForApp(page);
  const rows = await page.evaluate(() => window.imulab.benchFilters());
  await page.close();
  assert(rows.length >= 1, 'no filter was timed');
  for (const r of rows) {
    metric(`browser_filter_${r.name}_samples_per_sec`, (r.samples_per_sec / 1e6).toFixed(2) + 'M',
      `${r.ns_per_sample.toFixed(1)} ns/sample over ${r.samples} samples of the demo (9D where it can); final error ${r.final_error_deg.toFixed(2)} deg vs the simulator's truth`);
    assert(Number.isFinite(r.final_error_deg), `${r.name}: no finite orientation`);
  }
  // Accuracy is tested natively (core's filter tests, cli_fuse); here the final error is
  // reported beside the speed as a check that the timed loop really filtered.
});

// ---------------------------------------------------------------------------------------------
// Layouts: every mode at a phone, a tablet, a laptop and a desktop viewport. The app's layout
// report (window.imulab.layoutReport(): panels outside the window or over each other, text
// outside the window, cut at the side of its panel or over other text) must list no problem.
// Every screenshot goes to out/screens and, paletted to keep it small, to the docs' pictures
// (docs/screens/MODE-WxH.png, referenced in README).

const LAYOUT_VIEWPORTS = [[390, 844], [768, 1024], [1366, 768], [1920, 1080]];
const DOCS_VIEWPORTS = ['390x844', '768x1024', '1366x768', '1920x1080'];
const LAYOUT_MODES = ['Orientation', 'Calibrate', 'Learn'];
const SCREENS = path.join(REPO, 'docs', 'screens');
const layoutPages = new Map();

/**
 * The page for a viewport (one per viewport, shared by its modes; opened again if a failed test
 * closed it), the demo paused at 20 s.
 */
async function layoutPage(width, height) {
  const key = `${width}x${height}`;
  if (!layoutPages.has(key) || layoutPages.get(key).page.isClosed()) {
    const app = await openApp();
    await app.page.setViewportSize({ width, height });
    await waitForApp(app.page);
    await waitFor('the demo', async () => (await status(app.page)).samples > 0, 30000);
    await app.page.evaluate(() => { window.imulab.pause(); window.imulab.seek(20); });
    layoutPages.set(key, app);
  }
  return layoutPages.get(key);
}

/** A layout report of a frame drawn after this call. */
async function freshLayoutReport(page) {
  const after = (await status(page)).frame_count;
  await page.evaluate(() => window.imulab.layoutReport());
  return waitFor('a layout report', async () => {
    const r = await page.evaluate(() => window.imulab.layoutReport());
    return r && r.frame > after ? r : null;
  }, 20000);
}

for (const [width, height] of LAYOUT_VIEWPORTS) {
  for (const mode of LAYOUT_MODES) {
    test(`layout: ${mode} at ${width}x${height}, nothing outside the window or cut (screenshot)`, async () => {
      const { page, errors } = await layoutPage(width, height);
      await page.evaluate((m) => window.imulab.setMode(m), mode);
      await waitFor(`the ${mode} mode`, async () => (await status(page)).mode === mode, 10000);
      // Let the mode settle: fits finish, panels take their sizes.
      await sleep(2500);
      const report = await freshLayoutReport(page);
      const name = `${mode}-${width}x${height}.png`;
      const shot = await page.screenshot();
      fs.mkdirSync(path.join(OUT, 'screens'), { recursive: true });
      fs.writeFileSync(path.join(OUT, 'screens', name), shot);
      if (DOCS_VIEWPORTS.includes(`${width}x${height}`)) {
        const small = paletted(shot);
        fs.mkdirSync(SCREENS, { recursive: true });
        fs.writeFileSync(path.join(SCREENS, name), small);
        metric(`screen_${mode}_${width}x${height}_png_bytes`, small.length);
      }
      if (mode === LAYOUT_MODES[LAYOUT_MODES.length - 1]) {
        await page.close();
        layoutPages.delete(`${width}x${height}`);
      }
      assert(report.window[2] === width && report.window[3] === height,
        `the report's window ${report.window} is not the viewport ${width}x${height}`);
      const problems = report.problems.map((p) => `${p.what} at [${p.rect.map((v) => v.toFixed(0))}]`);
      assert(problems.length === 0, `${problems.length} layout problems:\n${problems.join('\n')}`);
      assert(errors.length === 0, `page errors: ${errors.join('; ')}`);
    });
  }
}

// ---------------------------------------------------------------------------------------------
// Live devices: a WebSocket server, a mocked Web Serial port, mocked DeviceMotion
// events, the simulated device at 1 kHz.

// The embedded demo recording, from the simulator with known truth: core `sim::demo_config()`
// (hard iron (12, -8, 25) µT, field 49 µT, 50 Hz, 60 s). Streamed as MotionCal `Raw:` lines.
const DEMO_HARD_IRON_UT = [12, -8, 25];
const DEMO_FIELD_UT = 49;
const DEMO_RAW_LINES = (() => {
  const text = zlib.gunzipSync(fs.readFileSync(path.join(REPO, 'assets', 'demo.csv.gz'))).toString('utf8');
  const rows = text.trim().split('\n').slice(1).map((l) => l.split(',').map(Number));
  // Raw: counts as the Adafruit/PJRC sketches print them: 1/8192 g, 1/16 deg/s, 0.1 uT.
  return rows.map((r) => {
    const c = (v, k) => Math.max(-32768, Math.min(32767, Math.round(v * k)));
    return `Raw:${c(r[4], 8192)},${c(r[5], 8192)},${c(r[6], 8192)},${c(r[1], 16)},${c(r[2], 16)},${c(r[3], 16)},${c(r[7], 10)},${c(r[8], 10)},${c(r[9], 10)}\n`;
  });
})();

/** An unmasked server-to-client WebSocket frame (RFC 6455 5.2): opcode 1 text, 2 binary. */
function wsFrame(payload, opcode = 1) {
  const n = payload.length;
  const head = n < 126 ? Buffer.from([0x80 | opcode, n])
    : n < 65536 ? Buffer.from([0x80 | opcode, 126, n >> 8, n & 255])
      : Buffer.concat([Buffer.from([0x80 | opcode, 127, 0, 0, 0, 0]), Buffer.from([n >>> 24, (n >> 16) & 255, (n >> 8) & 255, n & 255])]);
  return Buffer.concat([head, payload]);
}

/**
 * A WebSocket server on 127.0.0.1 (a raw RFC 6455 handshake with node's http and crypto): each
 * client gets `lines` streamed, `perMessage` lines a message every `everyMs`, alternating text
 * and binary messages, looping (a device that keeps tumbling).
 */
async function startWsServer(lines, perMessage, everyMs) {
  const clients = new Set();
  const server = http.createServer((req, res) => { res.writeHead(426); res.end(); });
  server.on('upgrade', (req, socket) => {
    const accept = crypto.createHash('sha1')
      .update(`${req.headers['sec-websocket-key']}258EAFA5-E914-47DA-95CA-C5AB0DC85B11`).digest('base64');
    socket.write(`HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: ${accept}\r\n\r\n`);
    socket.on('error', () => {});
    let i = 0;
    let k = 0;
    const timer = setInterval(() => {
      const batch = [];
      for (let j = 0; j < perMessage; j++) batch.push(lines[i++ % lines.length]);
      socket.write(wsFrame(Buffer.from(batch.join('')), (k++ % 2) + 1));
    }, everyMs);
    clients.add({ socket, timer });
    socket.on('close', () => clearInterval(timer));
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  return {
    url: `ws://127.0.0.1:${server.address().port}/imu`,
    close: () => {
      for (const c of clients) { clearInterval(c.timer); c.socket.destroy(); }
      server.close();
    },
  };
}

const liveStatus = async (page) => (await status(page)).live;

/** Wait until the live calibration is within 5 % of the field of the demo's hard iron. */
async function waitForDemoHardIron(page, what) {
  let last = null;
  try {
    return await waitFor(`${what}: the live calibration to find the demo's hard iron ${DEMO_HARD_IRON_UT}`, async () => {
      const live = await liveStatus(page);
      last = live;
      if (!live || !live.hard_iron_ut) return null;
      const err = Math.hypot(...live.hard_iron_ut.map((v, i) => v - DEMO_HARD_IRON_UT[i]));
      return err < 0.05 * DEMO_FIELD_UT ? { live, err } : null;
    }, 60000, 250);
  } catch (err) {
    throw new Error(`${err.message}; live status: ${JSON.stringify(last)}`);
  }
}

test('live: WebSocket source streams Raw: lines, the cloud fills, calibration converges', async () => {
  // The demo's 3000 lines at 10x real time (500 lines/s): 6 s.
  const ws = await startWsServer(DEMO_RAW_LINES, 25, 50);
  try {
    const { page, errors } = await openApp();
    await waitForApp(page);
    const avail = await page.evaluate(() => 'WebSocket' in window);
    assert(avail, 'no WebSocket in this browser');
    await page.evaluate((url) => window.imulab.connect({ kind: 'websocket', url }), ws.url);
    const { live, err } = await waitForDemoHardIron(page, 'WebSocket');
    metric('live_ws_hard_iron_error_ut', err.toFixed(2), `vs truth ${DEMO_HARD_IRON_UT} after ${live.samples} samples`);
    const s = await status(page);
    await page.close();
    console.log(`e2e: live ws status ${JSON.stringify(live)}`);
    assert(live.source.startsWith('WebSocket ws://127.0.0.1'), `source ${live.source}`);
    assert(live.state.state === 'streaming', `state ${JSON.stringify(live.state)}`);
    assert(live.samples > 100, `samples ${live.samples}`);
    assert(live.buffer_points >= 100, `the point cloud has only ${live.buffer_points} points`);
    assert(live.unknown_lines === 0, `${live.unknown_lines} lines not understood`);
    assert(live.fit_error_percent < 10, `fit error ${live.fit_error_percent} %`);
    assert(s.last_error == null, `last_error: ${s.last_error}`);
    assert(errors.length === 0, `errors: ${errors.join('; ')}`);
  } finally {
    ws.close();
  }
});

test('live: a WebSocket that cannot connect says so, and a bad URL is an error', async () => {
  const { page } = await openApp();
  await waitForApp(page);
  // A port nobody listens on.
  const free = await new Promise((resolve) => {
    const srv = http.createServer();
    srv.listen(0, '127.0.0.1', () => { const { port } = srv.address(); srv.close(() => resolve(port)); });
  });
  await page.evaluate((url) => window.imulab.connect({ kind: 'websocket', url }), `ws://127.0.0.1:${free}/`);
  const live = await waitFor('the WebSocket to report it cannot connect', async () => {
    const l = await liveStatus(page);
    return l && l.state.state === 'disconnected' ? l : null;
  });
  await page.evaluate(() => window.imulab.connect({ kind: 'websocket', url: 'http://example.invalid/' }));
  const s = await waitFor('last_error for a non-ws URL', async () => {
    const st = await status(page);
    return st.last_error ? st : null;
  });
  const thrown = await page.evaluate(() => {
    try { window.imulab.connect({ kind: 'carrier pigeon' }); return null; } catch (e) { return String(e); }
  });
  await page.close();
  assert(/cannot connect/.test(live.state.reason), `reason: ${live.state.reason}`);
  assert(/ws:\/\//.test(s.last_error), `last_error: ${s.last_error}`);
  assert(thrown && /unknown kind/.test(thrown), `connect with a bad kind: ${thrown}`);
});

/**
 * A fake `navigator.serial` (installed before the page's scripts): one port whose readable
 * stream delivers `lines` (10 lines every 20 ms, looping) and whose writable stream plays the
 * Adafruit calibration sketch: it collects bytes, finds MotionCal's 68-byte packet (header
 * 117 84, 16 little-endian float32, CRC-16 0xA001 reflected, initial 0xFFFF, over bytes 0..65,
 * stored little-endian in 66..67), and answers with `Cal1:`/`Cal2:` lines. `window.__fakeSerial`
 * records what happened; `window.__fakeSerial.unplug()` unplugs the device.
 */
function fakeSerialInit(lines) {
  const enc = new TextEncoder();
  const log = { requested: 0, getPorts: 0, opens: 0, opened: null, closed: false, written: 0, packets: [], badPackets: 0, echoes: 0 };
  window.__fakeSerial = log;
  let controller = null;
  let timer = null;
  const echo = [];
  let rx = [];
  const crc16 = (bytes) => {
    let crc = 0xffff;
    for (const b of bytes) {
      crc ^= b;
      for (let i = 0; i < 8; i++) crc = crc & 1 ? (crc >>> 1) ^ 0xa001 : crc >>> 1;
    }
    return crc;
  };
  const onBytes = (chunk) => {
    log.written += chunk.length;
    rx.push(...chunk);
    for (;;) {
      const start = rx.findIndex((b, i) => b === 117 && rx[i + 1] === 84);
      if (start < 0 || rx.length - start < 68) return;
      const p = rx.slice(start, start + 68);
      const crcOk = crc16(p.slice(0, 66)) === (p[66] | (p[67] << 8));
      if (!crcOk) { log.badPackets++; rx = rx.slice(start + 2); continue; }
      rx = rx.slice(start + 68);
      const f = new Float32Array(new Uint8Array(p.slice(2, 66)).buffer);
      const v = Array.from(f);
      log.packets.push({ bytes: p, floats: v });
      // The sketch's echo: offsets and field, then the symmetric soft iron row by row.
      const soft = [v[10], v[13], v[14], v[13], v[11], v[15], v[14], v[15], v[12]];
      echo.push(`Cal1:${v.slice(0, 10).map((x) => x.toFixed(3)).join(',')}\n`);
      echo.push(`Cal2:${soft.map((x) => x.toFixed(4)).join(',')}\n`);
      log.echoes++;
    }
  };
  const port = {
    ondisconnect: null,
    readable: null,
    writable: null,
    getInfo: () => ({ usbVendorId: 0x16c0, usbProductId: 0x0483 }),
    async open(options) {
      log.opened = options;
      log.opens++;
      log.closed = false;
      let i = 0;
      this.readable = new ReadableStream({
        start(c) { controller = c; },
        cancel() { clearInterval(timer); },
      });
      timer = setInterval(() => {
        try {
          let text = echo.splice(0).join('');
          for (let k = 0; k < 10; k++) text += lines[i++ % lines.length];
          controller.enqueue(enc.encode(text));
        } catch { clearInterval(timer); }
      }, 20);
      this.writable = new WritableStream({ write(chunk) { onBytes(Array.from(chunk)); } });
    },
    async close() { log.closed = true; clearInterval(timer); },
  };
  log.unplug = () => {
    clearInterval(timer);
    controller.error(new DOMException('The device has been lost.', 'NetworkError'));
    if (port.ondisconnect) port.ondisconnect(new Event('disconnect'));
  };
  Object.defineProperty(navigator, 'serial', {
    configurable: true,
    value: {
      requestPort: async () => { log.requested++; return port; },
      getPorts: async () => { log.getPorts++; return [port]; },
      addEventListener() {},
      removeEventListener() {},
    },
  });
}

test('live: Web Serial (mocked port): samples arrive, Send Cal reaches the device, unplug', async () => {
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (err) => errors.push(`pageerror: ${err.message}`));
  await page.addInitScript(fakeSerialInit, DEMO_RAW_LINES);
  await page.goto(BASE, { waitUntil: 'load' });
  await waitFor('window.imulab', () => page.evaluate(() => typeof window.imulab === 'object'), 30000);
  await waitForApp(page);
  await page.evaluate(() => window.imulab.connect({ kind: 'web_serial', baud: 115200 }));
  const { live, err } = await waitForDemoHardIron(page, 'Web Serial');
  const opened = await page.evaluate(() => window.__fakeSerial.opened);
  assert(opened && opened.baudRate === 115200, `port opened with ${JSON.stringify(opened)}`);
  assert(live.source.includes('Web Serial'), `source ${live.source}`);
  assert(live.state.state === 'streaming', `state ${JSON.stringify(live.state)}`);
  metric('live_web_serial_hard_iron_error_ut', err.toFixed(2), `after ${live.samples} samples`);

  if ('send_cal' in live) {
    await page.evaluate(() => window.imulab.sendCal());
    const sent = await waitFor('the fake device to receive a Send Cal packet', () =>
      page.evaluate(() => (window.__fakeSerial.packets.length || window.__fakeSerial.badPackets ? window.__fakeSerial : null)), 10000);
    const sc = await liveStatus(page);
    assert(sent.badPackets === 0, `${sent.badPackets} packets with a bad CRC`);
    const p = sent.packets[0];
    assert(p.bytes.length === 68 && p.bytes[0] === 117 && p.bytes[1] === 84, 'not a MotionCal packet');
    // Floats 6..8: the hard iron; 9: the field strength; 10..15 the soft iron (diagonal, then 01 02 12).
    const sentHard = p.floats.slice(6, 9);
    console.log(`e2e: Send Cal packet floats ${p.floats.map((v) => v.toFixed(3)).join(',')}`);
    const hardErr = Math.hypot(...sentHard.map((v, i) => v - sc.hard_iron_ut[i]));
    assert(hardErr < 0.5, `sent hard iron ${sentHard} vs the live calibration's ${sc.hard_iron_ut}`);
    assert(Math.hypot(...sentHard.map((v, i) => v - DEMO_HARD_IRON_UT[i])) < 0.05 * DEMO_FIELD_UT, `sent hard iron ${sentHard} vs truth`);
    const confirmed = await waitFor('status().live.send_cal to say confirmed', async () => {
      const text = JSON.stringify((await liveStatus(page)).send_cal).toLowerCase();
      return text.includes('confirmed') && !/not.confirmed|unconfirmed/.test(text) ? text : null;
    }, 10000);
    console.log(`e2e: send_cal ${confirmed}`);
  } else {
    console.log('e2e: notice: status().live has no send_cal field yet: Send Cal not checked');
  }

  await page.evaluate(() => window.__fakeSerial.unplug());
  const gone = await waitFor('the unplug to show', async () => {
    const l = await liveStatus(page);
    return l.state.state === 'disconnected' ? l : null;
  }, 10000);
  const closed = await waitFor('the port to be closed', () => page.evaluate(() => window.__fakeSerial.closed), 5000);
  assert(gone.state.reason === 'device unplugged', `reason: ${gone.state.reason}`);
  assert(gone.samples >= live.samples, 'samples were lost');
  assert(closed, 'the port was not closed');

  // Reconnect (the device plugged back in): the port granted before, from getPorts(), reopened
  // without a new permission prompt (requestPort is not called again); samples carry on.
  await page.evaluate(() => window.imulab.reconnect());
  const back = await waitFor('the reconnect to stream again', async () => {
    const l = await liveStatus(page);
    return l.state.state === 'streaming' && l.samples > gone.samples + 50 ? l : null;
  }, 10000);
  const fake = await page.evaluate(() => { const f = window.__fakeSerial; return { requested: f.requested, getPorts: f.getPorts, opens: f.opens, opened: f.opened }; });
  await page.close();
  console.log(`e2e: reconnect: requestPort ${fake.requested}, getPorts ${fake.getPorts}, opens ${fake.opens}, samples ${gone.samples} -> ${back.samples}`);
  assert(fake.requested === 1, `requestPort called ${fake.requested} times (a new prompt on reconnect)`);
  assert(fake.getPorts >= 1 && fake.opens === 2, `getPorts ${fake.getPorts}, opens ${fake.opens}`);
  assert(fake.opened && fake.opened.baudRate === 115200, `reopened with ${JSON.stringify(fake.opened)}`);
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('live: device sensors (mocked DeviceMotion): samples arrive in the right frame and units', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  assert(await page.evaluate(() => 'DeviceMotionEvent' in window), 'no DeviceMotionEvent');
  await page.evaluate(() => window.imulab.connect({ kind: 'device_sensors' }));
  // A phone held upright (W3C device y axis up: accelerationIncludingGravity (0, 9.81, 0)),
  // turning about that vertical axis at 45 deg/s (rotationRate.gamma is about y), 100 Hz.
  await page.evaluate(() => {
    window.__motion = setInterval(() => {
      window.dispatchEvent(new DeviceMotionEvent('devicemotion', {
        acceleration: { x: 0, y: 0, z: 0 },
        accelerationIncludingGravity: { x: 0, y: 9.81, z: 0 },
        rotationRate: { alpha: 0, beta: 0, gamma: 45 },
        interval: 10,
      }));
    }, 10);
  });
  const first = await waitFor('motion samples to arrive', async () => {
    const l = await liveStatus(page);
    return l && l.samples > 50 ? l : null;
  });
  // Let the filter settle its tilt, then measure the turn over two seconds.
  await sleep(2000);
  const t0 = Date.now();
  const a = await liveStatus(page);
  await sleep(2000);
  const b = await liveStatus(page);
  const secs = (Date.now() - t0) / 1000;
  await page.evaluate(() => clearInterval(window.__motion));
  const s = await status(page);
  await page.close();
  console.log(`e2e: live sensors status ${JSON.stringify(b)}`);
  // Rotate body y by q = earth_from_body (NED): upright means body y points up, (0, 0, -1).
  const rotate = ([w, x, y, z], v) => {
    const [vx, vy, vz] = v;
    const tx = 2 * (y * vz - z * vy); const ty = 2 * (z * vx - x * vz); const tz = 2 * (x * vy - y * vx);
    return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)];
  };
  const up = rotate(b.quaternion_wxyz, [0, 1, 0]);
  const tiltDeg = (Math.acos(Math.max(-1, Math.min(1, -up[2]))) * 180) / Math.PI;
  // Angle of the rotation between the two orientations: the turn about the vertical.
  const dot = Math.abs(a.quaternion_wxyz.reduce((acc, v, i) => acc + v * b.quaternion_wxyz[i], 0));
  const turnDeg = (2 * Math.acos(Math.min(1, dot)) * 180) / Math.PI;
  const wantDeg = 45 * secs;
  metric('live_sensors_turn_deg', turnDeg.toFixed(1), `over ${secs.toFixed(2)} s at 45 deg/s (expected ${wantDeg.toFixed(1)})`);
  metric('live_sensors_tilt_error_deg', tiltDeg.toFixed(1), 'body y from up');
  assert(first.source.includes("device's sensors"), `source ${first.source}`);
  assert(b.state.state === 'streaming', `state ${JSON.stringify(b.state)}`);
  assert(b.unknown_lines === 0, `${b.unknown_lines} lines not understood`);
  assert(tiltDeg < 10, `body y is ${tiltDeg.toFixed(1)} deg from up: the accelerometer frame or sign is wrong`);
  // deg/s read as rad/s would turn 57 times faster; wrong axis would tilt instead of turn.
  assert(Math.abs(turnDeg - wantDeg) < 0.25 * wantDeg, `turned ${turnDeg.toFixed(1)} deg, expected ${wantDeg.toFixed(1)}`);
  assert(s.last_error == null, `last_error: ${s.last_error}`);
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

test('live: the simulated device at 1 kHz keeps up (frame rate reported)', async () => {
  const { page, errors } = await openApp();
  await waitForApp(page);
  await page.evaluate(() => window.imulab.connect({ kind: 'sim', rate_hz: 1000 }));
  await waitFor('the 1 kHz sim to stream', async () => {
    const l = await liveStatus(page);
    return l && l.samples > 1000 ? l : null;
  });
  await sleep(1000);
  const r = await fpsOver(page, 5000);
  const secs = 5;
  const a = r.a.live;
  const b = r.b.live;
  await page.close();
  const perSec = (b.samples - a.samples) / secs;
  metric('fps_live_sim_1khz', r.appFps.toFixed(1), `frames/s while the simulated device streams 1000 Hz Raw: lines (target ${TARGET_FPS})`);
  metric('live_sim_1khz_samples_per_sec', perSec.toFixed(0), `measured rate_hz ${b.rate_hz && b.rate_hz.toFixed(0)}`);
  assert(r.appFps >= MIN_ANIMATING_FPS, `${r.appFps.toFixed(1)} fps with a 1 kHz stream`);
  // No backlog: what arrives per second of wall time is the device's rate (the sim generates
  // by elapsed time, so a pipeline that fell behind would show fewer).
  assert(perSec > 900 && perSec < 1100, `${perSec.toFixed(0)} samples/s arrived from a 1 kHz device`);
  assert(b.unknown_lines === 0, `${b.unknown_lines} lines not understood`);
  assert(errors.length === 0, `errors: ${errors.join('; ')}`);
});

// Before the last test: it kills its page's app too.
test('live: a recording survives a reload (restore prompt), and a panic offers it for download', async () => {
  const RATE = 200;
  const { page, errors } = await openApp();
  await waitForApp(page);
  const s0 = await waitFor('the journal check', async () => {
    const s = await status(page);
    return s.restore == null || s.restore.state !== 'checking' ? s : null;
  });
  assert(s0.restore == null, `a journal before any recording: ${JSON.stringify(s0.restore)}`);
  await page.evaluate((r) => window.imulab.connect({ kind: 'sim', rate_hz: r }), RATE);
  await waitFor('the sim to stream', async () => {
    const l = await liveStatus(page);
    return l && l.samples > 50 ? l : null;
  });
  await page.evaluate(() => window.imulab.startRecording());
  await waitFor('the journal to have samples', async () => {
    const l = await liveStatus(page);
    return l && l.journal_samples > 0 ? l : null;
  });
  await sleep(2500);
  // What was recorded and what IndexedDB had committed right before the tab goes away.
  const before = await page.evaluate(() => ({
    live: window.imulab.status().live,
    journal: window.imulabJournal.stats(),
    now: performance.now(),
  }));
  assert(before.live.journal_error == null, `journal error: ${before.live.journal_error}`);
  assert(before.journal.errors === 0, `IndexedDB errors: ${before.journal.lastError}`);
  await page.reload({ waitUntil: 'load' });
  await waitFor('window.imulab after the reload', () => page.evaluate(() => typeof window.imulab === 'object'), 30000);
  await waitForApp(page);
  const offered = await waitFor('the restore prompt (status().restore.state "offered")', async () => {
    const r = (await status(page)).restore;
    return r && r.state === 'offered' ? r : null;
  });
  fs.mkdirSync(OUT, { recursive: true });
  await page.screenshot({ path: path.join(OUT, 'restore-prompt.png') });
  const lostSecs = (before.live.recording_samples - offered.samples) / RATE;
  metric('restore_recorded_before_reload', before.live.recording_samples, 'samples');
  metric('restore_commit_age_ms', (before.now - before.journal.lastCommitMs).toFixed(0), `ms since IndexedDB last committed a chunk (${before.journal.writes} writes handed over, ${before.journal.committed} committed)`);
  metric('restore_journaled_found', offered.samples, 'samples');
  metric('restore_lost_secs', lostSecs.toFixed(3), `s at ${RATE} Hz (recorded at the last status() before the reload minus found after it; bound 1 s)`);
  assert(offered.source.includes('Simulated device'), `source: ${offered.source}`);
  assert(offered.samples >= before.journal.committed_meta.samples, `found ${offered.samples} < committed ${before.journal.committed_meta.samples}`);
  assert(lostSecs <= 1.0, `lost ${lostSecs.toFixed(2)} s of the recording`);
  assert(offered.duration_secs > 1.0, `duration ${offered.duration_secs}`);

  await page.evaluate(() => window.imulab.restore());
  const restored = await waitFor('the journal restored as the recording', async () => {
    const s = await status(page);
    return s.restore && s.restore.state === 'restored' && s.file_name === s.restore.name && s.loading_progress == null ? s : null;
  });
  assert(restored.samples === offered.samples, `restored ${restored.samples} samples, offered ${offered.samples}`);
  assert(restored.samples >= before.journal.committed_meta.samples, `restored ${restored.samples} < journaled ${before.journal.committed_meta.samples}`);
  assert(Math.abs(restored.duration_secs - offered.duration_secs) < 0.05, `duration ${restored.duration_secs} vs ${offered.duration_secs}`);
  assert(restored.last_error == null, `last_error: ${restored.last_error}`);
  assert(restored.warnings.length === 0, `warnings: ${restored.warnings.join('; ')}`);
  await page.evaluate(() => window.imulabJournal.settled());
  const left = await page.evaluate(() => window.imulabJournal.state());
  assert(left === 'none', `journal state after restoring: ${left}`);
  await page.evaluate(() => window.imulab.play());
  await waitFor('the restored recording to play', async () => (await status(page)).playback_time_secs > 0.2);

  // Record again, then panic: the overlay offers what was journaled, served by the JS shim.
  await page.evaluate((r) => window.imulab.connect({ kind: 'sim', rate_hz: r }), RATE);
  await page.evaluate(() => window.imulab.startRecording());
  const journaled = await waitFor('the second journal', async () => {
    const l = await liveStatus(page);
    return l && l.journal_samples > RATE ? l.journal_samples : null;
  });
  // The live calibration, once accepted, is the calibration in force the app hands to the shim.
  await waitFor('the live calibration', async () => {
    const l = await liveStatus(page);
    return l && l.hard_iron_ut ? l : null;
  }, 60000);
  const errorsBeforePanic = errors.slice();
  // The status and the panic in one task: no frame (no refit) between them.
  const fitted = await page.evaluate(() => {
    const live = window.imulab.status().live;
    try {
      window.imulab._testPanic();
    } catch (err) {
      // Expected: the panic reaches JS as an exception.
    }
    return live;
  });
  const link = await waitFor('a download link in the error overlay', () => page.evaluate(() => {
    const a = document.querySelector('#imulab-error a#imulab-download-recording');
    return a ? { href: a.href, name: a.download, text: a.textContent } : null;
  }), 10000);
  const file = await page.evaluate(async (href) => (await (await fetch(href)).text()), link.href);
  const rows = file.split('\n').filter((l) => /^[0-9]/.test(l)).length;
  const calHref = await page.evaluate(() => {
    const a = document.querySelector('#imulab-error a#imulab-download-calibration');
    return a ? a.href : null;
  });
  const cal = calHref ? JSON.parse(await page.evaluate(async (href) => (await (await fetch(href)).text()), calHref)) : null;
  await page.screenshot({ path: path.join(OUT, 'panic-download.png') });
  metric('panic_download_rows', rows, `samples in the recording offered after the panic (${journaled} journaled before it)`);
  await page.evaluate(async () => {
    window.imulabJournal.clear();
    await window.imulabJournal.settled();
  });
  await page.close();
  assert(link.name.endsWith('.csv'), `download name ${link.name}`);
  assert(file.startsWith('Time (s),'), `the download's line 1 is not the x-io header: ${file.slice(0, 80)}`);
  assert(rows >= journaled, `${rows} rows downloaded, ${journaled} journaled`);
  assert(cal, 'no calibration download in the overlay');
  const calErr = Math.max(...cal.hard_iron_ut.map((h, i) => Math.abs(h - fitted.hard_iron_ut[i])));
  assert(calErr < 5, `downloaded hard iron ${cal.hard_iron_ut} vs live ${fitted.hard_iron_ut}`);
  assert(errorsBeforePanic.length === 0, `errors: ${errorsBeforePanic.join('; ')}`);
});

// Last: it kills the page's app.
test('a panic shows the readable error overlay', async () => {
  const { page } = await openApp();
  await waitForFrames(page);
  const thrown = await page.evaluate(() => {
    try {
      window.imulab._testPanic();
      return null;
    } catch (err) {
      return String(err);
    }
  });
  const overlay = await waitFor('the error overlay', () => page.evaluate(() => {
    const el = document.getElementById('imulab-error');
    return el && !el.hidden ? { text: el.innerText, state: document.body.dataset.imulabState } : null;
  }), 5000);
  fs.mkdirSync(OUT, { recursive: true });
  await page.screenshot({ path: path.join(OUT, 'panic.png') });
  await page.close();
  assert(thrown !== null, 'the panic did not reach JS as an exception');
  assert(overlay.text.includes('deliberate test panic'), `overlay text: ${overlay.text}`);
  assert(/reload/i.test(overlay.text), 'the overlay has no hint to reload');
  assert(overlay.state === 'crashed', 'body[data-imulab-state] is not "crashed"');
});

// A recording made by `imulab record` opens in pandas as it is: line 1 the header, numbers in
// every column, the sidecar FILE.csv.json beside it. A fake serial device on a pseudo-terminal
// (Python's pty) streams Raw: lines. Without pandas (or off unix) it says so and passes.
test('files: pandas.read_csv reads a recording made by imulab record, and its sidecar', async () => {
  let hasPandas = process.platform !== 'win32';
  try {
    execFileSync('python3', ['-c', 'import pandas'], { stdio: 'ignore' });
  } catch {
    hasPandas = false;
  }
  if (!hasPandas) {
    console.log('e2e: notice: python3 with pandas is not available: the pandas check of a recording is skipped');
    return;
  }
  const out = path.join(tmp, 'pandas-record.csv');
  // The binary `cargo test` has just built (debug) when it is there: building a release one
  // here would take minutes inside the test's deadline on a 2-core CI machine.
  const debugCli = path.join(process.env.CARGO_TARGET_DIR || path.join(REPO, 'target'), 'debug', 'imulab');
  const cli = process.env.IMULAB_CLI
    ? [process.env.IMULAB_CLI]
    : fs.existsSync(debugCli)
      ? [debugCli]
      : ['cargo', 'run', '-q', '-p', 'imulab_app', '--bin', 'imulab', '--'];
  const script = `
import json, os, pty, subprocess, sys, time, tty
import pandas as pd
out, cmd = sys.argv[1], sys.argv[2:]
master, slave = pty.openpty()
tty.setraw(slave)
os.set_blocking(master, False)
proc = subprocess.Popen(cmd + ['record', '--port', os.ttyname(slave), '--samples', '300', '--out', out],
                        stderr=subprocess.PIPE, text=True)
i = 0
deadline = time.time() + 600
while proc.poll() is None and time.time() < deadline:
    chunk = ''.join('Raw:%d,%d,-8192,16,-32,%d,100,-250,%d\\n' % (8192 + k % 5, k % 7, 160 + k % 3, 400 - k % 11)
                    for k in range(i, i + 10))
    try:
        os.write(master, chunk.encode())
    except (BlockingIOError, OSError):
        pass
    i += 10
    time.sleep(0.1)
if proc.poll() is None:
    proc.kill()
err = proc.communicate()[1]
df = pd.read_csv(out)
print(json.dumps({
    'code': proc.returncode, 'stderr': err[-400:], 'columns': list(df.columns), 'rows': len(df),
    'numeric': all(str(t).startswith(('float', 'int')) for t in df.dtypes),
    'first_mag_x': float(df['Magnetometer X (uT)'].iloc[0]),
    'sidecar': json.load(open(out + '.json')),
}))
`;
  const result = JSON.parse(execFileSync('python3', ['-c', script, out, ...cli], {
    cwd: REPO, encoding: 'utf8', timeout: 900000, stdio: ['ignore', 'pipe', 'inherit'],
  }));
  assert(result.code === 0, `imulab record exited ${result.code}: ${result.stderr}`);
  const want = ['Time (s)', 'Gyroscope X (deg/s)', 'Gyroscope Y (deg/s)', 'Gyroscope Z (deg/s)',
    'Accelerometer X (g)', 'Accelerometer Y (g)', 'Accelerometer Z (g)',
    'Magnetometer X (uT)', 'Magnetometer Y (uT)', 'Magnetometer Z (uT)'];
  assert(JSON.stringify(result.columns) === JSON.stringify(want), `pandas columns ${JSON.stringify(result.columns)}`);
  assert(result.rows === 300, `pandas read ${result.rows} rows`);
  assert(result.numeric, 'a column pandas did not read as numbers');
  assert(Math.abs(result.first_mag_x - 10) < 1e-9, `magnetometer x ${result.first_mag_x} µT, want 10 (100 counts)`);
  assert(result.sidecar.kind === 'live recording' && result.sidecar.samples === 300, `sidecar ${JSON.stringify(result.sidecar)}`);
  metric('pandas_record_rows', result.rows, 'rows pandas.read_csv read from an imulab record file');
});

// ---------------------------------------------------------------------------------------------
// Runner

async function main() {
  for (const [what, p] of [['web build (run scripts/build_web.sh)', path.join(DIST, 'index.html')], ['chromium', CHROMIUM]]) {
    if (!fs.existsSync(p)) {
      console.log(`e2e: missing ${what}: ${p}`);
      console.log('e2e: 0 passed, 1 failed');
      process.exit(1);
    }
  }
  const server = await startServer();
  BASE = server.url;
  console.log(`e2e: serving ${DIST} at ${BASE}`);
  const userDir = path.join(tmp, 'chromium-profile');
  context = await chromium.launchPersistentContext(userDir, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_FLAGS,
    viewport: { width: 1280, height: 800 },
  });
  let passed = 0;
  let failed = 0;
  try {
    for (const t of tests) {
      if (GREP && !t.name.includes(GREP)) continue;
      const start = Date.now();
      try {
        await Promise.race([
          t.fn(),
          sleep(120000).then(() => { throw new Error('test timed out after 120 s'); }),
        ]);
        passed++;
        console.log(`ok   ${t.name} (${Date.now() - start} ms)`);
      } catch (err) {
        failed++;
        console.log(`FAIL ${t.name} (${Date.now() - start} ms)\n     ${String(err && err.message ? err.message : err).replace(/\n/g, '\n     ')}`);
        for (const p of context.pages()) await p.close().catch(() => {});
      }
    }
  } finally {
    await context.close().catch(() => {});
    server.child.kill();
    fs.rmSync(tmp, { recursive: true, force: true });
  }
  console.log(`e2e: ${passed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

main().catch((err) => {
  console.log(`e2e: error: ${err && err.stack ? err.stack : err}`);
  console.log('e2e: 0 passed, 1 failed');
  process.exit(1);
});
