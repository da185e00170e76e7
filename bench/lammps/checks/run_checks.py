#!/usr/bin/env python3
"""Runs the single-collision checks with LAMMPS (and LIGGGHTS when installed) at one process and
prints expected vs measured values. Usage: run_checks.py [output_dir] (default /tmp/lammps_checks)."""
import math
import os
import shutil
import subprocess
import sys

OUT = sys.argv[1] if len(sys.argv) > 1 else "/tmp/lammps_checks"
HERE = os.path.dirname(os.path.abspath(__file__))
R, RHO, G = 0.0015, 2230.0, 9.81
E, NU, MU, MUR, EREST = 1.0e7, 0.3, 0.3, 0.002, 0.6
M = RHO * 4.0 / 3.0 * math.pi * R ** 3
# case: (steps, dump every)
CASES = {"drop": (22000, 1), "pair": (1500, 1), "rest": (10000, 10), "slide": (12000, 1),
         "roll": (80000, 10), "oblique": (1000, 1), "pairoblique": (1500, 1)}
CODES = [("lammps", ["lmp", "-in", "in.check"], "dump.")]
if shutil.which("liggghts"):
    CODES.append(("liggghts", ["liggghts", "-in", "in.check_liggghts"], "dump_liggghts."))


def run(cmd, case, steps, every, log):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    full = ["nice", "-n", "19"] + cmd + ["-var", "case", case, "-var", "steps", str(steps),
                                         "-var", "every", str(every), "-var", "out", OUT,
                                         "-log", log, "-screen", "none"]
    subprocess.run(full, cwd=HERE, env=env, check=True)


def read_dump(path):
    """Returns {id: [(step, x, y, z, vx, vy, vz, wx, wy, wz), ...]}."""
    out, lines, i = {}, open(path).read().split("\n"), 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1]); n = int(lines[i + 3]); i += 9
            for k in range(n):
                v = lines[i + k].split()
                out.setdefault(int(v[0]), []).append([step] + [float(a) for a in v[1:]])
            i += n
        else:
            i += 1
    return out


def slope(ts, ys):
    n = len(ts); mt = sum(ts) / n; my = sum(ys) / n
    return sum((t - mt) * (y - my) for t, y in zip(ts, ys)) / sum((t - mt) ** 2 for t in ts)


def measure(case, d):
    dt = 5e-6
    if case == "drop":
        a = d[1]; c = [k for k, r in enumerate(a) if r[3] < R]
        vin, vout = a[c[0] - 1][6], a[c[-1] + 1][6]
        return {"e": -vout / vin, "v_in": vin, "contact_steps": len(c)}
    if case in ("pair", "pairoblique"):
        a, b = d[1], d[2]
        c = [k for k in range(len(a)) if b[k][1] - a[k][1] < 2 * R]
        r = {"e" if case == "pair" else "vx_ratio": (b[-1][4] - a[-1][4]) / (a[0][4] - b[0][4]),
             "contact_steps": len(c)}
        if case == "pairoblique":
            r.update(vz1=a[-1][6], wy1=a[-1][8], vx1=a[-1][4])
        return r
    if case == "rest":
        return {"overlap": R - d[1][-1][3]}
    if case == "slide":
        a = d[1]; slip = [r for r in a if abs(r[4] - r[8] * R) > 1e-3 and r[0] * dt > 1e-3]
        t = [r[0] * dt for r in slip]; v = [r[4] for r in slip]
        return {"decel": -slope(t, v), "v_final": a[-1][4], "w_final_R": a[-1][8] * R}
    if case == "roll":
        a = [r for r in d[1] if r[0] * dt > 0.03]
        return {"decel": -slope([r[0] * dt for r in a], [r[4] for r in a]),
                "slip_final": a[-1][4] - a[-1][8] * R}
    if case == "oblique":
        a = d[1]
        return {"e": -a[-1][6] / a[0][6], "vx": a[-1][4], "wy": a[-1][8]}


def main():
    os.makedirs(OUT, exist_ok=True)
    Es = E / (2 * (1 - NU * NU))
    expect = {"drop": {"e": EREST}, "pair": {"e": EREST}, "pairoblique": {"compare": 0.0},
              "rest": {"overlap": (3 * M * G / (4 * Es * math.sqrt(R))) ** (2.0 / 3.0)},
              "slide": {"decel": MU * G, "v_final": 5.0 / 7.0 * 0.5},
              "roll": {"decel": 5.0 / 7.0 * MUR * G}, "oblique": {"e": EREST, "compare": 0.0}}
    for case, (steps, every) in CASES.items():
        row = {}
        for name, cmd, prefix in CODES:
            run(cmd, case, steps, every, os.path.join(OUT, "log.%s.%s" % (name, case)))
            row[name] = measure(case, read_dump(os.path.join(OUT, prefix + case)))
        print("%-12s expected %s" % (case, {k: "%.6g" % v for k, v in expect[case].items()}))
        for name in row:
            print("%-12s %-8s %s" % ("", name, {k: "%.6g" % v for k, v in row[name].items()}))


if __name__ == "__main__":
    main()
