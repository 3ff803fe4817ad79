#!/usr/bin/env python3
"""BROAD, the gyro calibration learnt from other recordings: does it lower the 6D error?

For each of the 18 trials in ../shared/data/broad, `imulab calibrate-imu --method recording
--json` learns a gyro calibration from the *other 17 trials' own IMU data* (never the optical
truth), `imulab fuse --no-mag --frame enu --imu-cal CAL.json` applies it to the held-back trial,
and BROAD's 6D metric (benches/fusion/broad_reference.py: movement phase, one constant heading
offset removed) scores it against `vqf.VQF`'s 6D estimate on the raw data (default parameters,
same run, same files). Also scored: imulab 6D on the raw data, and VQF on the data calibrated
with the same held-out calibration.

The scale's stability: each trial is also calibrated alone; the table gives each trial's scale
factors with their σ, and the χ²/dof of the per-trial estimates about their weighted mean (≈ 1
when they agree within their uncertainties; far above 1 when the sensor or its environment
changed between recordings).

    python3 benches/imu_cal/broad_cv.py [--benchmarks BENCHMARKS.md] [--imulab BIN]
"""
import argparse
import datetime
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "benches", "fusion"))
import broad_reference as br  # noqa: E402  (installs numpy, pandas, vqf if missing)
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

START, END = "<!-- imu-cal-broad:start -->", "<!-- imu-cal-broad:end -->"
SECTION = "## Gyro calibration from recordings, on BROAD"
NEXT_SECTION = "## Magnetometer calibration: accuracy and fit speed"
TARGET = 0.85  # 6D with the learnt calibration ≤ 0.85× VQF's 6D on the raw data (mean of all 18)


def find_data():
    for a in br._ancestors(ROOT):
        d = os.path.join(a, "shared", "data", "broad")
        if os.path.isdir(d):
            return d
    return None


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")
    return r


def calibrate(exe, files, out):
    run([exe, "calibrate-imu", "--method", "recording", "--export", "json", "--out", out] + files)
    with open(out) as f:
        return json.load(f)


def fuse_6d(exe, trial, cal, out):
    cmd = [exe, "fuse", trial, "--no-mag", "--frame", "enu", "--out", out]
    if cal:
        cmd += ["--imu-cal", cal]
    run(cmd)
    return pd.read_csv(out)[["W", "X", "Y", "Z"]].to_numpy(dtype=float)


def apply_cal(cal, gyr, acc):
    m = np.array(cal["gyro_matrix"])
    b = np.array(cal["gyro_bias_rad_per_s"])
    ma = np.array(cal["accel_matrix"])
    ba = np.array(cal["accel_bias_g"]) * br.G
    return (np.ascontiguousarray((gyr - b) @ m.T), np.ascontiguousarray((acc - ba) @ ma.T))


def vqf_6d(ts, gyr, acc, mag):
    import vqf
    return vqf.VQF(ts).updateBatch(gyr, acc, mag)["quat6D"]


def consistency(values, sigmas):
    """Weighted mean, its σ and χ²/dof of the values about it."""
    v, s = np.asarray(values), np.asarray(sigmas)
    w = 1.0 / s ** 2
    mean = float(np.sum(w * v) / np.sum(w))
    chi2 = float(np.sum(w * (v - mean) ** 2) / max(len(v) - 1, 1))
    return mean, float(np.sqrt(1.0 / np.sum(w))), chi2


def table(rows, stab, meta):
    L = []
    L.append("| trial | own-data scale x / y / z − 1 (%, ± σ) | held-out scale z − 1 (%) | "
             "6D imulab raw | 6D imulab + cal | 6D VQF raw | 6D VQF + cal | imulab + cal ÷ VQF raw |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        own = (" / ".join(f"{(s - 1) * 100:+.2f} ± {e * 100:.2f}" for s, e in zip(r["own_scale"], r["own_sigma"]))
               if not r["own_refused"] else "refused: an axis not turned enough")
        L.append(f"| {r['trial'][:2]} | {own} | {(r['cv_scale'][2] - 1) * 100:+.3f} | {r['imulab_raw']:.3f} | "
                 f"{r['imulab_cal']:.3f} | {r['vqf_raw']:.3f} | {r['vqf_cal']:.3f} | {r['imulab_cal'] / r['vqf_raw']:.2f} |")
    mean = lambda k: float(np.mean([r[k] for r in rows]))  # noqa: E731
    L.append(f"| **mean (18)** | | | {mean('imulab_raw'):.3f} | {mean('imulab_cal'):.3f} | "
             f"{mean('vqf_raw'):.3f} | {mean('vqf_cal'):.3f} | **{mean('imulab_cal') / mean('vqf_raw'):.2f}** |")
    L.append("")
    n_own = sum(1 for r in rows if not r["own_refused"])
    L.append(f"Scale stability over the {n_own} own-data estimates (weighted mean ± its σ; spread = standard "
             "deviation of them; χ²/dof about the weighted mean):")
    L.append("")
    L.append("| axis | weighted mean − 1 (%) | spread (%) | median σ of one trial (%) | χ²/dof |")
    L.append("|---|---:|---:|---:|---:|")
    for axis, s in zip("xyz", stab):
        L.append(f"| {axis} | {s['mean'] * 100:+.3f} ± {s['mean_sigma'] * 100:.3f} | {s['spread'] * 100:.3f} | "
                 f"{s['median_sigma'] * 100:.3f} | {s['chi2']:.1f} |")
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=find_data())
    ap.add_argument("--imulab", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                                                     "release", "imulab"))
    ap.add_argument("--benchmarks", default=None, help="write the table into this BENCHMARKS.md")
    ap.add_argument("--command", default="bash benches/imu_cal/broad_cv.sh")
    ap.add_argument("--load", default="unknown")
    ap.add_argument("--json-out", default=None)
    args = ap.parse_args()
    if not args.data or not os.path.isdir(args.data):
        sys.exit("BROAD data not found (../shared/data/broad); pass --data DIR")
    started = time.time()
    paths = sorted(p for p in glob.glob(os.path.join(args.data, "*.csv.gz")) if not p.endswith(".truth.csv.gz"))
    names = [os.path.basename(p)[: -len(".csv.gz")] for p in paths]
    with open(os.path.join(args.data, "trials.json")) as f:
        meta = json.load(f)["trials"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        own = {}
        for p, name in zip(paths, names):
            try:
                own[name] = calibrate(args.imulab, [p], os.path.join(tmp, f"own_{name}.json"))
            except RuntimeError as e:
                # Refused (an axis not turned enough in the usable windows): the reason is shown.
                own[name] = {"refused": str(e).split(": ")[-2] if ": " in str(e) else str(e)}
        for i, (p, name) in enumerate(zip(paths, names)):
            others = [q for j, q in enumerate(paths) if j != i]
            cal_path = os.path.join(tmp, f"cv_{name}.json")
            cal = calibrate(args.imulab, others, cal_path)
            ts, gyr, acc, mag, q_ref, movement = br.read_trial(p, p.replace(".csv.gz", ".truth.csv.gz"))
            score = lambda q: br.score(q, q_ref, movement, True)["total_deg"]  # noqa: E731
            raw = score(fuse_6d(args.imulab, p, None, os.path.join(tmp, "raw.csv")))
            with_cal = score(fuse_6d(args.imulab, p, cal_path, os.path.join(tmp, "cal.csv")))
            v_raw = score(vqf_6d(ts, gyr, acc, mag))
            g2, a2 = apply_cal(cal, gyr, acc)
            v_cal = score(vqf_6d(ts, g2, a2, mag))
            m = np.array(cal["gyro_matrix"])
            o = own[name]
            om = np.array(o["gyro_matrix"]) if "gyro_matrix" in o else np.full((3, 3), np.nan)
            rows.append({
                "trial": name, "imulab_raw": raw, "imulab_cal": with_cal, "vqf_raw": v_raw, "vqf_cal": v_cal,
                "cv_scale": [float(m[k, k]) for k in range(3)],
                "own_scale": [float(om[k, k]) for k in range(3)],
                "own_sigma": [float(x) for x in o.get("gyro_scale_sigma", [np.nan] * 3)],
                "own_refused": o.get("refused"),
                "cv_matrix": m.tolist(),
            })
            print(f"{name}: 6D imulab raw {raw:.3f}, +cal {with_cal:.3f}, VQF raw {v_raw:.3f}, +cal {v_cal:.3f}; "
                  f"held-out scale {[round((s - 1) * 100, 3) for s in rows[-1]['cv_scale']]} %", file=sys.stderr)
    stab = []
    for k in range(3):
        vals = [r["own_scale"][k] for r in rows if not r["own_refused"]]
        sig = [r["own_sigma"][k] for r in rows if not r["own_refused"]]
        mean, mean_sigma, chi2 = consistency(vals, sig)
        stab.append({"mean": mean - 1.0, "mean_sigma": mean_sigma, "spread": float(np.std(vals, ddof=1)),
                     "median_sigma": float(np.median(sig)), "chi2": chi2})
    ratio = float(np.mean([r["imulab_cal"] for r in rows]) / np.mean([r["vqf_raw"] for r in rows]))
    helped = [r["trial"] for r in rows if r["imulab_cal"] < r["imulab_raw"]]
    hurt = [r["trial"] for r in rows if r["imulab_cal"] > r["imulab_raw"]]
    header = (f"`{args.command}` — {datetime.date.today().isoformat()}; {os.cpu_count()} cores; load average at "
              f"the start {args.load}; {len(rows)} trials, {time.time() - started:.0f} s. For each trial the "
              f"calibration is learnt by `imulab calibrate-imu --method recording` from the other 17 trials' IMU "
              f"data (never the truth) and applied with `imulab fuse --no-mag --imu-cal`; `vqf.VQF` (default "
              f"parameters) 6D on the raw data in the same run. RMSE of the total error in degrees over the "
              f"movement phase, one constant heading offset removed (BROAD's 6D metric); \"own-data scale\" is "
              f"each trial calibrated alone, `gyro_matrix` diagonal − 1 with its σ.")
    verdict = (f"Target: mean 6D with the learnt calibration ≤ {TARGET}× VQF's 6D on the raw data: "
               f"{ratio:.2f} — {'met' if ratio <= TARGET else '**not met**'}. The learnt calibration lowers "
               f"imulab's 6D error on {len(helped)} of {len(rows)} trials"
               + (f" (raises it on {', '.join(t[:2] for t in hurt)})" if hurt else "") + ".")
    text = "\n".join([header, "", table(rows, stab, meta), "", verdict])
    print(text)
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump({"rows": rows, "stability": stab, "ratio": ratio}, f, indent=1)
    if args.benchmarks:
        with open(args.benchmarks) as f:
            doc = f.read()
        block = f"{START}\n{text}\n{END}"
        if START in doc and END in doc:
            doc = doc[: doc.index(START)] + block + doc[doc.index(END) + len(END):]
        elif NEXT_SECTION in doc:
            i = doc.index(NEXT_SECTION)
            doc = doc[:i] + f"{SECTION}\n\n{block}\n\n" + doc[i:]
        else:
            doc = doc.rstrip("\n") + f"\n\n{SECTION}\n\n{block}\n"
        with open(args.benchmarks, "w") as f:
            f.write(doc)


if __name__ == "__main__":
    main()
