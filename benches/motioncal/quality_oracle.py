#!/usr/bin/env python3
"""Write core/tests/motioncal_quality.json: PJRC MotionCal's coverage metrics (gaps, variance,
wobble) of fixed point clouds, computed here from MotionCal's published algorithm (quality.c of
github.com/PaulStoffregen/MotionCal: 100 equal-area regions, the gap weights 1 / 0.2 / 0.01, the
magnitude spread over its mean, and the mean offset of the regions' centroids from their "ideal"
points on the sphere of the mean radius, including that file's index quirk for regions 84-98).
core/tests/calibration_quality.rs compares imulab's `calibration::coverage` against it.

    python3 benches/motioncal/quality_oracle.py      # standard library only

MotionCal computes in float32; this oracle and imulab compute in float64, so the figures agree
to rounding, and no point of these clouds lies within 1e-6 rad of a region boundary.
"""
import json
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "..", "core", "tests", "motioncal_quality.json")

CAP = 1.37046        # 78.52 degrees
TEMPERATE = 0.74776  # 42.84 degrees


def region(x, y, z):
    lon = math.atan2(y, x) + math.pi
    lat = math.pi / 2 - math.atan2(math.hypot(x, y), z)
    if lat > CAP:
        return 0
    if lat < -CAP:
        return 99
    if lat > TEMPERATE or lat < -TEMPERATE:
        r = min(max(math.floor(lon * 15 / (2 * math.pi)), 0), 14)
        return r + 1 if lat > 0 else r + 84
    r = min(max(math.floor(lon * 34 / (2 * math.pi)), 0), 33)
    return r + 16 if lat >= 0 else r + 50


def boundary_distance(x, y, z):
    """Smallest angular distance (rad) of a direction to a latitude or longitude boundary."""
    lon = math.atan2(y, x) + math.pi
    lat = math.pi / 2 - math.atan2(math.hypot(x, y), z)
    d = min(abs(abs(lat) - CAP), abs(abs(lat) - TEMPERATE), abs(lat))
    for count in (15, 34):
        step = 2 * math.pi / count
        k = lon / step
        d = min(d, abs(k - round(k)) * step * math.cos(lat))
    return d


def ideal(i):
    def ring(index, count, lat):
        lon = (index + 0.5) * (2 * math.pi / count)
        return (-math.cos(lon) * math.cos(lat), -math.sin(lon) * math.cos(lat), math.sin(lat))

    if i == 0:
        return (0.0, 0.0, 1.0)
    if i <= 15:
        return ring(i - 1, 15, 1.05911)
    if i <= 49:
        return ring(i - 16, 34, 0.37388)
    if i <= 83:
        return ring(i - 50, 34, -0.37388)
    if i <= 98:
        return ring(i - 1, 15, -1.05911)  # quality.c's index: i - 1, not i - 84
    return (0.0, 0.0, -1.0)


def metrics(points):
    counts = [0] * 100
    sums = [[0.0, 0.0, 0.0] for _ in range(100)]
    mags = []
    for p in points:
        r = region(*p)
        counts[r] += 1
        for k in range(3):
            sums[r][k] += p[k]
        mags.append(math.sqrt(sum(c * c for c in p)))
    gaps = sum({0: 1.0, 1: 0.2, 2: 0.01}.get(c, 0.0) for c in counts)
    mean = sum(mags) / len(mags)
    variance = math.sqrt(sum((m - mean) ** 2 for m in mags) / len(mags)) / mean * 100
    off = [0.0, 0.0, 0.0]
    used = 0
    for i in range(100):
        if counts[i]:
            ide = ideal(i)
            for k in range(3):
                off[k] += sums[i][k] / counts[i] - ide[k] * mean
            used += 1
    wobble = math.sqrt(sum((o / used) ** 2 for o in off)) / mean * 100
    return {"gaps_percent": gaps, "variance_percent": variance, "wobble_percent": wobble,
            "region_counts": counts}


def direction(rng):
    while True:
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in v))
        v = [c / n for c in v]
        if boundary_distance(*v) > 1e-6:
            return v


def cloud(rng, n, radius, noise, offset, keep):
    pts = []
    while len(pts) < n:
        d = direction(rng)
        if not keep(d):
            continue
        r = radius + rng.gauss(0, noise)
        p = [round(d[k] * r + offset[k], 6) for k in range(3)]
        if boundary_distance(*p) > 1e-6:
            pts.append(p)
    return pts


def main():
    rng = random.Random(2014)
    cases = [
        ("full sphere, 50 µT", cloud(rng, 400, 50.0, 0.4, (0, 0, 0), lambda d: True)),
        ("upper half only", cloud(rng, 200, 50.0, 0.4, (0, 0, 0), lambda d: d[2] > 0.1)),
        ("sparse: 60 readings", cloud(rng, 60, 48.0, 0.3, (0, 0, 0), lambda d: True)),
        ("hard iron left in", cloud(rng, 300, 45.0, 0.5, (6.0, -3.0, 2.0), lambda d: True)),
        ("a band around the equator", cloud(rng, 250, 50.0, 0.2, (0, 0, 0),
                                             lambda d: abs(d[2]) < 0.3)),
        ("counts, one octant missing", cloud(rng, 500, 1200.0, 15.0, (0, 0, 0),
                                              lambda d: not (d[0] > 0 and d[1] > 0 and d[2] > 0))),
    ]
    out = {
        "source": "benches/motioncal/quality_oracle.py: MotionCal quality.c's algorithm in float64",
        "clouds": [dict(name=name, points=pts, **metrics(pts)) for name, pts in cases],
    }
    # One cloud a line: the file stays small and a change shows as a changed cloud.
    with open(OUT, "w", encoding="utf-8") as f:
        f.write('{"source": ' + json.dumps(out["source"]) + ',\n "clouds": [\n')
        f.write(",\n".join(json.dumps(c, ensure_ascii=False, separators=(",", ":"))
                           for c in out["clouds"]))
        f.write("\n]}\n")
    for c in out["clouds"]:
        print(f'{c["name"]}: gaps {c["gaps_percent"]:.3f}, variance {c["variance_percent"]:.4f}, '
              f'wobble {c["wobble_percent"]:.4f}')


if __name__ == "__main__":
    main()
