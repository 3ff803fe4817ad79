#!/usr/bin/env python3
"""BROAD scored by cross-validation: imulab's parameters chosen without the trials they score.

imulab's defaults were chosen by looking at the same 18 BROAD trials the fusion table scores, so
that table's figure is a tuned figure, not an accuracy. This script runs a grid of candidate
parameter sets (benches/fusion/cv_grid.json; candidate 0 = the defaults) through the Rust runner
(`core/examples/broad.rs`, forward with `--offline`, and `--reversed`), then for every fold of a
leave-one-group-out split chooses the candidate with the lowest mean total RMSE (forward; the sum
of the 9D and 6D means, cv_grid.json "select") over the trials *outside* the fold and scores the
fold's trials with it. Two splits:
  - motion: leave one motion/disturbance group out (slow rotation, fast rotation, translation,
    combined, tapping, vibration, magnets), derived from trials.json's groups;
  - recording: leave one recording letter out (A, B, C; trials without a letter form one fold).
VQF and offlineVQF (benches/fusion/broad_reference.py --no-ahrs, forward and --reversed) run on
the same files in the same run; metrics and ratios as in table.py (BROAD's RMSEs in degrees, a
group's ratio is the mean of imulab's RMSEs over the mean of VQF's on the same trials).

Every run's JSON is cached under --cache, keyed by the runner binary's and the reference
script's content hashes and the candidate's parameters, so a rerun after a rebuild reruns all.

    python3 benches/fusion/broad_cv.py [--benchmarks BENCHMARKS.md] [--load "l1 l5 l15"]
"""
import argparse
import datetime
import hashlib
import itertools
import json
import os
import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
START, END = "<!-- broad-cv:start -->", "<!-- broad-cv:end -->"


def machine():
    """The machine running the script, as the table names it: "2 cores, 24 GB" (memory rounded up, as `free -g`
    + 1 in benches/scale/run.sh)."""
    gb = None
    try:
        with open("/proc/meminfo") as f:
            kb = next(int(line.split()[1]) for line in f if line.startswith("MemTotal:"))
        gb = kb // (1024 * 1024) + 1
    except (OSError, StopIteration, ValueError):
        pass
    return f"{os.cpu_count()} cores" + (f", {gb} GB" if gb else "")


# Where the table goes when BENCHMARKS.md has no markers yet: before the tuned BROAD section.
SECTION = "### BROAD, cross-validated"
NEXT_SECTION = "## Orientation accuracy on BROAD, tuned"

# The targets the cross-validated figures are held against.
TARGET_9D = 0.85       # 9D total ≤ 0.85× VQF: mean over all, undisturbed and disturbed
TARGET_6D = 1.0        # 6D total ≤ 1.0× VQF (all 18)
TARGET_OFFLINE = 0.85  # offline 9D total ≤ 0.85× offlineVQF (all 18)
TARGET_REVERSED = 0.05  # reversed ×VQF within 0.05 of forward ×VQF (9D and 6D, all 18)


def mean(xs):
    xs = list(xs)
    return sum(xs) / len(xs) if xs else float("nan")


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:12]


def find_data():
    p = ROOT
    while True:
        d = os.path.join(p, "shared", "data", "broad")
        if os.path.isdir(d):
            return d
        if os.path.dirname(p) == p:
            return None
        p = os.path.dirname(p)


# ---------------------------------------------------------------------------- candidates, folds

def candidates(grid):
    names = list(grid["grid"])
    out = [{"id": 0, "params": [], "label": "defaults"}]
    for i, vals in enumerate(itertools.product(*(grid["grid"][n] for n in names)), start=1):
        params = list(zip(names, vals))
        label = " ".join(f"{grid['abbrev'].get(n, n)}={v:g}" for n, v in params)
        out.append({"id": i, "params": params, "label": label})
    return out


def motion_folds(trials, meta, rules):
    """fold name per trial, from the trials.json groups and the rules in cv_grid.json."""
    cat = {g["name"]: g["category"] for g in meta["groups"]}
    out = {}
    for t in trials:
        gs = meta["trials"][t]["groups"]
        key = None
        for c in rules["categories"]:
            key = next((g for g in gs if cat.get(g) == c), None)
            if key:
                break
        if key is None:
            sys.exit(f"{t}: no group of categories {rules['categories']} in trials.json")
        if key in rules.get("split_by", {}):
            sub = next((g for g in gs if cat.get(g) == rules["split_by"][key]), None)
            key = f"{sub}_{key}" if sub else key
        out[t] = rules.get("merge", {}).get(key, key)
    return out


def recording_folds(trials, rules):
    out = {}
    for t in trials:
        m = re.search(rules["pattern"], t)
        out[t] = m.group(1) if m else rules["no_letter"]
    return out


# ---------------------------------------------------------------------------------------- runs

RUN_SECS = []  # wall-clock seconds of every run, measured when it ran (kept beside the cache)


def run_cached(cmd, path, log):
    if os.path.exists(path):
        try:
            RUN_SECS.append(float(open(path + ".secs").read()))
        except (OSError, ValueError):
            pass
        return json.load(open(path))
    t0 = time.time()
    tmp = path + ".tmp"
    r = subprocess.run(cmd + ["--out", tmp], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed (exit {r.returncode}):\n{r.stderr}")
    os.replace(tmp, path)
    with open(path + ".secs", "w") as f:
        f.write(f"{time.time() - t0:.3f}")
    RUN_SECS.append(time.time() - t0)
    log(f"  {os.path.basename(path)}: {time.time() - t0:.1f} s")
    return json.load(open(path))


def run_all(a, cands, log):
    bin_hash = sha(a.bin)
    ref_script = os.path.join(HERE, "broad_reference.py")
    try:
        from importlib.metadata import version
        vqf_version = version("vqf")
    except Exception:  # noqa: BLE001 - only part of a cache key
        vqf_version = "unknown"
    ref_hash = hashlib.sha256(f"{sha(ref_script)} {vqf_version} {a.data}".encode()).hexdigest()[:12]
    d = os.path.join(a.cache, f"bin-{bin_hash}")
    os.makedirs(d, exist_ok=True)
    ref = {}
    for direction, extra in [("forward", []), ("reversed", ["--reversed"])]:
        path = os.path.join(a.cache, f"reference-{ref_hash}-{direction}.json")
        ref[direction] = run_cached([sys.executable, ref_script, "--no-ahrs", "--data", a.data]
                                    + extra, path, log)["trials"]

    def one(job):
        c, direction = job
        key = hashlib.sha256(json.dumps([a.data, c["params"]]).encode()).hexdigest()[:10]
        cmd = [a.bin, "--data", a.data, "--filter", a.filter]
        for n, v in c["params"]:
            cmd += ["--param", f"{n}={v}"]
        cmd += ["--offline"] if direction == "forward" else ["--reversed"]
        return job, run_cached(cmd, os.path.join(d, f"{key}-{direction}.json"), log)["trials"]

    jobs = [(c, dr) for c in cands for dr in ["forward", "reversed"]]
    ours = {}
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        for (c, dr), res in ex.map(one, jobs):
            ours[(c["id"], dr)] = res
    return ours, ref, bin_hash


# ------------------------------------------------------------------------------------- scoring

# (column, our method, reference method, dimension, metric)
METRICS = [
    ("9d", "imulab", "vqf", "9d", "total_deg"),
    ("6d", "imulab", "vqf", "6d", "total_deg"),
    ("off9d", "imulab-offline", "offlinevqf", "9d", "total_deg"),
    ("inc9d", "imulab", "vqf", "9d", "inclination_deg"),
]


def fig(res, method, dim, metric):
    r = res.get("results", {}).get(method, {}).get(dim)
    return r[metric] if r else float("nan")


def per_trial(ours, ref, trials, choice):
    """{direction: {trial: {col: (ours, reference)}}} for a candidate id per trial."""
    out = {}
    for dr in ["forward", "reversed"]:
        out[dr] = {}
        for t in trials:
            o = ours[(choice[t], dr)][t]
            row = {}
            for col, m, rm, dim, metric in METRICS:
                if dr == "reversed" and col == "off9d":
                    continue  # the offline smoother runs both directions already
                row[col] = (fig(o, m, dim, metric), fig(ref[dr][t], rm, dim, metric))
            out[dr][t] = row
    return out


def agg(rows, ts, col):
    o = mean(rows[t][col][0] for t in ts)
    r = mean(rows[t][col][1] for t in ts)
    return o, r, o / r


def cross_validate(ours, trials, folds, ncand, order=None, dims=("9d",)):
    """Per fold: the candidate with the lowest sum over `dims` of its mean forward total RMSE
    outside the fold."""
    chosen, info = {}, []
    order = order or (lambda f: min(t for t in trials if folds[t] == f))
    for f in sorted(set(folds.values()), key=order):
        held = [t for t in trials if folds[t] == f]
        train = [t for t in trials if folds[t] != f]
        scores = [sum(mean(fig(ours[(c, "forward")][t], "imulab", d, "total_deg") for t in train)
                      for d in dims)
                  for c in range(ncand)]
        best = min(range(ncand), key=lambda c: (scores[c], c))
        for t in held:
            chosen[t] = best
        info.append({"fold": f, "held_out": held, "candidate": best,
                     "train_score_deg": scores[best]})
    return chosen, info


# --------------------------------------------------------------------------------------- table

def group_rows(trials, motion, meta):
    rows = []
    for f in sorted(set(motion.values()), key=lambda f: min(t for t in trials if motion[t] == f)):
        rows.append((f.replace("_", " "), [t for t in trials if motion[t] == f]))
    for g in ["undisturbed", "disturbed"]:
        rows.append((f"**{g}**", [t for t in trials if g in meta["trials"][t]["groups"]]))
    rows.append(("**all**", list(trials)))
    return rows


def short(t):
    return t.split("_")[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", default=os.path.join(HERE, "cv_grid.json"))
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/examples/broad"))
    ap.add_argument("--data", default=find_data())
    ap.add_argument("--cache", default=os.path.join(ROOT, "target/fusion-cv"))
    ap.add_argument("--jobs", type=int, default=1, help="runner processes at once")
    ap.add_argument("--benchmarks", default=None, help="write the table into this Markdown file")
    ap.add_argument("--command", default="bash benches/fusion/cv.sh")
    ap.add_argument("--load", default=None, help="load average at the start (as run.sh records)")
    ap.add_argument("--machine", default=machine(), help="the machine as the table names it")
    ap.add_argument("--started", type=float, default=None,
                    help="Unix time the whole run started (cv.sh: before the build)")
    a = ap.parse_args()
    if not a.data or not os.path.isdir(a.data):
        sys.exit("BROAD data not found (../shared/data/broad); pass --data DIR")
    t_start = time.time()
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    grid = json.load(open(a.grid))
    a.filter = grid["filter"]
    meta = json.load(open(os.path.join(a.data, "trials.json")))
    cands = candidates(grid)
    log(f"{len(cands)} candidates × 2 directions")
    ours, ref, bin_hash = run_all(a, cands, log)
    trials = sorted(ours[(0, "forward")])
    n = len(cands)
    lab = lambda c: f"#{c} ({cands[c]['label']})"  # noqa: E731

    motion = motion_folds(trials, meta, grid["folds"]["motion"])
    letter = recording_folds(trials, grid["folds"]["recording"])
    # The selection criterion (cv_grid.json "select"): the sum of the mean forward total RMSEs
    # of these modes; one parameter set serves both 6D and 9D users.
    dims = tuple(grid.get("select", ["9d"]))
    cv_m, info_m = cross_validate(ours, trials, motion, n, dims=dims)
    no_letter = grid["folds"]["recording"]["no_letter"]
    cv_l, info_l = cross_validate(ours, trials, letter, n, lambda f: (f == no_letter, f), dims)
    cv_m9, _ = cross_validate(ours, trials, motion, n, dims=("9d",))
    all18 = [mean(fig(ours[(c, "forward")][t], "imulab", "9d", "total_deg") for t in trials)
             for c in range(n)]
    best18 = min(range(n), key=lambda c: (all18[c], c))
    def figures(c, t):
        return [fig(ours[(c, dr)][t], m, dim, k) for dr in ["forward", "reversed"]
                for m in ["imulab", "imulab-offline"] for dim in ["6d", "9d"]
                for k in ["total_deg", "heading_deg", "inclination_deg"]]

    same_as_defaults = [c for c in range(1, n)
                        if all(str(figures(c, t)) == str(figures(0, t)) for t in trials)]
    schemes = {
        "cv_motion": per_trial(ours, ref, trials, cv_m),
        "cv_motion_9d": per_trial(ours, ref, trials, cv_m9),
        "cv_recording": per_trial(ours, ref, trials, cv_l),
        "defaults": per_trial(ours, ref, trials, {t: 0 for t in trials}),
        "tuned_all18": per_trial(ours, ref, trials, {t: best18 for t in trials}),
    }
    und = [t for t in trials if "undisturbed" in meta["trials"][t]["groups"]]
    dis = [t for t in trials if "disturbed" in meta["trials"][t]["groups"]]
    grows = group_rows(trials, motion, meta)

    L = []
    L.append(f"`{a.command}` — {datetime.date.today()}; {a.machine}; load average at the start "
             f"{a.load or 'not recorded'}; {len(trials)} trials, {n} candidate parameter sets "
             f"for `{a.filter}` (`benches/fusion/cv_grid.json`: #0 = the defaults, then "
             + ", ".join(f"`{k}` ∈ {{{', '.join(f'{v:g}' for v in vs)}}}"
                         for k, vs in grid["grid"].items())
             + "), each run forward (with the offline smoother) and time-reversed; `vqf` and "
             "`offlinevqf` (default parameters) in the same run on the same files.")
    L.append("")
    L.append("**Selection.** For each fold, the candidate with the lowest "
             + " + ".join(f"mean {d.upper()}" for d in dims)
             + " total RMSE (forward; one parameter set serves 6D and 9D users alike) over the "
             "trials *outside* the fold (ties: the lower number) scores the "
             "fold's trials, in every column (6D, offline, reversed included: one parameter set "
             "per held-out trial). Motion folds: leave one motion or disturbance group out "
             "(groups from `trials.json`: its disturbance group, else its motion group; rotation "
             "split by speed; the stationary and attached magnets one fold). Recording folds: "
             "leave one recording letter out (A, B, C; the trials without a letter, 21, 32, 34 "
             "and 36, single recordings of their protocol, are a fold of their own). RMSE in "
             "degrees over the movement phase (BROAD's metrics; 6D with the constant heading "
             "offset removed); the offline smoother (forward and backward passes already) is "
             "scored forward only; a group's × is the mean of imulab's RMSEs over the mean of "
             "`vqf`'s (offline: `offlinevqf`'s) on the same trials; inclination is the 9D "
             "filter's. \"Reversed within 0.05\" compares the ×VQF of all 18 reversed (VQF "
             "also reversed) with the forward one.")
    L.append("")

    def table(scheme, dr, title):
        rows = schemes[scheme][dr]
        cols = [c for c in ["9d", "6d", "off9d", "inc9d"] if dr == "forward" or c != "off9d"]
        heads = {"9d": "9D total", "6d": "6D total", "off9d": "offline 9D total",
                 "inc9d": "inclination (9D)"}
        L.append(title)
        L.append("")
        L.append("| group (trials) | " + " | ".join(f"{heads[c]} imulab / ref | ×" for c in cols)
                 + " |")
        L.append("|---|" + "---|---:|" * len(cols))
        for name, ts in grows:
            cells = []
            for c in cols:
                o, r, x = agg(rows, ts, c)
                cells += [f"{o:.3f} / {r:.3f}", f"{x:.2f}"]
            listed = len(ts) <= 5 and not name.startswith("**")
            members = ", ".join(short(t) for t in ts) if listed else str(len(ts))
            L.append(f"| {name} ({members}) | " + " | ".join(cells) + " |")
        L.append("")

    table("cv_motion", "forward", "**Cross-validated by motion group, forward** (ref = `vqf`; "
          "offline: imulab-offline / `offlinevqf`)")
    table("cv_motion", "reversed", "**Cross-validated by motion group, time-reversed** "
          "(every method run on the reversed trials; ref = `vqf` reversed)")

    # Summary over the four ways of choosing the parameters.
    L.append("**Summary, × reference (undisturbed / disturbed / all 18).** Only the "
             "cross-validated rows are accuracies; \"tuned on all 18\" chose its candidate on "
             "the trials it is scored on, and the defaults were also chosen looking at them.")
    L.append("")
    L.append("| parameters | 9D | 6D | offline 9D | inclination (9D) | 9D reversed | "
             "6D reversed | inclination reversed |")
    L.append("|---|---|---|---|---|---|---|---|")
    names = {"cv_motion": "cross-validated, motion folds",
             "cv_motion_9d": "cross-validated, motion folds, chosen by 9D alone",
             "cv_recording": "cross-validated, recording folds",
             "defaults": "defaults (#0)",
             "tuned_all18": f"tuned on all 18: {lab(best18)}, not an accuracy"}
    summary = {}
    for s, title in names.items():
        cells = []
        summary[s] = {}
        for dr, c in [("forward", "9d"), ("forward", "6d"), ("forward", "off9d"),
                      ("forward", "inc9d"), ("reversed", "9d"), ("reversed", "6d"),
                      ("reversed", "inc9d")]:
            xs = [agg(schemes[s][dr], ts, c)[2] for ts in [und, dis, trials]]
            summary[s][f"{dr}_{c}"] = xs
            cells.append(" / ".join(f"{x:.2f}" for x in xs))
        L.append(f"| {title} | " + " | ".join(cells) + " |")
    L.append("")

    # Targets, held against the motion-fold cross-validation (and the recording folds).
    L.append("**Targets** (against the cross-validated figures; motion folds / recording folds):")
    L.append("")

    def verdict(ok):
        return "met" if ok else "**not met**"

    for s in ["cv_motion", "cv_recording"]:
        sm = summary[s]
        fw = schemes[s]["forward"]
        inc_bad = [f"{name} ({agg(fw, ts, 'inc9d')[2]:.3f}×)" for name, ts in grows[:-3]
                   if agg(fw, ts, "inc9d")[2] > 1.0]
        d9 = abs(sm["reversed_9d"][2] - sm["forward_9d"][2])
        d6 = abs(sm["reversed_6d"][2] - sm["forward_6d"][2])
        checks = [
            (f"9D ≤ {TARGET_9D}× VQF (undisturbed / disturbed / all): "
             + " / ".join(f"{x:.2f}" for x in sm["forward_9d"]),
             all(x <= TARGET_9D for x in sm["forward_9d"])),
            ("inclination ≤ VQF in every motion group: "
             + (f"above in {', '.join(inc_bad)}" if inc_bad else "all at or below"),
             not inc_bad),
            (f"6D ≤ {TARGET_6D}× VQF (all): {sm['forward_6d'][2]:.3f}",
             sm["forward_6d"][2] <= TARGET_6D),
            (f"offline 9D ≤ {TARGET_OFFLINE}× offlineVQF (all): {sm['forward_off9d'][2]:.2f}",
             sm["forward_off9d"][2] <= TARGET_OFFLINE),
            (f"reversed within {TARGET_REVERSED} of forward (all, ×VQF): 9D "
             f"{sm['reversed_9d'][2]:.2f} vs {sm['forward_9d'][2]:.2f}, 6D "
             f"{sm['reversed_6d'][2]:.2f} vs {sm['forward_6d'][2]:.2f}",
             d9 <= TARGET_REVERSED and d6 <= TARGET_REVERSED),
        ]
        L.append(f"- {names[s]}: " + "; ".join(f"{txt} — {verdict(ok)}" for txt, ok in checks)
                 + ".")
    L.append("")

    # The folds' choices.
    L.append("**The folds' choices** (the selection score of the chosen candidate over the "
             "training trials, and its mean forward 9D total RMSE over the held-out ones; "
             + ", ".join(f"`{v}` = `{k}`" for k, v in grid["abbrev"].items()) + ")")
    L.append("")
    L.append("| split | held-out fold | trials | chosen candidate | train score (°) | held-out 9D (°) "
             "| held-out 9D of #0 (°) |")
    L.append("|---|---|---|---|---:|---:|---:|")
    for split, info in [("motion", info_m), ("recording", info_l)]:
        for fo in info:
            held = fo["held_out"]
            h = mean(fig(ours[(fo["candidate"], "forward")][t], "imulab", "9d", "total_deg")
                     for t in held)
            h0 = mean(fig(ours[(0, "forward")][t], "imulab", "9d", "total_deg") for t in held)
            L.append(f"| {split} | {fo['fold'].replace('_', ' ')} | "
                     f"{', '.join(short(t) for t in held)} | {lab(fo['candidate'])} | "
                     f"{fo['train_score_deg']:.3f} | {h:.3f} | {h0:.3f} |")
    L.append("")
    ranked = sorted(range(n), key=lambda c: (all18[c], c))
    L.append("Mean forward 9D total RMSE on all 18, best five candidates: "
             + ", ".join(f"{lab(c)} {all18[c]:.3f}°" for c in ranked[:5])
             + f"; the defaults {all18[0]:.3f}° (rank {ranked.index(0) + 1} of {n}); worst "
             f"{lab(ranked[-1])} {all18[ranked[-1]]:.3f}°."
             + (f" Candidates giving results identical to the defaults on every trial (the "
                f"defaults' values passed as `--param`): "
                f"{', '.join(lab(c) for c in same_as_defaults)}." if same_as_defaults else ""))
    L.append("")
    # Per trial, for reading a fold's effect on each trial.
    L.append("**Per trial, forward 9D total RMSE (°)**: `vqf` / defaults / cross-validated "
             "(motion folds; the candidate) / cross-validated (recording folds; the candidate)")
    L.append("")
    L.append("| trial | `vqf` | #0 | motion CV | recording CV |")
    L.append("|---|---:|---:|---:|---:|")
    for t in trials:
        v = schemes["defaults"]["forward"][t]["9d"]
        L.append(f"| {t} | {v[1]:.2f} | {v[0]:.2f} | "
                 f"{schemes['cv_motion']['forward'][t]['9d'][0]:.2f} (#{cv_m[t]}) | "
                 f"{schemes['cv_recording']['forward'][t]['9d'][0]:.2f} (#{cv_l[t]}) |")
    L.append("")
    started = a.started if a.started else t_start
    L.append(f"Run time: {time.time() - started:.0f} s wall"
             + (" for this invocation (build, runs not cached, scoring)" if a.started
                else " for the scoring script")
             + f"; the {len(cands) * 2} runner runs and 2 reference runs took "
             f"{sum(RUN_SECS):.0f} s one after another when they ran (runner binary "
             f"`{bin_hash}`; runs cached under `target/fusion-cv/`, reused while neither the "
             "binary nor the candidate changed).")
    text = "\n".join(L)
    print(text)

    with open(os.path.join(a.cache, "cv.json"), "w") as f:
        json.dump({"candidates": cands, "motion_folds": info_m, "recording_folds": info_l,
                   "tuned_all18": best18, "mean_9d_all18_deg": all18, "summary": summary,
                   "bin": bin_hash}, f, indent=1)
    if a.benchmarks:
        doc = open(a.benchmarks).read()
        block = f"{START}\n{text}\n{END}"
        if START in doc:
            doc = re.sub(re.escape(START) + ".*?" + re.escape(END), lambda _: block, doc,
                         flags=re.S)
        elif re.search("^" + re.escape(NEXT_SECTION), doc, flags=re.M):
            i = re.search("^" + re.escape(NEXT_SECTION), doc, flags=re.M).start()
            doc = doc[:i] + f"{SECTION}\n{block}\n\n" + doc[i:]
        else:
            doc = doc.rstrip() + f"\n\n{SECTION}\n{block}\n"
        with open(a.benchmarks, "w") as f:
            f.write(doc)


if __name__ == "__main__":
    main()
