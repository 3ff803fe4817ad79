#!/usr/bin/env python3
"""Write core/tests/filter_broad_vqf.json: VQF's BROAD errors on the shortened sections that
core/tests/filter_broad.rs scores imulab on (the rest before the movement plus the first 60 s of
movement of two trials), so that test compares imulab with an independent filter on the same
samples instead of with its own earlier output.

    python3 benches/fusion/broad_section_vqf.py [--data DIR]

VQF (vqf.VQF, online, default parameters) 9D and 6D and vqf.offlineVQF 9D, scored with the
BROAD metrics of broad_reference.py (ENU, movement phase, 6D heading offset removed).
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import broad_reference as br  # noqa: E402  (installs numpy, pandas, vqf if missing)
import numpy as np  # noqa: E402

TRIALS = ["14_undisturbed_slow_translation_with_breaks_B", "32_disturbed_attached_magnet_1cm"]
MOVEMENT_SECS = 60.0
OUT = os.path.join(HERE, "..", "..", "core", "tests", "filter_broad_vqf.json")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=os.path.join(HERE, "..", "..", "..", "shared", "data", "broad"))
    args = ap.parse_args()
    import vqf
    import pandas as pd
    results = {}
    for trial in TRIALS:
        imu_path = os.path.join(args.data, trial + ".csv.gz")
        ts, gyr, acc, mag, q_ref, movement = br.read_trial(imu_path, os.path.join(args.data, trial + ".truth.csv.gz"))
        t = pd.read_csv(imu_path).to_numpy(dtype=float)[:, 0]
        start = int(np.argmax(movement))
        n = int(np.searchsorted(t, t[start] + MOVEMENT_SECS, side="right"))
        gyr, acc, mag = (np.ascontiguousarray(a[:n]) for a in (gyr, acc, mag))
        q_ref, movement = q_ref[:n], movement[:n]
        r = vqf.VQF(ts).updateBatch(gyr, acc, mag)
        off = vqf.offlineVQF(gyr, acc, mag, ts)
        results[trial] = {
            "samples": n,
            "vqf_9d_total_deg": br.score(r["quat9D"], q_ref, movement, False)["total_deg"],
            "vqf_6d_total_deg": br.score(r["quat6D"], q_ref, movement, True)["total_deg"],
            "offlinevqf_9d_total_deg": br.score(off["quat9D"], q_ref, movement, False)["total_deg"],
        }
        print(trial, results[trial])
    doc = {
        "generator": "benches/fusion/broad_section_vqf.py",
        "vqf_version": getattr(vqf, "__version__", "?"),
        "movement_secs": MOVEMENT_SECS,
        "trials": results,
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
