#!/usr/bin/python3
"""Whether the Sakai bed bubbles: the solids fraction in the x-z plane (averaged over the box's
5 mm depth) at each particle snapshot of the run, and, per snapshot, the share of the bed's
volume in voids (bins below the bed surface whose solids fraction is under 0.2, a bubble's
solids fraction being near 0 and the emulsion's near 0.5-0.6) and the lateral spread of the
solids fraction at mid-bed height.

    /usr/bin/python3 results/validation/sakai/snapshots.py $RUNS/sakai/particles.h5 results/validation/sakai/sakai

writes snapshots.csv and snapshots.png into the output folder. The particle file is the run's
(not committed: a command in results/validation/sakai/sakai/command.txt regenerates it)."""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

BOX_X, BOX_Y = 0.020, 0.005  # m, the case's box (x centred on 0, y centred on 0)
BIN = 0.5e-3  # m
VOID = 0.2  # solids fraction below which a bin inside the bed counts as void


def maps(path):
    with h5py.File(path, "r") as f:
        for name in sorted(k for k in f if k.startswith("snapshot_")):
            g = f[name]
            x = g["position"][:]
            d = g["diameter"][:]
            yield float(g.attrs["time"]), x, d


def solids_fraction(x, d, height):
    nx, nz = int(round(BOX_X / BIN)), int(round(height / BIN))
    vol = np.pi / 6.0 * d**3
    ix = np.clip(((x[:, 0] + BOX_X / 2) / BIN).astype(int), 0, nx - 1)
    iz = np.clip((x[:, 2] / BIN).astype(int), 0, nz - 1)
    phi = np.zeros((nz, nx))
    np.add.at(phi, (iz, ix), vol)
    return phi / (BIN * BIN * BOX_Y)


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: snapshots.py PARTICLES_H5 OUT_DIR")
    src, out = sys.argv[1], sys.argv[2]
    height = 0.030  # m: the bed stays below 25 mm in the run
    rows, shown = [], []
    for t, x, d in maps(src):
        phi = solids_fraction(x, d, height)
        profile = phi.mean(axis=1)
        # The bed surface: the highest layer whose mean solids fraction is above half the bed's.
        dense = np.nonzero(profile > 0.5 * profile[: max(1, len(profile) // 3)].mean())[0]
        top = int(dense.max()) + 1 if dense.size else 0
        inside = phi[:top]
        void_share = float((inside < VOID).mean()) if top else 0.0
        mid = phi[top // 2] if top else np.zeros(phi.shape[1])
        rows.append((t, top * BIN, void_share, float(mid.std()), float(mid.mean())))
        if t >= 0.25 - 1e-9:
            shown.append((t, phi))
    with open(f"{out}/snapshots.csv", "w") as f:
        f.write("t_s,bed_surface_m,void_share_inside_bed,mid_bed_lateral_std,mid_bed_mean\n")
        for r in rows:
            f.write("{:.3f},{:.4f},{:.4f},{:.4f},{:.4f}\n".format(*r))
    fig, axes = plt.subplots(1, len(shown), figsize=(1.6 * len(shown), 3.2), sharey=True)
    for ax, (t, phi) in zip(np.atleast_1d(axes), shown):
        im = ax.imshow(phi, origin="lower", extent=(-10, 10, 0, height * 1e3), vmin=0, vmax=0.65, cmap="viridis",
                       aspect="auto")
        ax.set_title(f"{t:.2f} s", fontsize=8)
        ax.set_xlabel("x (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
    np.atleast_1d(axes)[0].set_ylabel("z (mm)", fontsize=8)
    fig.colorbar(im, ax=list(np.atleast_1d(axes)), shrink=0.8, label="solids fraction (y-averaged)")
    fig.savefig(f"{out}/snapshots.png", dpi=90)
    for r in rows:
        print("t {:.2f} s: surface {:.1f} mm, void share {:.3f}, mid-bed lateral std {:.3f} (mean {:.3f})".format(
            r[0], r[1] * 1e3, r[2], r[3], r[4]))


if __name__ == "__main__":
    main()
