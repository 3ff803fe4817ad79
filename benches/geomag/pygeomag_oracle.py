#!/usr/bin/env python3
"""Write core/tests/geomag_pygeomag.json: WMM2025 fields from pygeomag (an independent Python
implementation of the World Magnetic Model) at pseudo-random places, heights and dates, which
core/tests/geomag_wmm.rs compares imulab's own WMM against.

    pip install pygeomag==1.1.0
    python3 benches/geomag/pygeomag_oracle.py            # writes the JSON beside the test

The places are drawn with a fixed PRNG seed (uniform on the sphere, heights 0-10 km and a few in
orbit, dates across the model's five years), so the file changes only with pygeomag's output.
"""
import json
import math
import os
import random

import pygeomag
from pygeomag import GeoMag

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "..", "core", "tests", "geomag_pygeomag.json")
COF = os.path.join(os.path.dirname(pygeomag.__file__), "wmm", "WMM_2025.COF")


def main():
    rng = random.Random(2025)
    geo = GeoMag(coefficients_file=COF, high_resolution=False)
    points = []
    for k in range(120):
        # Inputs rounded first, so the file states exactly what was computed.
        lat = round(math.degrees(math.asin(rng.uniform(-1.0, 1.0))), 4)
        lon = round(rng.uniform(-180.0, 180.0), 4)
        alt_km = round(rng.uniform(0.0, 10.0) if k % 10 else rng.uniform(100.0, 800.0), 4)
        year = round(rng.uniform(2025.0, 2029.999), 4)
        r = geo.calculate(glat=lat, glon=lon, alt=alt_km, time=year, allow_date_outside_lifespan=False)
        points.append({
            "latitude_deg": lat, "longitude_deg": lon, "altitude_m": alt_km * 1000.0,
            "decimal_year": year,
            "north_nt": round(r.x, 3), "east_nt": round(r.y, 3), "down_nt": round(r.z, 3),
            "total_nt": round(r.f, 3),
            "inclination_deg": round(r.i, 6), "declination_deg": round(r.d, 6),
        })
    doc = {
        "source": f"pygeomag {getattr(pygeomag, '__version__', '?')}, WMM_2025.COF",
        "generator": "benches/geomag/pygeomag_oracle.py",
        "points": points,
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, indent=0, separators=(',', ':'))
        f.write("\n")
    print(f"wrote {len(points)} points to {os.path.relpath(OUT)}")


if __name__ == "__main__":
    main()
