#!/usr/bin/env python3
"""BROAD, the gyro calibration learnt from other recordings: does it lower the 6D error?

For each of the 18 trials in ../shared/data/broad, `imulab calibrate-imu --method recording
--json` learns a gyro calibration from the *other 17 trials' own IMU data* (never the optical
truth), `imulab fuse --no-mag --frame enu --imu-cal CAL.json` applies it to the held-back trial,
and BROAD's 6D metric (benches/fusion/broad_reference.py: movement phase, one constant heading
offset removed) scores it against `vqf.VQF`'s 6D estimate on the raw data (default parameters,
same run, same files). Also scored: imulab 6D on the raw data, and VQF on the data calibrated
with the same held-out calibration.

The recording method fits, by default, only each axis's scale (and each recording's bias),
holding at 1 an axis not turned enough or whose σ (widened by the recordings' disagreement) is
above 1 %; `--cross-axis` passes the flag of the same name (all nine entries).

The scale's stability: each trial is also calibrated alone; the table gives each trial's scale
factors with their σ (or why an axis is held), and the χ²/dof of the per-trial estimates about
their weighted mean (≈ 1 when they agree within their uncertainties; far above 1 when the sensor
or its environment changed between recordings).

    python3 benches/imu_cal/broad_cv.py [--benchmarks BENCHMARKS.md] [--imulab BIN] [--cross-axis]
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


CROSS_AXIS = []


def calibrate(exe, files, out):
    run([exe, "calibrate-imu", "--method", "recording", "--export", "json", "--out", out] + CROSS_AXIS + files)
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


def axis_text(value, sigma, status):
    if status and not status.startswith("fitted"):
        return "held" if "turned only" in status else "held (σ)"
    if sigma is None or not np.isfinite(sigma):
        return "—"
    return f"{(value - 1) * 100:+.2f} ± {sigma * 100:.2f}"


def table(rows, stab):
    L = []
    L.append("| trial | own-data scale x / y / z − 1 (%, ± σ) | held-out scale x / y / z − 1 (%) | "
             "6D imulab raw | 6D imulab + cal | 6D VQF raw | 6D VQF + cal | imulab + cal ÷ VQF raw |")
    L.append("|---|---|---|---:|---:|---:|---:|---:|")
    for r in rows:
        own = (" / ".join(axis_text(v, e, st) for v, e, st in zip(r["own_scale"], r["own_sigma"], r["own_axes"]))
               if not r["own_refused"] else f"refused: {r['own_refused']}")
        cv = " / ".join(f"{(v - 1) * 100:+.3f}" if st.startswith("fitted") else "held"
                        for v, st in zip(r["cv_scale"], r["cv_axes"]))
        L.append(f"| {r['trial'][:2]} | {own} | {cv} | {r['imulab_raw']:.3f} | "
                 f"{r['imulab_cal']:.3f} | {r['vqf_raw']:.3f} | {r['vqf_cal']:.3f} | {r['imulab_cal'] / r['vqf_raw']:.2f} |")
    mean = lambda k: float(np.mean([r[k] for r in rows]))  # noqa: E731
    L.append(f"| **mean (18)** | | | {mean('imulab_raw'):.3f} | {mean('imulab_cal'):.3f} | "
             f"{mean('vqf_raw'):.3f} | {mean('vqf_cal'):.3f} | **{mean('imulab_cal') / mean('vqf_raw'):.2f}** |")
    L.append("")
    L.append("Scale stability over the trials calibrated alone (an axis counts where that trial fits it: "
             "weighted mean ± its σ; spread = standard deviation of them; χ²/dof about the weighted mean), and "
             "over the 18 held-out calibrations (each learnt from 17 trials: the range of the applied scale, and the "
             "χ²/dof `calibrate-imu` reports for its 17 trials' own estimates):")
    L.append("")
    L.append("| axis | trials fitted alone | weighted mean − 1 (%) | spread (%) | median σ of one trial (%) | "
             "χ²/dof | held-out folds applying it | held-out scale − 1, range (%) | χ²/dof of 17, range |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for axis, s in zip("xyz", stab):
        fmt = lambda v, d=3: "—" if v is None or not np.isfinite(v) else f"{v:.{d}f}"  # noqa: E731
        rng = (f"{s['cv_min'] * 100:+.3f} … {s['cv_max'] * 100:+.3f}" if s["cv_applied"] else "—")
        L.append(f"| {axis} | {s['n']} | {fmt(s['mean'] * 100 if s['n'] else None):s} ± "
                 f"{fmt(s['mean_sigma'] * 100 if s['n'] else None)} | {fmt(s['spread'] * 100 if s['n'] > 1 else None)} | "
                 f"{fmt(s['median_sigma'] * 100 if s['n'] else None)} | {fmt(s['chi2'], 1)} | "
                 f"{s['cv_applied']} of 18 | {rng} | {fmt(s['cv_chi2_min'], 1)} … {fmt(s['cv_chi2_max'], 1)} |")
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
    ap.add_argument("--cross-axis", action="store_true", help="fit the cross-axis terms too (calibrate-imu --cross-axis)")
    args = ap.parse_args()
    if args.cross_axis:
        CROSS_AXIS.append("--cross-axis")
    if not args.data or not os.path.isdir(args.data):
        sys.exit("BROAD data not found (../shared/data/broad); pass --data DIR")
    started = time.time()
    paths = sorted(p for p in glob.glob(os.path.join(args.data, "*.csv.gz")) if not p.endswith(".truth.csv.gz"))
    names = [os.path.basename(p)[: -len(".csv.gz")] for p in paths]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        own = {}
        for p, name in zip(paths, names):
            try:
                own[name] = calibrate(args.imulab, [p], os.path.join(tmp, f"own_{name}.json"))
            except RuntimeError as e:
                # Refused (no axis observed, too few windows): the reason is shown.
                own[name] = {"refused": "no axis both turned 720° and within σ 1 %" if "no gyro axis" in str(e)
                             else str(e).split(": ")[-1]}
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
            nan = lambda v: float("nan") if v is None else float(v)  # noqa: E731
            rows.append({
                "trial": name, "imulab_raw": raw, "imulab_cal": with_cal, "vqf_raw": v_raw, "vqf_cal": v_cal,
                "cv_scale": [float(m[k, k]) for k in range(3)],
                "own_scale": [float(om[k, k]) for k in range(3)],
                "own_sigma": [nan(x) for x in o.get("gyro_scale_sigma", [None] * 3)],
                "own_axes": o.get("gyro_axes", ["fitted"] * 3),
                "own_refused": o.get("refused"),
                "cv_axes": cal.get("gyro_axes", ["fitted"] * 3),
                "cv_chi2": [nan(x) for x in cal.get("gyro_scale_recordings_chi2_per_dof", [None] * 3)],
                "cv_matrix": m.tolist(),
            })
            print(f"{name}: 6D imulab raw {raw:.3f}, +cal {with_cal:.3f}, VQF raw {v_raw:.3f}, +cal {v_cal:.3f}; "
                  f"held-out scale {[round((s - 1) * 100, 3) for s in rows[-1]['cv_scale']]} %", file=sys.stderr)
    stab = []
    for k in range(3):
        own_fit = [r for r in rows if not r["own_refused"] and r["own_axes"][k].startswith("fitted")
                   and np.isfinite(r["own_sigma"][k])]
        vals = [r["own_scale"][k] for r in own_fit]
        sig = [r["own_sigma"][k] for r in own_fit]
        mean, mean_sigma, chi2 = consistency(vals, sig) if vals else (1.0, float("nan"), float("nan"))
        applied = [r["cv_scale"][k] - 1.0 for r in rows if r["cv_axes"][k].startswith("fitted")]
        cv_chi2 = [r["cv_chi2"][k] for r in rows if np.isfinite(r["cv_chi2"][k])]
        stab.append({"n": len(vals), "mean": mean - 1.0, "mean_sigma": mean_sigma,
                     "spread": float(np.std(vals, ddof=1)) if len(vals) > 1 else float("nan"),
                     "median_sigma": float(np.median(sig)) if sig else float("nan"),
                     "chi2": chi2 if len(vals) > 1 else float("nan"),
                     "cv_applied": len(applied), "cv_min": min(applied, default=0.0), "cv_max": max(applied, default=0.0),
                     "cv_chi2_min": min(cv_chi2, default=float("nan")), "cv_chi2_max": max(cv_chi2, default=float("nan"))})
    ratio = float(np.mean([r["imulab_cal"] for r in rows]) / np.mean([r["vqf_raw"] for r in rows]))
    ratio_each = float(np.mean([r["imulab_cal"] / r["vqf_raw"] for r in rows]))
    vqf_ratio = float(np.mean([r["vqf_cal"] for r in rows]) / np.mean([r["vqf_raw"] for r in rows]))
    raw_ratio = float(np.mean([r["imulab_raw"] for r in rows]) / np.mean([r["vqf_raw"] for r in rows]))
    helped = [r["trial"] for r in rows if r["imulab_cal"] < r["imulab_raw"]]
    hurt = [r["trial"] for r in rows if r["imulab_cal"] > r["imulab_raw"]]
    header = (f"`{args.command}` — {datetime.date.today().isoformat()}; {os.cpu_count()} cores; load average at "
              f"the start {args.load}; {len(rows)} trials, {time.time() - started:.0f} s. For each trial the "
              f"calibration is learnt by `imulab calibrate-imu --method recording{' --cross-axis' if args.cross_axis else ''}` "
              f"from the other 17 trials' IMU "
              f"data (never the truth) and applied with `imulab fuse --no-mag --imu-cal`; `vqf.VQF` (default "
              f"parameters) 6D on the raw data in the same run. RMSE of the total error in degrees over the "
              f"movement phase, one constant heading offset removed (BROAD's 6D metric); \"own-data scale\" is "
              f"each trial calibrated alone, `gyro_matrix` diagonal − 1 with its σ (\"held\": not turned enough, "
              f"held at 1; \"held (σ)\": σ above 1 %, held at 1).")
    verdict = (f"Target, cross-validated: mean 6D with the learnt calibration ≤ {TARGET}× VQF's 6D on the raw "
               f"data: {ratio:.2f} — {'met' if ratio <= TARGET else '**not met**'} (mean of the per-trial ratios "
               f"{ratio_each:.2f}; imulab without the calibration {raw_ratio:.2f}; VQF with it {vqf_ratio:.2f}× "
               f"VQF without). The learnt calibration lowers "
               f"imulab's 6D error on {len(helped)} of {len(rows)} trials"
               + (f" (raises it on {', '.join(t[:2] for t in hurt)})" if hurt else "") + ".")
    text = "\n".join([header, "", table(rows, stab), "", verdict])
    print(text)
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump({"rows": rows, "stability": stab, "ratio": ratio, "ratio_each": ratio_each,
                       "vqf_ratio": vqf_ratio, "raw_ratio": raw_ratio}, f, indent=1)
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
