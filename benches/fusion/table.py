#!/usr/bin/env python3
"""Merge the Rust runner's and the Python reference script's BROAD results into Markdown tables
and write them into BENCHMARKS.md between `<!-- fusion:begin -->` and `<!-- fusion:end -->`
(appending a section when the markers are absent). Also prints the tables."""
import argparse
import datetime
import json
import os
import platform
import re

REF_ORDER = ["vqf", "offlinevqf", "ahrs-mahony", "ahrs-madgwick"]


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("imulab")
    ap.add_argument("reference")
    ap.add_argument("--benchmarks", default=None)
    ap.add_argument("--command", default="bash benches/fusion/run.sh")
    ap.add_argument("--load", default=None, help="load average while the runner ran")
    a = ap.parse_args()
    ours = json.load(open(a.imulab))["trials"]
    ref = json.load(open(a.reference))
    trials = sorted(set(ours) & set(ref["trials"]))
    res = {t: {**ref["trials"][t]["results"], **ours[t]["results"]} for t in trials}
    groups = {t: ref["trials"][t]["groups"] for t in trials}
    our_methods = list(ours[trials[0]]["results"].keys())
    methods = [m for m in REF_ORDER if m in res[trials[0]]] + our_methods
    lines = []
    lines.append(f"`{a.command}` — {datetime.date.today()}, {platform.machine()}; "
                 f"{len(trials)} trials; total/heading/inclination RMSE in degrees over the "
                 "movement phase (BROAD's metrics; 6D with the constant heading offset removed). "
                 "Reference implementations run in the same benchmark run on the same files. "
                 "imulab's parameters: its defaults, one set for all trials, chosen looking at "
                 "these trials (and, for the gyro error model's, at the simulator's sweep): a "
                 "tuned figure, not an accuracy. The accuracy on BROAD is the cross-validated "
                 "one (\"BROAD, cross-validated\" at the top of this file).")
    lines.append("")
    for dim in ["9d", "6d"]:
        lines.append(f"**{dim.upper()}, mean over the group** (total / heading / inclination; "
                     "× = total relative to `vqf`, for `imulab-offline` to `offlinevqf`)")
        lines.append("")
        lines.append("| method | undisturbed (11) | × | disturbed (7) | × | all (18) | × |")
        lines.append("|---|---|---:|---|---:|---|---:|")
        for m in methods:
            cells = []
            for g in ["undisturbed", "disturbed", "all_trials"]:
                ts = [t for t in trials if g in groups[t] and dim in res[t].get(m, {})
                      and res[t][m][dim]]
                if not ts:
                    cells += ["", ""]
                    continue
                tot = mean([res[t][m][dim]["total_deg"] for t in ts])
                head = mean([res[t][m][dim]["heading_deg"] for t in ts])
                inc = mean([res[t][m][dim]["inclination_deg"] for t in ts])
                base = "offlinevqf" if m.endswith("-offline") else "vqf"
                v = mean([res[t][base][dim]["total_deg"] for t in ts])
                cells += [f"{tot:.3f} / {head:.3f} / {inc:.3f}", f"{tot / v:.2f}"]
            if any(cells):
                lines.append(f"| `{m}` | " + " | ".join(cells) + " |")
        lines.append("")
    lines.append("**Per trial, total RMSE (°), 9D / 6D**")
    lines.append("")
    lines.append("| trial | " + " | ".join(f"`{m}`" for m in methods) + " |")
    lines.append("|---|" + "---:|" * len(methods))
    for t in trials:
        row = []
        for m in methods:
            r = res[t].get(m, {})
            row.append(" / ".join(f"{r[d]['total_deg']:.2f}" if r.get(d) else "–"
                                  for d in ["9d", "6d"]))
        lines.append(f"| {t} | " + " | ".join(row) + " |")
    lines.append("")
    cc = ref.get("cross_check", {})
    diffs = []
    dump = {}
    try:
        dump = json.load(open(a.imulab.replace("imulab.json", "dump.json")))["trials"]
    except (OSError, KeyError, ValueError):
        pass
    for t, fs in cc.items():
        for f, dims in fs.items():
            for d, v in dims.items():
                r = dump.get(t, ours.get(t, {})).get("results", {}).get(f, {}).get(d)
                if r:
                    diffs += [abs(r[k] - v[k]) for k in ["total_deg", "heading_deg", "inclination_deg"]]
    if diffs:
        lines.append(f"Metrics cross-check: imulab's quaternions on {len(cc)} trials scored by the "
                     f"Rust metrics and by the Python (numpy) metrics differ by at most "
                     f"{max(diffs):.1e}° over {len(diffs)} figures.")
        lines.append("")
    speeds = []
    for m in our_methods:
        for d in ["9d", "6d"]:
            v = sorted(res[t][m][d]["samples_per_sec"] for t in trials
                       if res[t].get(m, {}).get(d) and "samples_per_sec" in res[t][m][d])
            if v:
                speeds.append(f"`{m}` {d.upper()} {v[len(v) // 2] / 1e6:.1f} M")
    if speeds:
        lines.append("Throughput of `run_filter` in the runner (one core, release, median over the "
                     "trials, samples/s; the criterion bench is `core/benches/filters.rs`): "
                     + ", ".join(speeds) + "."
                     + (f" Load average when the runner ran: {a.load} on {os.cpu_count()} "
                        "cores, so these are pessimistic." if a.load else ""))
        lines.append("")
    text = "\n".join(lines)
    print(text)
    if a.benchmarks:
        with open(a.benchmarks) as f:
            doc = f.read()
        block = f"<!-- fusion:begin -->\n{text}\n<!-- fusion:end -->"
        if "<!-- fusion:begin -->" in doc:
            doc = re.sub(r"<!-- fusion:begin -->.*?<!-- fusion:end -->", lambda _: block, doc,
                         flags=re.S)
        else:
            doc = doc.rstrip() + "\n\n## Orientation accuracy on BROAD, tuned (every filter)\n" + block + "\n"
        with open(a.benchmarks, "w") as f:
            f.write(doc)


if __name__ == "__main__":
    main()
