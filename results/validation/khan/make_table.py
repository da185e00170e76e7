#!/usr/bin/env python3
"""khan.csv from the collected runs of runs.txt (after `run.sh --collect` with this list) and
expansion.csv (bed_expansion): per run, its Us and the layers its species_layers analyser
measured over the averaging window, beside the Richardson-Zaki and the closure's
homogeneous-expansion heights at that Us. Standard library only:

    /usr/bin/python3 results/validation/khan/make_table.py

A run that has not finished (no summary.json) is listed with its simulated time and empty
heights, so the table says how far the runs got."""
import csv
import json
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", ".."))  # results/run_files.py
from run_files import last_time  # noqa: E402


def runs():
    with open(os.path.join(here, "runs.txt")) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                name, _program, *args = line.split()
                us = float(args[args.index("--us") + 1])
                yield name, us, args[args.index("--drag") + 1], args[args.index("--void-fraction") + 1]


def main():
    with open(os.path.join(here, "expansion.csv")) as f:
        expansion = {round(float(r["us"]), 6): r for r in csv.DictReader(f)}
    columns = ["void_fraction", "drag", "us", "total_height_m", "large_layer_height_m", "small_layer_height_m",
               "mixed_zone_height_m", "richardson_zaki_total_m", "homogeneous_total_m", "simulated_seconds"]
    rows = []
    for name, us, drag, scheme in runs():
        folder = os.path.join(here, name)
        ref = expansion.get(round(us, 6), {})
        # The closure's own homogeneous balance (bed_expansion): Di Felice's for difelice, the
        # Gidaspow (Ergun / Wen-Yu) one for ergun-wen-yu.
        homogeneous = ref.get("difelice_total_m" if drag == "difelice" else "gidaspow_total_m", "")
        row = {"void_fraction": scheme, "drag": drag, "us": us, "richardson_zaki_total_m": ref.get("richardson_zaki_total_m", ""),
               "homogeneous_total_m": homogeneous, "simulated_seconds": last_time(folder)}
        summary = os.path.join(folder, "summary.json")
        if os.path.exists(summary):
            with open(summary) as f:
                s = json.load(f)
            for key, out in [("species_layers_total_height_mean_m", "total_height_m"),
                             ("large_layer_height_m", "large_layer_height_m"),
                             ("small_layer_height_m", "small_layer_height_m"),
                             ("mixed_zone_height_m", "mixed_zone_height_m")]:
                v = s.get(key, -1.0)
                row[out] = "" if v == -1.0 else v
            row["simulated_seconds"] = s.get("simulated_seconds", row["simulated_seconds"])
        rows.append(row)
    out = os.path.join(here, "khan.csv")
    with open(out + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in columns})
    os.replace(out + ".tmp", out)
    done = sum(1 for r in rows if r.get("total_height_m", "") != "")
    print(f"written {out}: {len(rows)} runs, {done} finished")
    return 0


if __name__ == "__main__":
    sys.exit(main())
