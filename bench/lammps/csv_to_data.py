#!/usr/bin/env python3
"""Converts a grainflow packing CSV (x,y,z,radius[,species]) into a LAMMPS data file for
atom_style sphere (Atoms lines: atom-ID atom-type diameter density x y z; species 0 -> type 1,
species 1 -> type 2). The box is the column's bounding box plus a small margin, as in
bench/liggghts/csv_to_data.py.
Usage: csv_to_data.py packing.csv packing.data [density] [column_radius] [column_height] [--lowest N]
  --lowest N keeps only the N particles lowest in z (a small packing for quick checks)."""
import csv
import sys

args = sys.argv[1:]
lowest = None
if "--lowest" in args:
    k = args.index("--lowest")
    lowest = int(args[k + 1])
    del args[k:k + 2]
src, dst = args[0], args[1]
density = float(args[2]) if len(args) > 2 else 2230.0
radius = float(args[3]) if len(args) > 3 else 0.07
height = float(args[4]) if len(args) > 4 else 0.45
rows = list(csv.DictReader(open(src)))
if lowest is not None:
    rows = sorted(rows, key=lambda r: float(r["z"]))[:lowest]
with open(dst, "w") as out:
    out.write("grainflow packing (atom_style sphere)\n\n%d atoms\n2 atom types\n\n" % len(rows))
    m = radius * 1.01
    out.write("%.6f %.6f xlo xhi\n%.6f %.6f ylo yhi\n%.6f %.6f zlo zhi\n\nAtoms # sphere\n\n"
              % (-m, m, -m, m, -0.001, height + 0.001))
    for k, r in enumerate(rows, 1):
        t = int(r.get("species", 0) or 0) + 1
        out.write("%d %d %.17g %g %.17g %.17g %.17g\n" % (k, t, 2 * float(r["radius"]), density,
                                                        float(r["x"]), float(r["y"]), float(r["z"])))
