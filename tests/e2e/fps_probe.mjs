// Frame-rate probe of the web build under different layouts (a benchmark helper, not a test).
//
//   node tests/e2e/fps_probe.mjs [WIDTHxHEIGHT]
//
// Serves web/dist with `imulab-serve` (IMULAB_SERVE, default target/release/imulab-serve), opens
// headless Chromium (SwiftShader WebGL, the flags of run.mjs) and, for each layout below (set
// through the app's persisted settings in localStorage before the app starts), reports the
// frames per second over 5 s while the demo plays.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..');
const DIST = path.resolve(process.env.IMULAB_DIST || path.join(REPO, 'web', 'dist'));
const SERVE = process.env.IMULAB_SERVE || path.join(REPO, 'target', 'release', 'imulab-serve');
const [W, H] = (process.argv[2] || '1280x800').split('x').map(Number);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const base = { show_readouts: true, show_point_cloud: true, show_info: true, show_plots: true };
const LAYOUTS = [
  ['default', {}],
  ['no plots', { show_plots: false }],
  ['no readouts', { show_readouts: false }],
  ['no right panel', { show_point_cloud: false, show_info: false }],
  ['device view only', { show_plots: false, show_readouts: false, show_point_cloud: false, show_info: false }],
  ['learn mode (stub)', { mode: 'Learn' }],
  ['calibrate mode', { mode: 'Calibrate' }],
  ['no info', { show_info: false }],
  ['no cloud', { show_point_cloud: false }],
  ['square points', {}, {}, { round_points: false }],
  ['cloud without sphere+axes', {}, {}, { show_sphere: false, show_axes: false }],
  ['no gradients', {}, { gradient_background: false }, { gradient_background: false }],
  ['no shadow', {}, { shadow: false }],
  ['no anti-aliasing', { ui_anti_aliasing: 'Off' }],
  ['anti-aliasing on', { ui_anti_aliasing: 'On' }],
  ['device only: model only', { show_plots: false, show_readouts: false, show_point_cloud: false, show_info: false },
    { show_grid: false, show_compass: false, show_axes: false, shadow: false, show_labels: false }],
  ['device only: no model extras', { show_plots: false, show_readouts: false, show_point_cloud: false, show_info: false },
    { show_grid: true, show_compass: true, show_axes: true, shadow: false, show_labels: true }],
  ['device only: grid only', { show_plots: false, show_readouts: false, show_point_cloud: false, show_info: false },
    { show_grid: true, show_compass: false, show_axes: false, shadow: false, show_labels: false }],
  ['no grid', {}, { show_grid: false }],
  ['no compass', {}, { show_compass: false }],
  ['no body axes', {}, { show_axes: false }],
  ['no labels', {}, { show_labels: false }],
  ['plot window 2 s', { plot_window_secs: 2 }],
  ['no plot grid', { plot_grid: false }],
  ['plot window 30 s', { plot_window_secs: 30 }],
  ['3d full res', { view_resolution: 'Full' }],
  ['3d half res', { view_resolution: 'Half' }],
  ['all three off', { ui_anti_aliasing: 'Off' }, { shadow: false, gradient_background: false }, { gradient_background: false }],
];

// IMULAB_PROBE_ONLY=name,name restricts the layouts; IMULAB_PROBE_FLAGS adds Chromium flags.
const only = (process.env.IMULAB_PROBE_ONLY || '').split(',').filter(Boolean);
const layouts = only.length ? LAYOUTS.filter(([n]) => only.includes(n)) : LAYOUTS;
const extraFlags = (process.env.IMULAB_PROBE_FLAGS || '').split(' ').filter(Boolean);

// CPU seconds used so far by Chromium's processes of each type (gpu-process, renderer, browser):
// per frame, a measure that does not depend on what else the machine runs.
// Chromium processes that were running before the probe started (someone else's) are left out.
const foreign = new Set(fs.readdirSync('/proc').filter((d) => /^[0-9]+$/.test(d)));
function chromiumCpuSecs() {
  const out = {};
  const tick = 100; // USER_HZ
  for (const pid of fs.readdirSync('/proc').filter((d) => /^[0-9]+$/.test(d) && !foreign.has(d))) {
    let cmd;
    try { cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8'); } catch { continue; }
    if (!cmd.includes('chromium')) continue;
    const m = cmd.match(/--type=([a-z-]+)/);
    const type = m ? m[1] : 'browser';
    let stat;
    try { stat = fs.readFileSync(`/proc/${pid}/stat`, 'utf8'); } catch { continue; }
    const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
    const secs = (Number(fields[11]) + Number(fields[12])) / tick;
    out[type] = (out[type] || 0) + secs;
  }
  return out;
}

const port = 18000 + Math.floor(Math.random() * 1000);
const server = spawn(SERVE, ['--port', String(port), '--dir', DIST], { stdio: 'ignore' });
await sleep(800);
const browser = await chromium.launch({
  executablePath: process.env.IMULAB_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  // The flags of run.mjs (with --disable-gpu-compositing unless IMULAB_PROBE_GPU_COMPOSITING=1).
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
    ...(process.env.IMULAB_PROBE_GPU_COMPOSITING === '1' ? [] : ['--disable-gpu-compositing']), ...extraFlags],
});
try {
  for (const [name, patch, device, cloud] of layouts) {
    const context = await browser.newContext({ viewport: { width: W, height: H } });
    const stored = {
      'imulab.settings': JSON.stringify({ ...base, ...patch }),
      'imulab.device_view': JSON.stringify(device || {}),
      'imulab.point_cloud': JSON.stringify(cloud || {}),
    };
    await context.addInitScript((kv) => {
      for (const [k, v] of Object.entries(kv)) localStorage.setItem(k, v);
    }, stored);
    if (process.env.IMULAB_PROBE_GLCOUNT === '1') {
      // Count WebGL calls by name (a probe of what the renderer process spends its time on).
      await context.addInitScript(() => {
        const counts = {};
        window.__glCounts = counts;
        for (const proto of [WebGL2RenderingContext.prototype, WebGLRenderingContext.prototype]) {
          for (const name of Object.getOwnPropertyNames(proto)) {
            const d = Object.getOwnPropertyDescriptor(proto, name);
            if (!d || typeof d.value !== 'function') continue;
            const f = d.value;
            proto[name] = function (...args) { counts[name] = (counts[name] || 0) + 1; return f.apply(this, args); };
          }
        }
      });
    }
    if (process.env.IMULAB_PROBE_NODITHER === '1') {
      // egui's shader without its dithering step (what `WebOptions::dithering = false` gives).
      await context.addInitScript(() => {
        const src = WebGL2RenderingContext.prototype.shaderSource;
        WebGL2RenderingContext.prototype.shaderSource = function (sh, text) {
          return src.call(this, sh, text.replace('#define DITHERING 1', '#define DITHERING 0'));
        };
      });
    }
    if (process.env.IMULAB_PROBE_AREA === '1') {
      // Pixel area of egui's triangles per draw call (program 0 is egui's painter): egui
      // uploads each mesh's vertices (x, y, u, v: f32; rgba: u8 — 20 bytes) and u32 indices
      // with bufferData just before drawing it.
      await context.addInitScript(() => {
        const P = WebGL2RenderingContext.prototype;
        let next = 0; let arr = null; let idx = null; let frame = [];
        window.__areas = [];
        const create = P.createProgram;
        P.createProgram = function () { const p = create.call(this); p.__id = next++; return p; };
        const use = P.useProgram;
        P.useProgram = function (p) { this.__prog = p ? p.__id : -1; return use.call(this, p); };
        const bd = P.bufferData;
        P.bufferData = function (target, data, ...rest) {
          if (this.__prog === 0 && data && data.buffer) {
            if (target === this.ARRAY_BUFFER) arr = new Float32Array(data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength));
            if (target === this.ELEMENT_ARRAY_BUFFER) idx = new Uint32Array(data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength));
          }
          return bd.call(this, target, data, ...rest);
        };
        const de = P.drawElements;
        P.drawElements = function (mode, count, type, offset) {
          if (this.__prog === 0 && arr && idx) {
            let area = 0; let minx = 1e9; let miny = 1e9; let maxx = -1e9; let maxy = -1e9;
            for (let t = 0; t + 2 < count; t += 3) {
              const a = idx[t] * 5; const b = idx[t + 1] * 5; const c = idx[t + 2] * 5;
              const ax = arr[a]; const ay = arr[a + 1]; const bx = arr[b]; const by = arr[b + 1]; const cx = arr[c]; const cy = arr[c + 1];
              area += Math.abs((bx - ax) * (cy - ay) - (cx - ax) * (by - ay)) / 2;
              minx = Math.min(minx, ax, bx, cx); maxx = Math.max(maxx, ax, bx, cx); miny = Math.min(miny, ay, by, cy); maxy = Math.max(maxy, ay, by, cy);
            }
            frame.push({ tris: count / 3, area: Math.round(area), box: [Math.round(minx), Math.round(miny), Math.round(maxx), Math.round(maxy)] });
          }
          return de.call(this, mode, count, type, offset);
        };
        const raf = window.requestAnimationFrame;
        window.requestAnimationFrame = function (cb) { return raf.call(window, (t) => { if (frame.length) { window.__areas = frame; } frame = []; cb(t); }); };
      });
    }
    if (process.env.IMULAB_PROBE_PROGRAMS) {
      // Per-program draw statistics; IMULAB_PROBE_PROGRAMS=skip:N skips the draws of the N-th
      // program created (to measure what its draws cost the GPU process).
      await context.addInitScript((spec) => {
        const skip = spec.startsWith('skip:') ? spec.slice(5).split('+').map(Number) : [];
        const stats = {};
        window.__progStats = stats;
        let next = 0;
        for (const proto of [WebGL2RenderingContext.prototype]) {
          const create = proto.createProgram;
          proto.createProgram = function () { const p = create.call(this); p.__id = next++; return p; };
          const use = proto.useProgram;
          proto.useProgram = function (p) { this.__prog = p ? p.__id : -1; return use.call(this, p); };
          for (const name of ['drawArrays', 'drawElements', 'blitFramebuffer', 'clear']) {
            const f = proto[name];
            proto[name] = function (...args) {
              const id = name.startsWith('draw') ? this.__prog : name;
              const key = String(id);
              const st = stats[key] || (stats[key] = { calls: 0, verts: 0 });
              st.calls += 1;
              if (name === 'drawArrays') st.verts += args[2];
              if (name === 'drawElements') st.verts += args[1];
              if (name.startsWith('draw') && skip.includes(this.__prog)) return undefined;
              return f.apply(this, args);
            };
          }
        }
      }, process.env.IMULAB_PROBE_PROGRAMS);
    }
    const page = await context.newPage();
    await page.goto(`http://127.0.0.1:${port}/${process.env.IMULAB_PROBE_QUERY || ''}`, { waitUntil: 'load' });
    for (let i = 0; i < 100; i++) {
      if (await page.evaluate(() => typeof window.imulab === 'object' && window.imulab.status().frame_count > 0)) break;
      await sleep(100);
    }
    await sleep(1500);
    const a = await page.evaluate(() => ({ t: performance.now(), f: window.imulab.status().frame_count }));
    const glA = process.env.IMULAB_PROBE_GLCOUNT === '1' ? await page.evaluate(() => ({ ...window.__glCounts })) : null;
    const cpuA = chromiumCpuSecs();
    const cpu = [];
    for (let k = 0; k < 10; k++) {
      await sleep(500);
      cpu.push(await page.evaluate(() => window.imulab.status().cpu_ms_per_frame));
    }
    const b = await page.evaluate(() => ({ t: performance.now(), f: window.imulab.status().frame_count }));
    if (glA) {
      const glB = await page.evaluate(() => ({ ...window.__glCounts }));
      const fr = Math.max(1, b.f - a.f);
      const per = Object.entries(glB).map(([k, v]) => [k, (v - (glA[k] || 0)) / fr]).filter(([, v]) => v > 0).sort((x, y) => y[1] - x[1]);
      const total = per.reduce((acc, [, v]) => acc + v, 0);
      console.log(`fps_probe GL calls/frame ${total.toFixed(0)}: ${per.slice(0, 25).map(([k, v]) => `${k} ${v.toFixed(1)}`).join(', ')}`);
    }
    if (process.env.IMULAB_PROBE_PROGRAMS) {
      const st = await page.evaluate(() => window.__progStats);
      const fr = Math.max(1, b.f - a.f);
      console.log(`fps_probe programs (cumulative since load, frames so far ~${b.f}): ${Object.entries(st).map(([k, v]) => `${k}: ${v.calls} calls ${v.verts} verts`).join('; ')}`);
    }
    if (process.env.IMULAB_PROBE_AREA === '1') {
      const areas = await page.evaluate(() => window.__areas);
      const total = areas.reduce((acc, d) => acc + d.area, 0);
      console.log(`fps_probe egui draws in one frame: ${areas.length}, total area ${total} px`);
      for (const d of areas) console.log(`  ${String(d.tris).padStart(6)} tris ${String(d.area).padStart(8)} px box ${d.box.join(',')}`);
    }
    const cpuB = chromiumCpuSecs();
    const frames = Math.max(1, b.f - a.f);
    const perFrame = (type) => (((cpuB[type] || 0) - (cpuA[type] || 0)) * 1000 / frames).toFixed(1);
    const fps = (b.f - a.f) / ((b.t - a.t) / 1000);
    const cpuMs = cpu.filter((v) => v != null).sort((x, y) => x - y);
    const median = cpuMs.length ? cpuMs[Math.floor(cpuMs.length / 2)].toFixed(1) : 'n/a';
    console.log(`fps_probe ${W}x${H} ${name.padEnd(20)} ${fps.toFixed(1)} fps, app+egui ${median} ms/frame; CPU ms/frame: gpu ${perFrame('gpu-process')}, renderer ${perFrame('renderer')}, browser ${perFrame('browser')}`);
    await context.close();
  }
} finally {
  await browser.close();
  server.kill();
}
