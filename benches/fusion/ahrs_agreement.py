#!/usr/bin/env python3
"""imulab's Mahony and Madgwick against the `ahrs` package's (same gains) on the BROAD trials.

Both implementations run on the same files with the same gains and the same start orientation;
both are scored with BROAD's metrics (shared/data/README.md): error quaternion in the earth
frame q_e = q_est ⊗ q_ref⁻¹, RMSE over the movement phase of total 2·acos|w|, heading
2·atan|z/w| and inclination 2·acos√(w²+z²); 6D results first lose one constant heading offset
per trial (circular mean of the heading error over the movement phase). Target: imulab's total
RMSE within 1 % of ahrs's.

imulab runs through `core/examples/fuse_file.rs` (built here with cargo, release) with
`--every-mag`: like ahrs it uses every magnetometer reading, also BROAD's repeated
(sample-and-hold) ones; Mahony in its published form (`reference_form = 1`: error at the
previous orientation, plain m × ŵ field term, first-order step, as ahrs), or imulab's own with
--mahony-imulab-form. ahrs runs sample by sample (updateIMU / updateMARG) from the same
first orientation, converted into each ahrs filter's own earth frame: Madgwick works in
North-West-Up (field along x), ahrs's Mahony in East-North-Up (field along y).

The metrics here are a minimal copy of BROAD's rules, written before the `best` engineer's
`core/src/filter/metrics.rs` / `broad_reference.py` landed: unify with those.

Usage: python3 benches/fusion/ahrs_agreement.py [--broad DIR] [--trials N]
       [--filter mahony|madgwick] [--mode 9D|6D] [--out FILE.md]
ahrs is slow (≈ 0.3–1 ms per sample and filter, 18 trials ≈ 1 M samples): the whole run takes
tens of minutes; --filter/--mode split it over processes.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:
    import numpy as np
    import pandas as pd
    import ahrs  # noqa: F401
    from ahrs.filters import Madgwick, Mahony
except ImportError:  # a fresh machine
    subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "numpy", "pandas", "ahrs"])
    import numpy as np
    import pandas as pd
    import ahrs  # noqa: F401
    from ahrs.filters import Madgwick, Mahony

ROOT = Path(__file__).resolve().parents[2]
DEG = 180.0 / math.pi
G = 9.80665

# The same gains on both sides (imulab's defaults).
MAHONY_KP = 1.0
MAHONY_KI = 0.05
MADGWICK_BETA = 0.041
# imulab's Mahony runs in its published form (`reference_form`, as ahrs) unless
# --mahony-imulab-form asks for imulab's own (heading-only field term, predict-then-correct).
IMULAB_FORM = False


def find_broad(arg):
    if arg:
        return Path(arg)
    for d in [ROOT, *ROOT.parents]:
        p = d / "shared" / "data" / "broad"
        if p.is_dir():
            return p
    return None


# Quaternions are (w, x, y, z) arrays, Hamilton.
def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def qconj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rot_z(angle):
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


# enu_from_nwu: north (x of NWU) is y of ENU: +90° about z.
ENU_FROM_NWU = rot_z(math.pi / 2)
NWU_FROM_ENU = qconj(ENU_FROM_NWU)


def broad_errors(q_est, q_ref, movement, six_d):
    """(total, heading, inclination) RMSE in degrees over the movement phase."""
    ok = movement & np.all(np.isfinite(q_ref), axis=1) & np.all(np.isfinite(q_est), axis=1)
    qe = qmul(q_est[ok], qconj(q_ref[ok]))
    qe = qe / np.linalg.norm(qe, axis=1, keepdims=True)
    if six_d:
        heading = 2.0 * np.arctan2(qe[:, 3], qe[:, 0])
        offset = math.atan2(np.mean(np.sin(heading)), np.mean(np.cos(heading)))
        qe = qmul(np.broadcast_to(rot_z(-offset), qe.shape), qe)
    w, z = np.abs(qe[:, 0]), qe[:, 3]
    total = 2.0 * np.arccos(np.clip(w, -1.0, 1.0))
    heading = 2.0 * np.arctan(np.abs(z / w))
    incl = 2.0 * np.arccos(np.clip(np.sqrt(qe[:, 0] ** 2 + z**2), -1.0, 1.0))
    rmse = lambda e: float(np.sqrt(np.mean(e**2)) * DEG)  # noqa: E731
    return rmse(total), rmse(heading), rmse(incl)


def read_imu(path):
    d = pd.read_csv(path).to_numpy(dtype=float)
    t = d[:, 0]
    gyr = d[:, 1:4] / DEG
    acc = d[:, 4:7] * G
    mag = d[:, 7:10]
    return t, gyr, acc, mag


def read_truth(path):
    d = pd.read_csv(path).to_numpy(dtype=float)
    return d[:, 1:5], d[:, 5] == 1


def read_quats(path):
    return pd.read_csv(path).to_numpy(dtype=float)[:, 1:5]


def run_imulab(exe, imu_path, name, six_d, out):
    args = [str(exe), str(imu_path), "--filter", name, "--frame", "enu", "--every-mag", "--out", str(out)]
    if six_d:
        args.append("--no-mag")
    if name == "mahony":
        args += ["--set", f"kp_per_s={MAHONY_KP}", "--set", f"ki_per_s2={MAHONY_KI}"]
        args += ["--set", f"reference_form={0 if IMULAB_FORM else 1}"]
    else:
        args += ["--set", f"beta_rad_per_s={MADGWICK_BETA}"]
    subprocess.run(args, check=True, stderr=subprocess.DEVNULL)
    return read_quats(out)


def run_ahrs(name, six_d, t, gyr, acc, mag, q0_enu):
    """ahrs's filter sample by sample from q0 (ENU); returns ENU quaternions."""
    n = len(t)
    rate = 1.0 / float(np.median(np.diff(t)))
    q = np.zeros((n, 4))
    if name == "mahony":
        f = Mahony(k_P=MAHONY_KP, k_I=MAHONY_KI, frequency=rate)
        q[0] = q0_enu  # ahrs's Mahony: z up, field along y: ENU.
    else:
        f = Madgwick(gain=MADGWICK_BETA, frequency=rate)
        q[0] = qmul(NWU_FROM_ENU, q0_enu)  # Madgwick: NWU.
    for k in range(1, n):
        dt = t[k] - t[k - 1]
        if six_d:
            q[k] = f.updateIMU(q[k - 1], gyr[k], acc[k], dt=dt)
        else:
            q[k] = f.updateMARG(q[k - 1], gyr[k], acc[k], mag[k], dt=dt)
    if name == "madgwick":
        q = qmul(np.broadcast_to(ENU_FROM_NWU, q.shape), q)
    return q


def build_example():
    subprocess.check_call(
        ["cargo", "build", "--release", "-q", "-p", "imulab_core", "--example", "fuse_file"], cwd=ROOT
    )
    return ROOT / "target" / "release" / "examples" / "fuse_file"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--broad", help="BROAD directory (default: shared/data/broad above the repo)")
    ap.add_argument("--trials", type=int, default=0, help="only the first N trials")
    ap.add_argument("--filter", choices=["mahony", "madgwick"], help="only this filter")
    ap.add_argument("--mode", choices=["9D", "6D"], help="only this mode")
    ap.add_argument("--out", help="also write the markdown table here")
    ap.add_argument(
        "--mahony-imulab-form", action="store_true", help="run imulab's Mahony in its own form, not the published one"
    )
    args = ap.parse_args()
    global IMULAB_FORM
    IMULAB_FORM = args.mahony_imulab_form
    broad = find_broad(args.broad)
    if broad is None or not broad.is_dir():
        print("BROAD data not found (shared/data/broad): nothing to compare", file=sys.stderr)
        return 0
    groups = json.loads((broad / "trials.json").read_text())["trials"]
    trials = sorted(p.name[: -len(".csv.gz")] for p in broad.glob("*.csv.gz") if ".truth." not in p.name)
    if args.trials:
        trials = trials[: args.trials]
    exe = build_example()
    tmp = Path(tempfile.mkdtemp(prefix="imulab-ahrs-"))
    started = time.time()
    rows = []
    for trial in trials:
        t, gyr, acc, mag = read_imu(broad / f"{trial}.csv.gz")
        q_ref, movement = read_truth(broad / f"{trial}.truth.csv.gz")
        group = "disturbed" if "disturbed" in groups.get(trial, {}).get("groups", []) else "undisturbed"
        for name in [args.filter] if args.filter else ["mahony", "madgwick"]:
            for six_d in [args.mode == "6D"] if args.mode else [False, True]:
                ours = run_imulab(exe, broad / f"{trial}.csv.gz", name, six_d, tmp / "ours.csv")
                theirs = run_ahrs(name, six_d, t, gyr, acc, mag, ours[0])
                e_ours = broad_errors(ours, q_ref, movement, six_d)
                e_theirs = broad_errors(theirs, q_ref, movement, six_d)
                rel = abs(e_ours[0] - e_theirs[0]) / e_theirs[0]
                rows.append((trial, group, name, "6D" if six_d else "9D", e_ours, e_theirs, rel))
                print(
                    f"{trial:45s} {name:8s} {'6D' if six_d else '9D'}  imulab {e_ours[0]:7.3f}°  "
                    f"ahrs {e_theirs[0]:7.3f}°  diff {100 * rel:6.2f} %",
                    flush=True,
                )
    lines = [
        f"BROAD, {len(trials)} trials, imulab (fuse_file --every-mag) vs ahrs {ahrs.__version__}: "
        f"Mahony k_P={MAHONY_KP} k_I={MAHONY_KI} ({'imulab' if IMULAB_FORM else 'published'} form), "
        f"Madgwick β={MADGWICK_BETA}; total / heading / "
        "inclination RMSE in degrees, 6D heading-aligned.",
        "",
        "| filter | mode | group | imulab total | ahrs total | imulab heading | ahrs heading | "
        "imulab incl. | ahrs incl. | mean |diff| of total | max |diff| |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in ["mahony", "madgwick"]:
        for mode in ["9D", "6D"]:
            for group in ["undisturbed", "disturbed", "all"]:
                sel = [r for r in rows if r[2] == name and r[3] == mode and (group == "all" or r[1] == group)]
                if not sel:
                    continue
                mean = lambda i, j: np.mean([r[i][j] for r in sel])  # noqa: E731
                rel = [r[6] for r in sel]
                lines.append(
                    f"| {name} | {mode} | {group} | {mean(4, 0):.3f} | {mean(5, 0):.3f} | "
                    f"{mean(4, 1):.3f} | {mean(5, 1):.3f} | {mean(4, 2):.3f} | {mean(5, 2):.3f} | "
                    f"{100 * np.mean(rel):.2f} % | {100 * np.max(rel):.2f} % |"
                )
    lines.append("")
    lines.append(f"({time.time() - started:.0f} s)")
    text = "\n".join(lines)
    print()
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
