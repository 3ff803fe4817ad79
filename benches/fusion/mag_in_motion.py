#!/usr/bin/env python3
"""BROAD: the magnetic field seen through the optical truth, at rest vs in motion, and the
magnetometer's lag behind the gyro (why imulab's magnetometer gate trusts readings taken in
fast rotation less; BENCHMARKS.md, "How the filter defaults were chosen").

For every trial (or --trials PREFIX,...):
  - the field rotated into the truth's ENU frame, h = R_truth * m, averaged over the rest
    samples (|gyro| < 2 deg/s) and over the fast samples (|gyro| > 100 deg/s): norm (uT), dip
    (deg, positive down) and heading of its horizontal part (deg east of the truth's north);
  - the magnetometer's lag behind the gyro, from the sensor data alone: the shift L (samples,
    parabola-refined) that minimises |dm/dt + w(t - L) x m| over the samples turning faster than
    50 deg/s (a constant earth field seen from a turning body obeys dm/dt = -w x m).

  python3 benches/fusion/mag_in_motion.py [--data DIR] [--trials 08,21]
"""
import argparse
import glob
import os

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation


def field_stats(h):
    n = np.linalg.norm(h, axis=1)
    dip = np.degrees(np.arctan2(-h[:, 2], np.hypot(h[:, 0], h[:, 1])))
    heading = np.degrees(np.arctan2(h[:, 0], h[:, 1]))
    return n.mean(), dip.mean(), heading.mean()


def mag_lag_samples(gyr_rad, mag, fs):
    w = np.linalg.norm(gyr_rad, axis=1)
    dm = (mag[2:] - mag[:-2]) * (fs / 2.0)  # centred at i + 1
    sel = w[1:-1] > np.radians(50)
    lags = np.arange(-2, 8)
    cost = []
    for lag in lags:
        g = np.roll(gyr_rad, lag, axis=0)[1:-1]  # w[i + 1 - lag]
        e = dm + np.cross(g, mag[1:-1])
        cost.append((e[sel] ** 2).sum(1).mean())
    i = int(np.argmin(cost))
    frac = 0.0
    if 0 < i < len(cost) - 1:
        frac = 0.5 * (cost[i - 1] - cost[i + 1]) / (cost[i - 1] - 2 * cost[i] + cost[i + 1])
    return lags[i] + frac


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default = os.path.normpath(os.path.join(here, "..", "..", "..", "..", "shared", "data", "broad"))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=default if os.path.isdir(default) else None)
    ap.add_argument("--trials", default=None)
    args = ap.parse_args()
    if not args.data or not os.path.isdir(args.data):
        raise SystemExit("BROAD data not found; pass --data DIR")
    print("trial | rest: norm dip heading | fast: norm dip heading | mag lag behind gyro (ms)")
    for p in sorted(glob.glob(os.path.join(args.data, "*.csv.gz"))):
        if p.endswith(".truth.csv.gz"):
            continue
        name = os.path.basename(p)[: -len(".csv.gz")]
        if args.trials and not any(name.startswith(x) for x in args.trials.split(",")):
            continue
        imu = pd.read_csv(p).to_numpy(dtype=float)
        truth = pd.read_csv(p.replace(".csv.gz", ".truth.csv.gz")).to_numpy(dtype=float)
        t = imu[:, 0]
        fs = 1.0 / float(np.median(np.diff(t)))
        gyr = np.radians(imu[:, 1:4])
        mag = imu[:, 7:10]
        q = truth[:, 1:5]
        ok = np.all(np.isfinite(q), axis=1)
        w_deg = np.degrees(np.linalg.norm(gyr, axis=1))
        rot = Rotation.from_quat(np.c_[q[ok, 1:4], q[ok, 0]])  # scipy: scalar last
        h = np.full_like(mag, np.nan)
        h[ok] = rot.apply(mag[ok])
        rest = ok & (w_deg < 2.0)
        fast = ok & (w_deg > 100.0)
        r = field_stats(h[rest]) if rest.any() else (np.nan,) * 3
        f = field_stats(h[fast]) if fast.sum() > 100 else (np.nan,) * 3
        lag = mag_lag_samples(gyr, mag, fs)
        print(f"{name[:2]} | {r[0]:.1f} {r[1]:.1f} {r[2]:+.1f} | {f[0]:.1f} {f[1]:.1f} {f[2]:+.1f} | "
              f"{lag * 1000.0 / fs:.1f}")


if __name__ == "__main__":
    main()
