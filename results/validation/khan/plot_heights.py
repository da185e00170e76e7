#!/usr/bin/env python3
"""heights.png from khan.csv (make_table.py) and expansion.csv (bed_expansion): the total
expanded bed height of each model's runs against Us, beside Richardson-Zaki's and each
closure's homogeneous-expansion heights. Debian's matplotlib:

    /usr/bin/python3 results/validation/khan/plot_heights.py"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", ".."))  # results/run_files.py
from run_files import save_figure  # noqa: E402


def read(name):
    with open(os.path.join(here, name)) as f:
        return list(csv.DictReader(f))


def main():
    runs = read("khan.csv")
    expansion = read("expansion.csv")
    us = [float(r["us"]) for r in expansion]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    ax.plot(us, [float(r["richardson_zaki_total_m"]) for r in expansion], "k-", label="Richardson-Zaki (standard drag curve u_t)")
    ax.plot(us, [float(r["difelice_total_m"]) for r in expansion], "C0--", label="Di Felice's homogeneous balance")
    ax.plot(us, [float(r["gidaspow_total_m"]) for r in expansion], "C2--", label="Gidaspow's homogeneous balance")
    models = [("divided", "difelice", "C0", "s", "Di Felice, Divided (the study's)"),
              ("spread", "difelice", "C0", "o", "Di Felice, Spread"),
              ("spread", "ergun-wen-yu", "C2", "o", "Gidaspow, Spread")]
    for scheme, drag, colour, marker, label in models:
        pts = [(float(r["us"]), float(r["total_height_m"])) for r in runs
               if r["void_fraction"] == scheme and r["drag"] == drag and r["total_height_m"] != ""]
        if not pts:
            continue
        fill = colour if scheme == "divided" else "white"
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker, color=colour, markerfacecolor=fill, linestyle="none",
                markersize=7, label=f"{label}, runs ({len(pts)})")
    ax.set_xlabel("superficial velocity Us (m/s)")
    ax.set_ylabel("total bed height (m)")
    ax.set_title("3 + 8 mm glass in water, D 0.05 m: bed height, 5-10 s means")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    save_figure(fig, os.path.join(here, "heights.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
