#!/usr/bin/env python3
"""BROAD reference figures: the published reference implementations on the same files, same metrics.

Runs, on every trial in ../shared/data/broad (or --data DIR):
  - vqf.VQF (online class, default parameters, updateBatch)     -> "vqf"      6D and 9D
  - vqf.offlineVQF (default parameters)                          -> "offlinevqf" 6D and 9D
  - ahrs.filters.Mahony (default gains k_P=1, k_I=0.3)           -> "ahrs-mahony" 6D and 9D
  - ahrs.filters.Madgwick (default gains 0.033 IMU / 0.041 MARG) -> "ahrs-madgwick" 6D and 9D
and scores them with BROAD's metrics (see ../shared/data/README.md): error quaternion in the
earth frame q_e = q_est * q_ref^-1 (ENU), over the movement phase (Movement == 1, truth not NaN),
RMSE of total 2 acos|w|, heading 2 atan|z/w|, inclination 2 acos sqrt(w^2 + z^2); for 6D one
constant heading offset per trial is removed first (circular mean of the heading error over the
movement phase).

--score-csv DIR also scores the quaternion CSVs imulab's Rust runner wrote (`NN_name.<filter>.<6d|9d>.csv`,
columns W,X,Y,Z in ENU) with these Python metrics, for the apples-to-apples cross-check.

Output: JSON on stdout (or --out FILE): {"trials": {trial: {"groups": [...], "results": {method: {"6d"|"9d":
{"total_deg","heading_deg","inclination_deg"}}}}}, "cross_check": {...}}.
"""
import argparse
import glob
import gzip
import json
import os
import subprocess
import sys


def ensure_packages():
    try:
        import numpy, scipy, pandas, vqf, ahrs  # noqa: F401
    except ImportError:
        subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet",
                               "numpy", "scipy", "pandas", "vqf", "ahrs"])


ensure_packages()
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

G = 9.80665  # the conversion the dataset README uses between g and m/s^2 (standard gravity)


def qmul(a, b):
    """Hamilton product of (N,4) arrays, scalar first."""
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ], axis=1)


def qconj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qz(angle):
    """Rotation about the earth's vertical (ENU z) by angle (rad), (N,4)."""
    angle = np.asarray(angle)
    return np.stack([np.cos(angle / 2), 0 * angle, 0 * angle, np.sin(angle / 2)], axis=-1)


def score(q_est_enu, q_ref_enu, movement, six_d):
    """BROAD metrics in degrees; q arrays (N,4) scalar first, ENU earth frame."""
    q_est = q_est_enu / np.linalg.norm(q_est_enu, axis=1, keepdims=True)
    ok = movement & np.all(np.isfinite(q_ref_enu), axis=1) & np.all(np.isfinite(q_est), axis=1)
    q_est, q_ref = q_est[ok], q_ref_enu[ok]
    e = qmul(q_est, qconj(q_ref))
    if six_d:
        heading = 2.0 * np.arctan2(e[:, 3], e[:, 0])  # signed heading error, rad
        offset = np.arctan2(np.mean(np.sin(heading)), np.mean(np.cos(heading)))
        # remove the constant offset: q_e' = rot_z(-offset) * q_e
        e = qmul(np.broadcast_to(qz(-offset), e.shape), e)
    w = np.abs(e[:, 0])
    z = e[:, 3]
    total = 2.0 * np.arccos(np.clip(w, -1.0, 1.0))
    heading = 2.0 * np.arctan(np.abs(z / w))
    inclination = 2.0 * np.arccos(np.clip(np.sqrt(e[:, 0] ** 2 + z ** 2), -1.0, 1.0))
    rms = lambda v: float(np.degrees(np.sqrt(np.mean(v ** 2))))  # noqa: E731
    return {"total_deg": rms(total), "heading_deg": rms(heading), "inclination_deg": rms(inclination)}


def read_trial(path_imu, path_truth):
    imu = pd.read_csv(path_imu).to_numpy(dtype=float)
    truth = pd.read_csv(path_truth).to_numpy(dtype=float)
    t = imu[:, 0]
    gyr = np.ascontiguousarray(np.radians(imu[:, 1:4]))
    acc = np.ascontiguousarray(imu[:, 4:7] * G)
    mag = np.ascontiguousarray(imu[:, 7:10])
    q_ref = truth[:, 1:5]
    movement = truth[:, 5] > 0.5
    ts = float(np.median(np.diff(t)))
    return ts, gyr, acc, mag, q_ref, movement


# ahrs's Mahony and Madgwick use Madgwick's earth frame: z up along the measured specific force
# and the field's horizontal part along x (north): NWU. q maps sensor to earth (q s q* = d).
ENU_FROM_NWU = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])  # +90 deg about z: x_nwu (N) -> y_enu


def nwu_to_enu(q):
    return qmul(np.broadcast_to(ENU_FROM_NWU, q.shape), q)


def run_methods(ts, gyr, acc, mag, with_ahrs):
    import vqf
    out = {}
    v = vqf.VQF(ts)
    r = v.updateBatch(gyr, acc, mag)
    out["vqf"] = {"6d": r["quat6D"], "9d": r["quat9D"]}
    r = vqf.offlineVQF(gyr, acc, mag, ts)
    out["offlinevqf"] = {"6d": r["quat6D"], "9d": r["quat9D"]}
    if with_ahrs:
        from ahrs.filters import Madgwick, Mahony
        freq = 1.0 / ts
        # ahrs's Mahony with a magnetometer comes out with x east (measured: read as NWU its 9D
        # heading errors are ~90 deg on every trial, read as ENU ~3 deg like imulab's Mahony),
        # so its output is taken as ENU. 6D: the frame's heading does not matter (z is up).
        out["ahrs-mahony"] = {
            "6d": Mahony(gyr=gyr, acc=acc, frequency=freq).Q,
            "9d": Mahony(gyr=gyr, acc=acc, mag=mag, frequency=freq).Q,
        }
        out["ahrs-madgwick"] = {
            "6d": nwu_to_enu(Madgwick(gyr=gyr, acc=acc, frequency=freq).Q),
            "9d": nwu_to_enu(Madgwick(gyr=gyr, acc=acc, mag=mag, frequency=freq).Q),
        }
    return out


def _ancestors(path):
    path = os.path.abspath(path)
    while True:
        yield path
        parent = os.path.dirname(path)
        if parent == path:
            return
        path = parent


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    # ../shared/data/broad relative to the project root, found walking up (as the Rust tests do).
    default_data = next((os.path.join(a, "shared", "data", "broad") for a in _ancestors(root)
                         if os.path.isdir(os.path.join(a, "shared", "data", "broad"))), None)
    ap.add_argument("--data", default=default_data)
    ap.add_argument("--out", default="-")
    ap.add_argument("--no-ahrs", action="store_true", help="skip ahrs Mahony/Madgwick (slow, pure Python)")
    ap.add_argument("--score-csv", default=None, help="also score the Rust runner's quaternion CSVs in DIR")
    ap.add_argument("--trials", default=None, help="comma-separated trial name prefixes (default all)")
    ap.add_argument("--reversed", action="store_true",
                    help="run every method on each trial time-reversed (as imulab's broad runner "
                         "--reversed: samples in reverse order, sample k carrying -gyro of k+1; "
                         "repeated magnetometer readings kept, VQF's batch API takes no gaps) and "
                         "score the estimates reversed back")
    args = ap.parse_args()
    if not args.data or not os.path.isdir(args.data):
        sys.exit("BROAD data not found (../shared/data/broad); pass --data DIR")

    with open(os.path.join(args.data, "trials.json")) as f:
        meta = json.load(f)["trials"]
    result = {"trials": {}, "cross_check": {}}
    paths = sorted(p for p in glob.glob(os.path.join(args.data, "*.csv.gz")) if not p.endswith(".truth.csv.gz"))
    for p in paths:
        name = os.path.basename(p)[: -len(".csv.gz")]
        if args.trials and not any(name.startswith(x) for x in args.trials.split(",")):
            continue
        ts, gyr, acc, mag, q_ref, movement = read_trial(p, p.replace(".csv.gz", ".truth.csv.gz"))
        entry = {"groups": meta.get(name, {}).get("groups", []), "results": {}}
        if args.reversed:
            gyr_rev = np.ascontiguousarray(-np.vstack([gyr[1:], gyr[-1:]])[::-1])
            methods = run_methods(ts, gyr_rev, np.ascontiguousarray(acc[::-1]),
                                  np.ascontiguousarray(mag[::-1]), not args.no_ahrs)
            methods = {m: {d: q[::-1] for d, q in quats.items()} for m, quats in methods.items()}
        else:
            methods = run_methods(ts, gyr, acc, mag, not args.no_ahrs)
        for method, quats in methods.items():
            entry["results"][method] = {
                d: score(q, q_ref, movement, d == "6d") for d, q in quats.items()}
        if args.score_csv:
            for csv in sorted(glob.glob(os.path.join(args.score_csv, name + ".*.csv*"))):
                base = os.path.basename(csv)
                parts = base.split(".")
                filt, dim = parts[1], parts[2]
                q = pd.read_csv(csv)[["W", "X", "Y", "Z"]].to_numpy(dtype=float)
                result["cross_check"].setdefault(name, {}).setdefault(filt, {})[dim] = score(
                    q, q_ref, movement, dim == "6d")
        result["trials"][name] = entry
        print(f"{name}: vqf 9D {entry['results']['vqf']['9d']['total_deg']:.3f} deg, "
              f"6D {entry['results']['vqf']['6d']['total_deg']:.3f} deg", file=sys.stderr)
    text = json.dumps(result, indent=1)
    if args.out == "-":
        print(text)
    else:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
