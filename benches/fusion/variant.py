#!/usr/bin/env python3
"""A quick score of imulab parameter variants against its defaults, for exploring a change
before the full benchmarks (sweep.sh, cv.sh) are run.

For each seed set of the simulator sweep (--seed-sets, default "1,0": set 1 is the one the
gyro error model's parameters are chosen on, set 0 the table's, never tuned on) the Rust runner
(`sim_sweep`) scores the defaults (every filter of the family) and each variant (imulab only),
VQF runs once on the same cells (benches/fusion/sim_sweep.py --no-offline), and one line per
variant gives imulab 9D's geometric mean over the best other family filter per cell and over
VQF, the cells where imulab 9D is ≤ them, 6D's ratio to VQF and the mean bias error at 60 s.
With --broad the 18 BROAD trials are run forward and time-reversed (`broad`), against VQF from
benches/fusion/broad_reference.py --no-ahrs on the same files: 9D mean × VQF (undisturbed /
disturbed / all) and 6D, both directions. Nothing is written to BENCHMARKS.md: the numbers are
for choosing what to run fully, and set 1 is the tuning figure, set 0 and BROAD the held-out
ones.

    cargo build --release -p imulab_core --example sim_sweep --example broad
    python3 benches/fusion/variant.py [--seed-sets 1,0] [--grades a,b] [--cells x,y] [--broad] \\
        "name=value[,name=value...]" ...

Each positional argument is one variant (its --param settings, comma-separated). Runs are cached
under --out (default target/fusion-variant/), keyed by the runner binaries' content hashes, so
only new variants run after a rebuild of the same code.
"""
import argparse
import hashlib
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FAMILY = ("mahony", "madgwick", "eskf")


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:12]


def cached(path, command):
    """Run `command` (writing `path`) unless `path` exists; return the parsed JSON."""
    if not os.path.exists(path):
        subprocess.run(command, check=True, stderr=subprocess.DEVNULL, cwd=ROOT)
    with open(path) as f:
        return json.load(f)


def param_args(variant):
    out = []
    for kv in filter(None, variant.split(",")):
        out += ["--param", kv]
    return out


def key_of(*parts):
    return hashlib.sha256("|".join(parts).encode()).hexdigest()[:12]


def sweep_line(var, base, vqf):
    wins_best = wins_vqf = wins_6d = 0
    logs_best, logs_vqf, logs_6d, bias = [], [], [], []
    for k, c in var.items():
        if c.get("clean"):
            continue
        r, b, v = c["results"]["imulab"], base[k]["results"], vqf[k]["results"]["vqf"]
        i9, i6 = r["9d"]["all"]["total_deg"], r["6d"]["all"]["total_deg"]
        best = min(b[f]["9d"]["all"]["total_deg"] for f in FAMILY if f in b)
        v9, v6 = v["9d"]["all"]["total_deg"], v["6d"]["all"]["total_deg"]
        wins_best += i9 <= best
        wins_vqf += i9 <= v9
        wins_6d += i6 <= v6
        logs_best.append(math.log(i9 / best))
        logs_vqf.append(math.log(i9 / v9))
        logs_6d.append(math.log(i6 / v6))
        bias.append(r["9d"]["bias_error_60s_deg_per_s"])
    n = len(logs_best)
    g = lambda xs: math.exp(sum(xs) / len(xs))  # noqa: E731
    return (f"9D ×best {g(logs_best):.3f} (≤ in {wins_best}/{n}), ×VQF {g(logs_vqf):.3f} "
            f"(≤ in {wins_vqf}/{n}); 6D ×VQF {g(logs_6d):.3f} (≤ in {wins_6d}/{n}); "
            f"bias at 60 s {sum(bias) / n:.3f} °/s")


def broad_line(runs, refs):
    out = []
    for direction in ("forward", "reversed"):
        trials, ref = runs[direction]["trials"], refs[direction]["trials"]

        def ratio(dim, group):
            keys = [k for k, t in trials.items() if group in t["groups"]]
            num = sum(trials[k]["results"]["imulab"][dim]["total_deg"] for k in keys)
            return num / sum(ref[k]["results"]["vqf"][dim]["total_deg"] for k in keys)

        out.append(f"{direction} 9D {ratio('9d', 'undisturbed'):.3f} / "
                   f"{ratio('9d', 'disturbed'):.3f} / {ratio('9d', 'all_trials'):.3f}, "
                   f"6D {ratio('6d', 'all_trials'):.3f}")
    return "; ".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("variants", nargs="*", help="NAME=VALUE[,NAME=VALUE...] per variant")
    ap.add_argument("--seed-sets", default="1,0")
    ap.add_argument("--grades", default=None)
    ap.add_argument("--cells", default=None)
    ap.add_argument("--broad", action="store_true", help="also BROAD, forward and reversed")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "fusion-variant"))
    args = ap.parse_args()
    examples = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                            "release", "examples")
    sweep_bin, broad_bin = os.path.join(examples, "sim_sweep"), os.path.join(examples, "broad")
    os.makedirs(args.out, exist_ok=True)
    subset = []
    if args.grades:
        subset += ["--grades", args.grades]
    if args.cells:
        subset += ["--cells", args.cells]
    variants = [""] + args.variants
    label = lambda v: v or "defaults"  # noqa: E731
    for s in args.seed_sets.split(","):
        tag = key_of(sha(sweep_bin), s, *subset)
        dump = os.path.join(args.out, f"dump-{tag}")
        os.makedirs(dump, exist_ok=True)
        base_path = os.path.join(args.out, f"sweep-{tag}-defaults.json")
        base_raw = cached(base_path, [sweep_bin, "--seed-set", s, "--out", base_path,
                                      "--dump", dump] + subset)
        vqf_path = os.path.join(args.out, f"vqf-{tag}.json")
        vqf_raw = cached(vqf_path, [sys.executable, os.path.join(HERE, "sim_sweep.py"),
                                    base_path, "--dump", dump, "--out", vqf_path,
                                    "--no-offline"])
        by_cell = lambda d: {(c["grade"], c["cell"]): c for c in d["cells"]}  # noqa: E731
        base, vqf = by_cell(base_raw), by_cell(vqf_raw)
        for v in variants:
            path = os.path.join(args.out, f"sweep-{tag}-{key_of(v)}.json")
            var = base if not v else by_cell(cached(
                path, [sweep_bin, "--seed-set", s, "--filter", "imulab", "--out", path]
                + subset + param_args(v)))
            print(f"set {s} {label(v)}: {sweep_line(var, base, vqf)}", flush=True)
    if args.broad:
        ref_hash = sha(os.path.join(HERE, "broad_reference.py"))
        refs = {}
        for direction in ("forward", "reversed"):
            path = os.path.join(args.out, f"broad-reference-{ref_hash}-{direction}.json")
            flags = ["--reversed"] if direction == "reversed" else []
            refs[direction] = cached(path, [sys.executable,
                                            os.path.join(HERE, "broad_reference.py"),
                                            "--no-ahrs", "--out", path] + flags)
        for v in variants:
            runs = {}
            for direction in ("forward", "reversed"):
                path = os.path.join(args.out,
                                    f"broad-{sha(broad_bin)}-{key_of(v)}-{direction}.json")
                flags = ["--reversed"] if direction == "reversed" else []
                runs[direction] = cached(path, [broad_bin, "--filter", "imulab", "--out", path]
                                         + flags + param_args(v))
            print(f"BROAD {label(v)}: {broad_line(runs, refs)}", flush=True)


if __name__ == "__main__":
    main()
