#!/usr/bin/env python3
"""`imulab fuse` against the Python pipeline pandas → vqf.VQF.updateBatch → CSV (target: imulab
at least 3× faster, end to end).

Driven by `benches/fusion/fuse_vs_python.sh`; the subcommands:

  prepare RAW.csv CAL.json OUT.csv   apply the magnetometer calibration `imulab calibrate --json`
                                     fitted (m_cal = soft_iron · (m_raw − hard_iron)) and write
                                     the benchmark's input in the x-io layout, 6 decimals (as
                                     x-io's own files): a calibrated recording, so that the 9D
                                     results of the two pipelines can be compared.
  vqf IN.csv OUT.csv [--writer W]    THE TIMED PYTHON PIPELINE: pandas.read_csv → numpy arrays
                                     in rad/s, m/s², µT → vqf.VQF(Ts).updateBatch(gyr, acc, mag)
                                     → `Time (s),W,X,Y,Z` (quat9D, ENU, 9 decimals) with
                                     DataFrame.to_csv (W = pandas, default) or np.savetxt
                                     (W = savetxt). Prints its own stage times as JSON on stderr.
  bench IN.csv --imulab BIN ...      run every pipeline REPS times, interleaved, wall time of the
                                     whole process each (interpreter start and imports included
                                     for Python, as for imulab its start), median; check the
                                     outputs; print the Markdown table (and --append it to a file,
                                     and with --benchmarks write it into BENCHMARKS.md between
                                     <!-- fuse-vs-python:start --> and <!-- fuse-vs-python:end -->).

The check: both outputs have one row per input sample and the same times; the angle between
imulab's quaternion (NED) and VQF's (ENU, turned into NED) after the first minute has a median
≤ 3° (the two filters are different designs: agreement, not identity).
"""

import argparse
import datetime
import json
import math
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

try:
    import numpy as np
    import pandas as pd
    import vqf
except ImportError:  # a fresh machine
    subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "numpy", "pandas", "vqf"])
    import numpy as np
    import pandas as pd
    import vqf

G = 9.80665
DEG = math.pi / 180.0
GYRO = ["Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)"]
ACCEL = ["Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)"]
MAG = ["Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)"]
OUT_HEADER = ["Time (s)", "W", "X", "Y", "Z"]
START, END = "<!-- fuse-vs-python:start -->", "<!-- fuse-vs-python:end -->"
TARGET_RATIO = 3.0


def prepare(raw, cal_path, out):
    cal = json.loads(Path(cal_path).read_text())
    cal = cal.get("calibration", cal)
    hard = np.asarray(cal["hard_iron"], dtype=float)
    soft = np.asarray(cal["soft_iron"], dtype=float).reshape(3, 3)
    df = pd.read_csv(raw)
    m = df[MAG].to_numpy() - hard
    df[MAG] = m @ soft.T
    df.to_csv(out, index=False, float_format="%.6f")
    print(f"wrote {len(df)} calibrated rows to {out}", file=sys.stderr)


def run_vqf(inp, out, writer):
    t0 = time.perf_counter()
    df = pd.read_csv(inp)
    t = df["Time (s)"].to_numpy()
    gyr = np.ascontiguousarray(df[GYRO].to_numpy() * DEG)
    acc = np.ascontiguousarray(df[ACCEL].to_numpy() * G)
    mag = np.ascontiguousarray(df[MAG].to_numpy())
    t1 = time.perf_counter()
    ts = float(np.median(np.diff(t)))
    res = vqf.VQF(ts).updateBatch(gyr, acc, mag)
    q = res["quat9D"]
    t2 = time.perf_counter()
    if writer == "savetxt":
        np.savetxt(out, np.column_stack([t, q]), fmt=["%.9g", "%.9f", "%.9f", "%.9f", "%.9f"],
                   delimiter=",", header=",".join(OUT_HEADER), comments="")
    else:
        frame = pd.DataFrame({"Time (s)": t, "W": q[:, 0], "X": q[:, 1], "Y": q[:, 2], "Z": q[:, 3]})
        frame.to_csv(out, index=False, float_format="%.9f")
    t3 = time.perf_counter()
    print(json.dumps({"read": t1 - t0, "filter": t2 - t1, "write": t3 - t2, "rows": len(t)}),
          file=sys.stderr)


def quat_mul(a, b):
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    return np.column_stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def check(inp_rows, imulab_csv, vqf_csv, skip_secs=60.0):
    """Rows, times, and the angle between the two orientations (degrees) after `skip_secs`."""
    a = pd.read_csv(imulab_csv)
    b = pd.read_csv(vqf_csv)
    assert list(a.columns) == OUT_HEADER, a.columns
    assert list(b.columns) == OUT_HEADER, b.columns
    assert len(a) == inp_rows, (len(a), inp_rows)
    assert len(b) == inp_rows, (len(b), inp_rows)
    ta = a["Time (s)"].to_numpy()
    assert np.max(np.abs(ta - b["Time (s)"].to_numpy())) < 1e-6
    qa = a[["W", "X", "Y", "Z"]].to_numpy()
    norm_err = float(np.max(np.abs(np.linalg.norm(qa, axis=1) - 1.0)))
    # VQF: earth ENU. ned_from_enu swaps x, y and flips z: a half turn about (1, 1, 0)/√2.
    s = math.sqrt(0.5)
    ned_from_enu = np.array([[0.0, s, s, 0.0]])
    qb = quat_mul(np.repeat(ned_from_enu, len(b), axis=0), b[["W", "X", "Y", "Z"]].to_numpy())
    dot = np.clip(np.abs(np.sum(qa * qb, axis=1)), 0.0, 1.0)
    ang = 2.0 * np.degrees(np.arccos(dot))
    keep = ta >= ta[0] + skip_secs
    return {
        "rows": int(inp_rows),
        "median_deg": float(np.median(ang[keep])),
        "p95_deg": float(np.percentile(ang[keep], 95)),
        "norm_err": norm_err,
    }


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def wall(cmd):
    """Wall time and CPU time (user + system) of one run of `cmd`, and its stderr."""
    c0 = children_cpu()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    cpu = children_cpu() - c0
    if p.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{p.stderr}")
    return dt, cpu, p.stderr


def bench(args):
    inp = Path(args.input)
    rows = sum(1 for _ in open(inp, "rb")) - 1
    out = Path(args.workdir)
    out.mkdir(parents=True, exist_ok=True)
    me = str(Path(__file__).resolve())
    runs = {
        "imulab fuse (imulab, default)": [args.imulab, "fuse", inp, "--out", out / "imulab.csv"],
        "imulab fuse --filter mahony": [args.imulab, "fuse", inp, "--filter", "mahony",
                                        "--out", out / "mahony.csv"],
        "Python: pandas → VQF → to_csv": [sys.executable, me, "vqf", inp, out / "vqf.csv"],
    }
    if args.savetxt:
        runs["Python: pandas → VQF → np.savetxt"] = [sys.executable, me, "vqf", inp,
                                                      out / "vqf_savetxt.csv", "--writer", "savetxt"]
    times = {k: [] for k in runs}
    cpus = {k: [] for k in runs}
    stages = {k: [] for k in runs}
    for rep in range(args.reps):
        for name, cmd in runs.items():
            dt, cpu, err = wall(cmd)
            times[name].append(dt)
            cpus[name].append(cpu)
            for line in err.splitlines():
                if line.startswith("{"):
                    stages[name].append(json.loads(line))
            print(f"rep {rep + 1}/{args.reps} {name}: {dt:.3f} s wall, {cpu:.3f} s CPU",
                  file=sys.stderr)
    agree = check(rows, out / "imulab.csv", out / "vqf.csv")
    agree_mahony = check(rows, out / "mahony.csv", out / "vqf.csv")
    python_runs = [k for k in runs if k.startswith("Python")]
    py = min(statistics.median(times[k]) for k in python_runs)
    py_cpu = min(statistics.median(cpus[k]) for k in python_runs)
    default = "imulab fuse (imulab, default)"
    ratio, ratio_cpu = py / statistics.median(times[default]), py_cpu / statistics.median(cpus[default])
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"`{args.command}` — {now}, {platform.machine()}, {os.cpu_count()} cores; "
        f"load average before {args.load}.",
        "",
        f"Input: {inp.name}, {rows} samples ({inp.stat().st_size / 1e6:.1f} MB); "
        f"{args.reps} runs each, interleaved; per run (process start to exit) the wall time and "
        f"the CPU time (user + system), median (min–max); the ratios against the faster Python "
        f"writer.",
        "",
        "| pipeline | wall s, median (min–max) | Python ÷ this, wall | CPU s, median (min–max) | "
        "Python ÷ this, CPU | stages, wall (median s) |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for name in runs:
        t = times[name]
        med = statistics.median(t)
        c = cpus[name]
        cmed = statistics.median(c)
        st = ""
        for key in ("read", "filter", "write"):
            vals = [s[key] for s in stages[name] if key in s]
            if vals:
                st += f"{key} {statistics.median(vals):.2f}, "
        lines.append(f"| {name} | {med:.3f} ({min(t):.3f}–{max(t):.3f}) | {py / med:.2f}× | "
                     f"{cmed:.3f} ({min(c):.3f}–{max(c):.3f}) | {py_cpu / cmed:.2f}× | "
                     f"{st.rstrip(', ')} |")
    lines += [
        "",
        f"Check: both outputs {rows} rows, same times; angle imulab ↔ VQF 9D after the first "
        f"minute: median {agree['median_deg']:.2f}°, 95th percentile {agree['p95_deg']:.2f}° "
        f"(Mahony ↔ VQF: median {agree_mahony['median_deg']:.2f}°, 95th "
        f"{agree_mahony['p95_deg']:.2f}°); imulab's |q| − 1 ≤ {agree['norm_err']:.1e}.",
        "",
        f"Target (`imulab fuse` at least {TARGET_RATIO:.0f}× faster than the faster Python "
        f"pipeline, wall time): **{'met' if ratio >= TARGET_RATIO else 'not met'}, "
        f"{ratio:.2f}×** (CPU {ratio_cpu:.2f}×).",
    ]
    text = "\n".join(lines)
    print(text)
    if args.append:
        with open(args.append, "a") as f:
            f.write(text + "\n\n")
    if agree["median_deg"] > 3.0:
        sys.exit(f"imulab and VQF disagree: median {agree['median_deg']:.2f}°")
    if args.benchmarks:
        write_block(args.benchmarks, text)


def write_block(path, text):
    """Replace the lines between START and END in the Markdown file `path` with `text`."""
    doc = Path(path).read_text()
    if START not in doc or END not in doc:
        sys.exit(f"{path} has no {START} … {END} markers")
    block = f"{START}\n{text}\n{END}"
    doc = re.sub(re.escape(START) + ".*?" + re.escape(END), lambda _: block, doc, flags=re.S)
    Path(path).write_text(doc)
    print(f"wrote the table into {path}", file=sys.stderr)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("prepare")
    a.add_argument("raw")
    a.add_argument("cal")
    a.add_argument("out")
    a = sub.add_parser("vqf")
    a.add_argument("input")
    a.add_argument("output")
    a.add_argument("--writer", choices=["pandas", "savetxt"], default="pandas")
    a = sub.add_parser("bench")
    a.add_argument("input")
    a.add_argument("--imulab", required=True)
    a.add_argument("--reps", type=int, default=5)
    a.add_argument("--workdir", default="target/fusion/fuse_vs_python")
    a.add_argument("--load", default="unknown")
    a.add_argument("--savetxt", action="store_true", help="also time np.savetxt as the writer")
    a.add_argument("--append", help="append the table to this file")
    a.add_argument("--benchmarks", help="write the table into this Markdown file, between its markers")
    a.add_argument("--command", default="bash benches/fusion/fuse_vs_python.sh",
                   help="the command named in the table")
    args = p.parse_args()
    if args.cmd == "prepare":
        prepare(args.raw, args.cal, args.out)
    elif args.cmd == "vqf":
        run_vqf(args.input, args.output, args.writer)
    else:
        bench(args)


if __name__ == "__main__":
    main()
