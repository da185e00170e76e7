#!/usr/bin/env python3
"""Converts a grainflow packing CSV (x,y,z,radius[,species]) into a LIGGGHTS data file for
atom_style granular (species 0 -> type 1, species 1 -> type 2).
Usage: csv_to_data.py packing.csv packing.data [density] [column_radius] [column_height]"""
import csv
import sys

src, dst = sys.argv[1], sys.argv[2]
density = float(sys.argv[3]) if len(sys.argv) > 3 else 2230.0
radius = float(sys.argv[4]) if len(sys.argv) > 4 else 0.07
height = float(sys.argv[5]) if len(sys.argv) > 5 else 0.45
rows = list(csv.DictReader(open(src)))
with open(dst, "w") as out:
    out.write("grainflow packing\n\n%d atoms\n2 atom types\n\n" % len(rows))
    m = radius * 1.01
    out.write("%.6f %.6f xlo xhi\n%.6f %.6f ylo yhi\n%.6f %.6f zlo zhi\n\nAtoms\n\n" % (-m, m, -m, m, -0.001, height + 0.001))
    for k, r in enumerate(rows, 1):
        t = int(r.get("species", 0) or 0) + 1
        out.write("%d %d %.17g %g %.17g %.17g %.17g\n" % (k, t, 2 * float(r["radius"]), density,
                                                        float(r["x"]), float(r["y"]), float(r["z"])))
