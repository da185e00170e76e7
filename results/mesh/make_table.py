#!/usr/bin/env python3
"""mesh.csv and mesh.png, the study's grid study (issue #17), from the collected runs of runs.txt
(after `run.sh --collect` with this list) and, for the medium grid, the study's own 20 s runs
results/paper/water/water_3 and results/paper/air/air_3. Per medium and grid: the cell count and the
mean bed height (bed_height.csv) over the averaging window, which is read from runs.txt
(--average-from to --end-time, 2.5-5 s) and applied to the 20 s runs too. Standard library and
Debian's matplotlib:

    /usr/bin/python3 results/mesh/make_table.py

`cells` is NX*NY*NZ, every cell of the grid, open or not: neither the summary nor the command
records the open-cell count. A run not collected yet, or one that has not reached --end-time, is
listed with its simulated time so far; its mean is given only over at least half the window, and
`complete` says whether its bed_height.csv covers the whole window."""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, ".."))  # results/run_files.py
from run_files import last_time, save_figure  # noqa: E402
paper = os.path.join(here, "..", "paper")

# The --grid presets of examples/common/fluidized_bed_options.cpp (preset_cells) for the study's
# 0.14 m x 0.45 m column, which every run here uses: NX, NY, NZ.
GRIDS = {"coarse": (31, 31, 84), "medium": (37, 39, 105), "fine": (45, 47, 126)}
MEDIA = ["water", "air"]
# The sample times of a long run drift below the round values (2.4999999999899 s), so an exact
# comparison would drop the window's first sample; 1e-6 s is far below the 0.01 s spacing.
TIME_TOL = 1e-6


def runs():
    """(name, medium, grid, end time, average-from) per line of runs.txt."""
    with open(os.path.join(here, "runs.txt")) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                name, _program, *args = line.split()
                yield (name, name.split("_")[0], args[args.index("--grid") + 1],
                       float(args[args.index("--end-time") + 1]), float(args[args.index("--average-from") + 1]))


def window(listed):
    """The averaging window shared by every run of the list, which the medium runs then take too."""
    windows = {(r[4], r[3]) for r in listed}
    if len(windows) != 1:
        sys.exit(f"runs.txt mixes averaging windows {sorted(windows)}: one mesh table needs one")
    return windows.pop()


def heights(folder):
    """(time, bed height) samples of bed_height.csv; none if the run has not written it."""
    path = os.path.join(folder, "bed_height.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [(float(r["time_s"]), float(r["bed_height_m"])) for r in csv.DictReader(f)]


def window_mean(samples, t_from, t_to):
    """(mean, samples, complete) over [t_from, t_to]; mean None below half the window, too short a
    stretch of a fluctuating height to stand for the run's mean."""
    inside = [h for t, h in samples if t_from - TIME_TOL <= t <= t_to + TIME_TOL]
    reached = samples[-1][0] if samples else 0.0
    complete = reached >= t_to - TIME_TOL
    if not inside or min(reached, t_to) - t_from < 0.5 * (t_to - t_from) - TIME_TOL:
        return None, len(inside), complete
    return sum(inside) / len(inside), len(inside), complete


def check_grid(folder, grid):
    """Warn when the collected command ran on another grid than the table says (the medium runs
    give no --grid: medium is its default)."""
    path = os.path.join(folder, "command.txt")
    if not os.path.exists(path):
        return
    with open(path) as f:
        args = f.read().split()
    ran = args[args.index("--grid") + 1] if "--grid" in args else "medium"
    if ran != grid or "--cells" in args:
        print(f"warning: {folder} ran `{' '.join(args)}`, listed here as the {grid} grid")


def cross_check(folder, mean, t_from, t_to):
    """Compare with the run's own summary when its window is this one: the 20 s runs average from
    8 s, so theirs is another quantity."""
    path = os.path.join(folder, "summary.json")
    if mean is None or not os.path.exists(path):
        return
    with open(path) as f:
        s = json.load(f)
    own = s.get("bed_height_mean_m", -1.0)  # -1: undefined (set_or_undefined)
    if own == -1.0 or abs(s.get("average_from_s", -1.0) - t_from) > TIME_TOL \
            or abs(s.get("simulated_seconds", 0.0) - t_to) > TIME_TOL:
        return
    if abs(own - mean) > 1e-6 * abs(own):
        print(f"{os.path.relpath(folder, here)}: bed height mean {mean:.6g} m here, {own:.6g} m in summary.json")


def row(medium, grid, folder, t_from, t_to):
    check_grid(folder, grid)
    mean, n, complete = window_mean(heights(folder), t_from, t_to)
    cross_check(folder, mean, t_from, t_to)
    simulated = last_time(folder)
    summary = os.path.join(folder, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            simulated = json.load(f).get("simulated_seconds", simulated)
    return {"medium": medium, "grid": grid, "cells": math.prod(GRIDS[grid]),
            "bed_height_mean_m": "" if mean is None else mean, "simulated_seconds": simulated,
            "complete": "true" if complete else "false", "window_samples": n}


def changes(rows):
    """Relative change of the mean bed height from each grid to the next finer, per medium, where
    both ends exist: the study's measure of grid sensitivity."""
    for medium in MEDIA:
        h = {r["grid"]: r["bed_height_mean_m"] for r in rows if r["medium"] == medium}
        for a, b in [("coarse", "medium"), ("medium", "fine")]:
            if h.get(a, "") != "" and h.get(b, "") != "":
                print(f"{medium}: {a} -> {b}: {100 * (h[b] - h[a]) / h[a]:+.1f} %")
            else:
                print(f"{medium}: {a} -> {b}: not yet (needs both)")


def plot(rows, t_from, t_to):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for medium, colour in zip(MEDIA, ["C0", "C3"]):
        pts = [r for r in rows if r["medium"] == medium and r["bed_height_mean_m"] != ""]
        if not pts:
            continue
        ax.plot([r["cells"] for r in pts], [r["bed_height_mean_m"] for r in pts], "o-", color=colour,
                label=f"{medium} ({len(pts)} of 3 grids)")
        for r in pts:
            if r["complete"] != "true":  # a mean over part of the window only
                ax.annotate("partial", (r["cells"], r["bed_height_mean_m"]), textcoords="offset points",
                            xytext=(6, -10), fontsize=8, color=colour)
    cells = [math.prod(GRIDS[g]) for g in GRIDS]
    ax.set_xticks(cells)
    ax.set_xticklabels([f"{g}\n{'x'.join(map(str, GRIDS[g]))}\n{c:,} cells" for g, c in zip(GRIDS, cells)], fontsize=8)
    ax.set_xlim(0.8 * cells[0], 1.08 * cells[-1])
    ax.set_xlabel("fluid grid")
    ax.set_ylabel(f"mean bed height, {t_from:g}-{t_to:g} s (m)")
    ax.set_title("Us/Umf = 3, D 0.14 m: bed height against the grid\n"
                 "the study: water insensitive; air changes by about\n35 % from coarse to medium and 10 % from medium to fine", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    save_figure(fig, os.path.join(here, "mesh.png"))


def main():
    listed = list(runs())
    t_from, t_to = window(listed)
    folders = {(medium, grid): os.path.join(here, name) for name, medium, grid, _end, _avg in listed}
    for medium in MEDIA:
        folders[(medium, "medium")] = os.path.join(paper, medium, f"{medium}_3")
    rows = [row(m, g, folders[(m, g)], t_from, t_to) for m in MEDIA for g in GRIDS if (m, g) in folders]
    columns = ["medium", "grid", "cells", "bed_height_mean_m", "simulated_seconds", "complete", "window_samples"]
    out = os.path.join(here, "mesh.csv")
    with open(out + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    os.replace(out + ".tmp", out)
    done = sum(1 for r in rows if r["bed_height_mean_m"] != "")
    print(f"written {out}: {len(rows)} runs, {done} with a mean over {t_from:g}-{t_to:g} s")
    changes(rows)
    plot(rows, t_from, t_to)
    return 0


if __name__ == "__main__":
    sys.exit(main())
