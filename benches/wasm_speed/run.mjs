// Filter throughput in WebAssembly under node (target: within 2× of native), timed here with performance.now()
// around core's exported `run` (core/examples/filter_speed_wasm.rs: the workload of
// core/benches/filters.rs). Build first (release, wasm32):
//   cargo build --release --target wasm32-unknown-unknown -p imulab_core --example filter_speed_wasm
//   node benches/wasm_speed/run.mjs [path/to/filter_speed_wasm.wasm] [--filter NAME]...
// Prints one line per filter (the best of 15 timed passes of 100,000 samples after two warm-up
// passes; wall time from performance.now() and the process's CPU time) and, with IMULAB_JSON=1,
// a JSON array.
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import path from "node:path";

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const only = [];
let wasmPath = path.join(here, "../../target/wasm32-unknown-unknown/release/examples/filter_speed_wasm.wasm");
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--filter") only.push(args[++i]);
  else wasmPath = args[i];
}
const { instance } = await WebAssembly.instantiate(readFileSync(wasmPath), {});
const x = instance.exports;
const samples = x.prepare();
if (samples === 0) throw new Error("the simulator gave no samples");
const name = (i) =>
  new TextDecoder().decode(new Uint8Array(x.memory.buffer, x.filter_name_ptr(i), x.filter_name_len(i)));
const RUNS = 15;
const rows = [];
for (let i = 0; i < x.filter_count(); i++) {
  const modes = x.filter_mag_optional(i) ? [1, 0] : [1];
  for (const mag of modes) {
    const label = x.filter_mag_optional(i) ? `${name(i)}_${mag ? "9d" : "6d"}` : name(i);
    if (only.length && !only.includes(name(i)) && !only.includes(label)) continue;
    x.run(i, mag, 2); // warm-up (JIT tiers)
    // Each run is one pass; the minimum over the runs is the least disturbed by other processes
    // (the machine is shared). CPU time (process.cpuUsage, µs) is reported beside wall time.
    let wall = Infinity;
    let cpu = Infinity;
    for (let r = 0; r < RUNS; r++) {
      const c0 = process.cpuUsage();
      const t0 = performance.now();
      const w = x.run(i, mag, 1);
      const ms = performance.now() - t0;
      const c = process.cpuUsage(c0);
      if (!Number.isFinite(w)) throw new Error(`${label}: non-finite result`);
      wall = Math.min(wall, ms);
      cpu = Math.min(cpu, (c.user + c.system) / 1000);
    }
    const row = {
      name: label,
      ns_per_sample: (wall * 1e6) / samples,
      samples_per_sec: samples / (wall / 1000),
      cpu_ns_per_sample: (cpu * 1e6) / samples,
      cpu_samples_per_sec: samples / (cpu / 1000),
    };
    rows.push(row);
    const f = (v, d, w) => v.toFixed(d).padStart(w);
    console.log(
      `${label.padEnd(12)} wall ${f(row.ns_per_sample, 1, 7)} ns/sample ${f(row.samples_per_sec / 1e6, 2, 6)} M/s` +
        `   cpu ${f(row.cpu_ns_per_sample, 1, 7)} ns/sample ${f(row.cpu_samples_per_sec / 1e6, 2, 6)} M/s`,
    );
  }
}
if (process.env.IMULAB_JSON === "1") console.log(JSON.stringify(rows));
