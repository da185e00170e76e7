#!/usr/bin/python3
"""Plots of a water_bed / air_bed run directory or a sweep directory, as PNGs in that directory.

    examples/plot.py DIR            # DIR holds summary.json (a run) or sweep.csv (a sweep)
    examples/plot.py DIR --no-runs  # a sweep: only the sweep figures, not each run's
    examples/plot.py results/paper  # the study: water/ and air/ side by side, figures and table

For the study (a directory with water/ and air/, each holding <medium>_<x>/ run folders), the
figures compare the media on shared axes as the study does, and paper_table.md sets grainflow's
numbers beside the study's. Runs still going (no summary.json yet) are drawn from their
timeseries.csv as far as they got; the table says what is missing.

Needs Python 3 with numpy and matplotlib (Debian: python3-numpy python3-matplotlib). Everything
is read from the analysers' CSV files and summary.json, and the time-averaged fields from
time_average.h5 when h5py is installed (python3-h5py); the HDF5 snapshots (particles.h5,
fluid.h5, with their .xdmf) are for ParaView and h5py scripts. Prints the PNGs it wrote.
"""
import argparse
import csv
import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

G = 9.80665
written = []
PROFILE_HEIGHT = None  # --profile-height


def read_csv(path):
    """Columns of a CSV with a header line, as a dict of numpy arrays (text columns kept as str)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    cols = {}
    for k, name in enumerate(header):
        values = [r[k] for r in body if len(r) > k]
        try:
            cols[name] = np.array([float(v) for v in values])
        except ValueError:
            cols[name] = np.array(values)
    return cols


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def species_names(summary):
    small = summary.get("species_small", 0)
    large = summary.get("species_large", 1)
    d_s = summary.get("d_small_m", float("nan")) * 1e3
    d_l = summary.get("d_large_m", float("nan")) * 1e3
    return {str(small): f"small ({d_s:g} mm)", str(large): f"large ({d_l:g} mm)", "all": "all"}


def title_of(summary):
    return "{} at Us/Umf = {:.3g} (Us = {:.4g} m/s)".format(summary.get("medium", "?"), summary.get("us_over_umf", float("nan")),
                                                          summary.get("us", float("nan")))


# ---- one run ----------------------------------------------------------------------------------


def plot_run(d):
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    names = species_names(s)
    title = title_of(s)
    p = lambda name: os.path.join(d, name)  # noqa: E731
    avg_from = s.get("average_from_s", 0.0)

    # Bed height and pressure drop over time.
    if os.path.exists(p("pressure_drop.csv")):
        dp = read_csv(p("pressure_drop.csv"))
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        bh = read_csv(p("bed_height.csv")) if os.path.exists(p("bed_height.csv")) else None
        a1.plot(dp["time_s"], dp["bed_height_m"] * 1e3, lw=0.8, label="every coupling step")
        if bh is not None:
            a1.plot(bh["time_s"], bh["bed_height_m"] * 1e3, "o", ms=2, label="analyser samples")
        a1.set_ylabel("bed height H (mm)")
        a1.legend(loc="lower right", fontsize=8)
        a1.set_title(title)
        a2.plot(dp["time_s"], dp["pressure_drop_pa"], lw=0.8, label="dP inlet to bed surface")
        a2.axhline(s["bed_weight_pa"], color="k", ls="--", lw=1, label="bed weight per area")
        a2.axvspan(avg_from, dp["time_s"][-1] if len(dp["time_s"]) else avg_from, color="0.9", zorder=0,
                   label="averaging window")
        # The start-up transient (the fluid accelerating through the bed) can reach many times the
        # bed weight in the first steps: scale the axis to the rest and say so.
        late = dp["pressure_drop_pa"][dp["time_s"] >= 0.05 * dp["time_s"].max()] if len(dp["time_s"]) else []
        if len(late):
            hi = 1.5 * max(s["bed_weight_pa"], np.percentile(late, 99.5))
            lo = min(0.0, np.percentile(late, 0.5))
            if dp["pressure_drop_pa"].max() > hi or dp["pressure_drop_pa"].min() < lo:
                a2.set_ylim(lo, hi)
                a2.text(0.01, 0.97, "start-up transient clipped", transform=a2.transAxes, va="top", fontsize=7)
        a2.set_xlabel("time t (s)")
        a2.set_ylabel("pressure drop dP (Pa)")
        a2.legend(loc="lower right", fontsize=8)
        save(fig, p("bed_height_pressure_drop.png"))

    # Lacey index over time.
    lacey = sorted(f for f in os.listdir(d) if f.startswith("lacey_") and f.endswith(".csv"))
    if lacey:
        fig, ax = plt.subplots(figsize=(7, 4))
        for f in sorted(lacey, key=lambda f: read_csv(p(f))["cell_size_m"][0]):
            c = read_csv(p(f))
            ax.plot(c["time_s"], c["lacey_index"], label="cell {:g} mm".format(c["cell_size_m"][0] * 1e3))
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("Lacey mixing index M, by {} (-)".format(s.get("lacey_composition", "volume")))
        ax.axhline(0, color="0.6", lw=0.5)
        ax.axhline(1, color="0.6", lw=0.5, ls="--")
        ax.set_title(title)
        ax.legend(fontsize=8)
        save(fig, p("lacey_time.png"))

    # MSD per species.
    if os.path.exists(p("msd.csv")):
        c = read_csv(p("msd.csv"))
        fig, ax = plt.subplots(figsize=(7, 4))
        for k in c:
            if k.startswith("msd_species_"):
                sp = k.split("_")[2]
                ax.plot(c["time_s"], c[k] * 1e6, label=names.get(sp, "species " + sp))
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("mean square displacement (mm$^2$)")
        ax.set_title(title)
        ax.legend(fontsize=8)
        save(fig, p("msd.png"))

    # PDFs: coordination number (first and last sample), contact force, drag force.
    pdf_files = [f for f in ("coordination_number.csv", "contact_force_pdf.csv", "drag_force_pdf.csv") if os.path.exists(p(f))]
    if pdf_files:
        fig, axes = plt.subplots(1, len(pdf_files), figsize=(4.3 * len(pdf_files), 3.8))
        axes = np.atleast_1d(axes)
        for ax, f in zip(axes, pdf_files):
            c = read_csv(p(f))
            if f == "coordination_number.csv":
                times = np.unique(c["time_s"])
                for t, ls in ((times[0], "--"), (times[-1], "-")):
                    for sp in sorted(set(c["species"])):
                        m = (c["time_s"] == t) & (c["species"] == sp)
                        ax.plot(c["coordination_number"][m], c["pdf"][m], ls, marker=".",
                                label="{}, t = {:.3g} s".format(names.get(sp, sp), t))
                ax.set_xlabel("coordination number CN (-)")
                ax.set_ylabel("PDF (-)")
                ax.set_title("coordination number")
            else:
                for sp in sorted(set(c["species"])):
                    m = c["species"] == sp
                    ax.plot(c["force_centre_n"][m] * 1e3, c["pdf_per_n"][m] * 1e-3, label=names.get(sp, sp))
                if "contact" in f:
                    ax.set_yscale("log")  # most particles carry little, collisions give a long tail
                ax.set_xlabel(("contact" if "contact" in f else "drag") + " force |F| (mN)")
                ax.set_ylabel("PDF (1/mN)")
                ax.set_title(("total contact force" if "contact" in f else "drag force") + f", t >= {avg_from:.3g} s")
            ax.legend(fontsize=7)
        save(fig, p("pdfs.png"))

    # Radial and axial profiles.
    if os.path.exists(p("radial_profile.csv")) and os.path.exists(p("axial_profile.csv")):
        r = read_csv(p("radial_profile.csv"))
        a = read_csv(p("axial_profile.csv"))
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4))
        a1.plot(r["r_centre_m"] * 1e3, r["mean_axial_velocity_m_s"] * 1e3, "o-")
        a1.axhline(0, color="0.6", lw=0.5)
        a1.set_xlabel("radius r (mm)")
        a1.set_ylabel("time-averaged axial particle velocity (mm/s)")
        a1.set_title("radial profile")
        a2.plot(a["rms_axial_velocity_fluctuation_m_s"] * 1e3, a["z_centre_m"] * 1e3, "o-")
        a2.set_xlabel("RMS axial particle velocity fluctuation (mm/s)")
        a2.set_ylabel("height z (mm)")
        a2.set_title("axial profile")
        fig.suptitle(f"{title}, t >= {avg_from:.3g} s", fontsize=10)
        save(fig, p("profiles.png"))

    # Mid-plane maps of the last snapshot, and the RMS fluid fluctuation map.
    if os.path.exists(p("mid_plane.csv")):
        c = read_csv(p("mid_plane.csv"))
        if len(c.get("time_s", [])):
            t = c["time_s"].max()
            m = c["time_s"] == t
            fields = [("solids_fraction", "solids fraction (-)", 1.0, "viridis"),
                      ("fluid_uz_m_s", "fluid axial velocity (mm/s)", 1e3, "coolwarm"),
                      ("particle_vz_m_s", "particle axial velocity (mm/s)", 1e3, "coolwarm")]
            fl = read_csv(p("fluid_velocity_fluctuation.csv")) if os.path.exists(p("fluid_velocity_fluctuation.csv")) else None
            n = len(fields) + (fl is not None)
            fig, axes = plt.subplots(1, n, figsize=(3.0 * n, 5.5))
            for ax, (k, label, scale, cmap) in zip(axes, fields):
                img, extent = grid_image(c["s_m"][m], c["z_m"][m], c[k][m] * scale)
                vmax = np.nanmax(np.abs(img)) if cmap == "coolwarm" else None
                im = ax.imshow(img, origin="lower", extent=extent, aspect="equal", cmap=cmap,
                               vmin=-vmax if vmax else None, vmax=vmax)
                fig.colorbar(im, ax=ax, shrink=0.8, label=label)
                ax.set_xlabel("x (mm)")
                ax.set_ylabel("z (mm)")
            if fl is not None:
                img, extent = grid_image(fl["s_m"], fl["z_m"], fl["rms_axial_velocity_fluctuation_m_s"] * 1e3)
                im = axes[-1].imshow(img, origin="lower", extent=extent, aspect="equal", cmap="magma")
                fig.colorbar(im, ax=axes[-1], shrink=0.8, label="RMS fluid axial velocity fluctuation (mm/s)")
                axes[-1].set_xlabel("x (mm)")
                axes[-1].set_ylabel("z (mm)")
                axes[-1].set_title("t >= {:.3g} s".format(avg_from), fontsize=9)
            fig.suptitle(f"mid-plane y = 0 at t = {t:.3g} s: {title}", fontsize=10)
            save(fig, p("mid_plane.png"))

    # Time-averaged fields (time_average.h5, from h5py when it is installed) and their axial profile.
    plot_time_average(d, s, title, avg_from)

    # Trajectories in 3D.
    if os.path.exists(p("trajectories.csv")):
        c = read_csv(p("trajectories.csv"))
        fig = plt.figure(figsize=(6, 7))
        ax = fig.add_subplot(projection="3d")
        for pid in np.unique(c["id"]):
            m = c["id"] == pid
            ax.plot(c["x_m"][m] * 1e3, c["y_m"][m] * 1e3, c["z_m"][m] * 1e3, lw=1, label=f"id {int(pid)}")
            ax.scatter(c["x_m"][m][:1] * 1e3, c["y_m"][m][:1] * 1e3, c["z_m"][m][:1] * 1e3, s=10)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        ax.set_title("particle trajectories (dot: start)\n" + title, fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
        save(fig, p("trajectories.png"))


def plot_time_average(d, s, title, avg_from):
    """The time-averaged mid-plane maps (void fraction, fluid and solids axial velocity) and a lateral
    profile of the mean void fraction at PROFILE_HEIGHT (default: half the mean bed height), from
    time_average.h5; the axial profile from time_average.csv."""
    p = lambda name: os.path.join(d, name)  # noqa: E731
    if os.path.exists(p("time_average.csv")):
        c = read_csv(p("time_average.csv"))
        if len(c["z_m"]):
            fig, ax = plt.subplots(figsize=(5, 6))
            ax.plot(1.0 - c["void_fraction_mean"], c["z_m"] * 1e3, label="mean solids fraction 1 - <af>")
            ax.set_xlabel("mean solids fraction")
            ax.set_ylabel("z (mm)")
            ax2 = ax.twiny()
            ax2.plot(c["solids_velocity_mean_z_m_s"] * 1e3, c["z_m"] * 1e3, "C1", lw=0.8)
            ax2.set_xlabel("mean solids axial velocity (mm/s, orange)")
            ax.set_title(f"time averages, t >= {avg_from:.3g} s: {title}", fontsize=9)
            save(fig, p("time_average_axial.png"))
    if not os.path.exists(p("time_average.h5")):
        return
    try:
        import h5py
    except ImportError:
        print(f"note: h5py is not installed (Debian: python3-h5py): {p('time_average.h5')} not drawn", file=sys.stderr)
        return
    with h5py.File(p("time_average.h5"), "r") as f:
        g = f[sorted(k for k in f.keys() if k.startswith("snapshot_"))[-1]]
        af = g["void_fraction_mean"][...]
        uf = g["fluid_velocity_mean"][...]
        us = g["solids_velocity_mean"][...]
        o = [f.attrs[f"origin_{a}"] for a in "xyz"]
        h = [f.attrs[f"spacing_{a}"] for a in "xyz"]
        t0, t1 = f.attrs["window_start_s"], f.attrs["window_end_s"]
    nz, ny, nx = af.shape
    j = ny // 2  # the mid-plane y = 0 (the middle row)
    extent = [o[0] * 1e3, (o[0] + nx * h[0]) * 1e3, o[2] * 1e3, (o[2] + nz * h[2]) * 1e3]
    solids = 1.0 - af[:, j, :]
    panels = [(solids, "mean solids fraction 1 - <af>", "viridis", False),
              (uf[:, j, :, 2] * 1e3, "mean fluid axial velocity (mm/s)", "coolwarm", True),
              (np.where(solids > 0.01, us[:, j, :, 2] * 1e3, np.nan), "mean solids axial velocity (mm/s)", "coolwarm",
               True)]
    fig, axes = plt.subplots(1, 3, figsize=(12, 6))
    for ax, (img, label, cmap, symmetric) in zip(axes, panels):
        vmax = np.nanmax(np.abs(img)) if symmetric and np.isfinite(img).any() else None
        im = ax.imshow(img, origin="lower", extent=extent, aspect="equal", cmap=cmap,
                       vmin=-vmax if vmax else None, vmax=vmax)
        fig.colorbar(im, ax=ax, shrink=0.8, label=label)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
    fig.suptitle(f"time-averaged mid-plane y = 0, {t0:.3g}-{t1:.3g} s: {title}", fontsize=10)
    save(fig, p("time_average_mid_plane.png"))
    height = PROFILE_HEIGHT if PROFILE_HEIGHT is not None else 0.5 * s.get("bed_height_mean_m", 0.0)
    k = int(np.clip((height - o[2]) / h[2], 0, nz - 1))
    x = (o[0] + (np.arange(nx) + 0.5) * h[0]) * 1e3
    fig, ax = plt.subplots(figsize=(6, 4))
    row = af[k, j, :]
    open_cells = row < 1.0 - 1e-12  # the cut-cell wall: cells outside the column keep af = 1 and no solid
    ax.plot(x[open_cells], row[open_cells], "o-", ms=3)
    ax.set_xlabel("x (mm), y = 0")
    ax.set_ylabel("mean void fraction <af>")
    ax.set_title(f"lateral profile at z = {(o[2] + (k + 0.5) * h[2]) * 1e3:.1f} mm, {t0:.3g}-{t1:.3g} s\n{title}",
                 fontsize=9)
    save(fig, p("time_average_lateral.png"))


def grid_image(s, z, v):
    """A 2-D image from scattered cell values on a regular (s, z) lattice (NaN where absent)."""
    su, zu = np.unique(np.round(s, 12)), np.unique(np.round(z, 12))
    img = np.full((len(zu), len(su)), np.nan)
    i = np.searchsorted(su, np.round(s, 12))
    k = np.searchsorted(zu, np.round(z, 12))
    img[k, i] = v
    ds = su[1] - su[0] if len(su) > 1 else 1e-3
    dz = zu[1] - zu[0] if len(zu) > 1 else 1e-3
    extent = [(su[0] - ds / 2) * 1e3, (su[-1] + ds / 2) * 1e3, (zu[0] - dz / 2) * 1e3, (zu[-1] + dz / 2) * 1e3]
    return img, extent


# ---- a sweep ----------------------------------------------------------------------------------


def ergun_dp(us, mu, rho, af, d, height):
    s = 1.0 - af
    return height * (150.0 * s * s * mu * us / (af ** 3 * d * d) + 1.75 * s * rho * us * np.abs(us) / (af ** 3 * d))


def sweep_lacey_composition(d):
    """The Lacey form of a sweep's runs (their summaries say; before it was an option: volume)."""
    for sub in sorted(os.listdir(d)):
        path = os.path.join(d, sub, "summary.json")
        if os.path.exists(path):
            with open(path) as f:
                return json.load(f).get("lacey_composition", "volume")
    return "volume"


def plot_sweep(d):
    c = read_csv(os.path.join(d, "sweep.csv"))
    with open(os.path.join(d, "sweep_summary.json")) as f:
        s = json.load(f)
    medium = s.get("medium", "?")
    order = np.argsort(c["us"])
    c = {k: v[order] for k, v in c.items()}
    us = c["us"]

    # dP vs Us with the Ergun line, the weight plateau and the tangent fit.
    fig, ax = plt.subplots(figsize=(7, 4.5))
    err = c.get("pressure_drop_std_pa")
    ax.errorbar(us * 1e3, c["pressure_drop_mean_pa"], yerr=err, fmt="o", capsize=3, label="simulation (mean +- std)")
    u = np.linspace(0, us.max() * 1.05, 200)
    if "solids_fraction_initial" in c and "d32_m" in c:
        af = 1.0 - c["solids_fraction_initial"][0]
        ax.plot(u * 1e3, ergun_dp(u, c["fluid_viscosity_pa_s"][0], c["fluid_density_kg_m3"][0], af, c["d32_m"][0],
                                  c["bed_height_initial_m"][0]),
                "C1-", label="Ergun (settled bed, d32, af = {:.3f})".format(af))
    ax.axhline(s["bed_weight_pa"], color="k", ls="--", lw=1, label="bed weight per area")
    ax.axvline(s["umf_wen_yu"] * 1e3, color="C2", ls=":", label="Umf Wen-Yu")
    if "umf_numerical" in s:
        ax.axvline(s["umf_numerical"] * 1e3, color="C3", ls="-.",
                   label="Umf numerical = {:.2f} x Wen-Yu".format(s["umf_numerical_over_wen_yu"]))
        ax.plot(u * 1e3, np.minimum(s["umf_fit_fixed_slope_pa_s_m"] * u, s["umf_fit_plateau_pa"]), "C3-", lw=0.8,
                label="tangent fit")
    ax.set_ylim(0, max(s["bed_weight_pa"], np.nanmax(c["pressure_drop_mean_pa"])) * 1.4)
    ax.set_xlabel("superficial velocity Us (mm/s)")
    ax.set_ylabel("pressure drop dP (Pa)")
    ax.set_title(f"{medium}: pressure drop vs superficial velocity")
    ax.legend(fontsize=8, loc="lower right")
    save(fig, os.path.join(d, "sweep_pressure_drop.png"))

    # Lacey index vs Us/Umf.
    keys = sorted((k for k in c if re.fullmatch(r"lacey_mean_[0-9p]+mm", k)),
                  key=lambda k: float(k[len("lacey_mean_"):-2].replace("p", ".")))
    if keys:
        fig, ax = plt.subplots(figsize=(6, 4))
        for k in keys:
            ax.plot(c["us_over_umf"], c[k], "o-", label="cell {} mm".format(k[len("lacey_mean_"):-2].replace("p", ".")))
        ax.set_xlabel("Us/Umf (-)")
        ax.set_ylabel("time-averaged Lacey index M, by {} (-)".format(sweep_lacey_composition(d)))
        ax.set_title(f"{medium}: mixing vs superficial velocity")
        ax.legend(fontsize=8)
        save(fig, os.path.join(d, "sweep_lacey.png"))

    # Fluctuations vs Us/Umf: fluid velocity (the study's figure) and relative dP fluctuation.
    if "fluid_velocity_fluctuation_over_umf" in c:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
        a1.plot(c["us_over_umf"], c["fluid_velocity_fluctuation_over_umf"], "o-")
        a1.set_xlabel("Us/Umf (-)")
        a1.set_ylabel(r"$u'_{f,z}/U_{mf}$ (-)")
        a1.set_title("RMS axial fluid velocity fluctuation")
        a2.plot(c["us_over_umf"], 100 * c["pressure_drop_relative_fluctuation"], "o-")
        a2.set_xlabel("Us/Umf (-)")
        a2.set_ylabel("std(dP) / mean(dP) (%)")
        a2.set_title("pressure-drop fluctuation")
        fig.suptitle(medium, fontsize=10)
        save(fig, os.path.join(d, "sweep_fluctuations.png"))

    # Bed expansion and MSD vs Us/Umf.
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
    a1.plot(c["us_over_umf"], c["bed_height_mean_m"] * 1e3, "o-")
    a1.set_xlabel("Us/Umf (-)")
    a1.set_ylabel("mean bed height (mm)")
    a1.set_title("bed expansion")
    if "msd_small_final" in c:
        a2.semilogy(c["us_over_umf"], c["msd_small_final"] * 1e6, "o-", label="small")
        a2.semilogy(c["us_over_umf"], c["msd_large_final"] * 1e6, "s-", label="large")
        a2.set_xlabel("Us/Umf (-)")
        a2.set_ylabel("final MSD (mm$^2$)")
        a2.set_title("mean square displacement at the end")
        a2.legend(fontsize=8)
    fig.suptitle(medium, fontsize=10)
    save(fig, os.path.join(d, "sweep_bed.png"))


# ---- the study: water and air side by side ------------------------------------------------

# The study's numbers (physics.md section 7; the paper's tables and text).
STUDY = {
    "water": {"dp_mean_pa": 651.0, "dp_std_pa": 7.0, "dp_rel": 0.011, "bed_weight_pa": 703.0, "dp_umf_pa": 675.0,
              "lacey": (0.86, 0.91)},
    "air": {"dp_mean_pa": 1168.0, "dp_std_pa": 372.0, "dp_rel": 0.3188, "bed_weight_pa": 1273.0, "dp_umf_pa": 1213.0,
            "lacey": (0.93, 0.96)},
    "umf_num_over_wy": 1.7,
    "settled_height_m": 0.093,
    "holdup": 0.626,
}
MEDIA = ("water", "air")


def run_dirs(d, medium):
    """{Us/Umf: folder} of the runs of one medium that have at least a time series."""
    out = {}
    base = os.path.join(d, medium)
    if not os.path.isdir(base):
        return out
    for sub in os.listdir(base):
        m = re.fullmatch(medium + r"_([0-9p]+)", sub)
        if m and os.path.exists(os.path.join(base, sub, "timeseries.csv")):
            out[float(m.group(1).replace("p", "."))] = os.path.join(base, sub)
    return dict(sorted(out.items()))


def summary_of(run):
    path = os.path.join(run, "summary.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def window(t, t0, t1=np.inf):
    return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def plot_paper(d):
    runs = {m: run_dirs(d, m) for m in MEDIA}
    three = {m: runs[m].get(3.0) for m in MEDIA}
    series = {m: read_csv(os.path.join(three[m], "timeseries.csv")) for m in MEDIA if three[m]}
    sums = {m: summary_of(three[m]) for m in MEDIA if three[m]}
    colour = {"water": "C0", "air": "C3"}

    # Bed height and pressure drop at 3 Umf over time (the study's transient figures).
    if series:
        fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex="col")
        for col, m in enumerate(MEDIA):
            a1, a2 = axes[0][col], axes[1][col]
            if m not in series:
                a1.set_title(f"({'ab'[col]}) {m}: no run yet")
                continue
            c = series[m]
            a1.plot(c["time"], c["bed_height"] * 1e3, color=colour[m], lw=0.8)
            a1.set_ylabel("bed height H (mm)")
            a1.set_title(f"({'ab'[col]}) {m}, Us/Umf = 3")
            a2.plot(c["time"], c["pressure_drop"], color=colour[m], lw=0.6, label="grainflow")
            a2.axhline(STUDY[m]["dp_mean_pa"], color="k", ls="--", lw=1, label="study, mean over 8-20 s")
            a2.axhspan(STUDY[m]["dp_mean_pa"] - STUDY[m]["dp_std_pa"], STUDY[m]["dp_mean_pa"] + STUDY[m]["dp_std_pa"],
                       color="0.85", zorder=0)
            late = c["pressure_drop"][c["time"] > 0.5]
            if len(late):
                a2.set_ylim(0, 1.6 * max(STUDY[m]["bed_weight_pa"], np.percentile(late, 99)))
            a2.set_xlabel("time t (s)")
            a2.set_ylabel("pressure drop dP (Pa)")
            a2.legend(fontsize=7, loc="lower right")
        save(fig, os.path.join(d, "paper_bed_height_pressure_drop_time.png"))

    # Lacey index over time at 3 Umf, three cell sizes, both media on one axis per cell size.
    cells = ["5mm", "7p5mm", "10mm"]
    if series:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharey=True)
        for ax, cell in zip(axes, cells):
            for m in series:
                k = "lacey_index_" + cell
                if k in series[m]:
                    v = np.where(series[m][k] < -0.99, np.nan, series[m][k])
                    ax.plot(series[m]["time"], v, color=colour[m], lw=0.8, label=m)
            lo, hi = STUDY["water"]["lacey"]
            ax.axhspan(lo, hi, color=colour["water"], alpha=0.12, label="study steady range, water")
            lo, hi = STUDY["air"]["lacey"]
            ax.axhspan(lo, hi, color=colour["air"], alpha=0.12, label="study steady range, air")
            ax.set_title("cell " + cell.replace("p", ".").replace("mm", " mm"))
            ax.set_xlabel("time t (s)")
        comp = next((s_.get("lacey_composition") for s_ in sums.values() if s_), "number")
        axes[0].set_ylabel(f"Lacey index M (by {comp}) (-)")
        axes[0].legend(fontsize=7, loc="lower right")
        save(fig, os.path.join(d, "paper_lacey_time.png"))

    # The sweeps: dP / weight, bed height, Lacey and u'_fz / Umf against Us/Umf.
    points = {m: [(x, summary_of(r)) for x, r in runs[m].items()] for m in MEDIA}
    points = {m: [(x, s_) for x, s_ in v if s_] for m, v in points.items()}
    if any(points.values()):
        fig, axes = plt.subplots(2, 2, figsize=(10, 7))
        for m in MEDIA:
            if not points[m]:
                continue
            x = np.array([p_[0] for p_ in points[m]])
            g = lambda k: np.array([p_[1].get(k, np.nan) for p_ in points[m]])  # noqa: E731
            axes[0][0].errorbar(x, g("pressure_drop_mean_pa") / g("bed_weight_pa"),
                                yerr=g("pressure_drop_std_pa") / g("bed_weight_pa"), fmt="o-", color=colour[m],
                                capsize=3, label=m)
            axes[0][1].plot(x, g("bed_height_mean_m") * 1e3, "o-", color=colour[m], label=m)
            axes[1][0].plot(x, g("lacey_mean_7p5mm"), "o-", color=colour[m], label=m + " (7.5 mm cells)")
            axes[1][1].plot(x, g("fluid_velocity_fluctuation_over_umf"), "o-", color=colour[m], label=m)
        axes[0][0].axhline(1, color="k", ls="--", lw=1)
        axes[0][0].set_ylabel("dP / bed weight (-)")
        axes[0][1].set_ylabel("mean bed height (mm)")
        axes[1][0].set_ylabel("time-averaged Lacey index (by number) (-)")
        axes[1][1].set_ylabel(r"$u'_{f,z}/U_{mf}$ (-)")
        for ax in axes.flat:
            ax.set_xlabel("Us/Umf (-)")
            ax.legend(fontsize=7)
        save(fig, os.path.join(d, "paper_sweep.png"))

    # Profiles at 3 Umf: radial mean axial particle velocity and axial RMS fluctuation.
    prof = {m: three[m] for m in MEDIA if three[m] and os.path.exists(os.path.join(three[m], "axial_profile.csv"))}
    if prof:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
        for m, r in prof.items():
            rad = read_csv(os.path.join(r, "radial_profile.csv"))
            ax_ = read_csv(os.path.join(r, "axial_profile.csv"))
            s_ = summary_of(r) or {}
            a1.plot(rad["r_centre_m"] * 1e3, rad["mean_axial_velocity_m_s"] * 1e3, "o-", color=colour[m],
                    label="{}, t >= {:g} s".format(m, s_.get("radial_profile_from_s", float("nan"))))
            a2.plot(ax_["rms_axial_velocity_fluctuation_m_s"] * 1e3, ax_["z_centre_m"] * 1e3, "o-", color=colour[m],
                    label="{}, t >= {:g} s".format(m, s_.get("axial_profile_from_s", float("nan"))))
        a1.axhline(0, color="0.6", lw=0.5)
        a1.set_xlabel("radius r (mm)")
        a1.set_ylabel("time-averaged axial particle velocity (mm/s)")
        a2.set_xlabel("RMS axial particle velocity fluctuation (mm/s)")
        a2.set_ylabel("height z (mm)")
        for ax in (a1, a2):
            ax.legend(fontsize=7)
        fig.suptitle("Us/Umf = 3", fontsize=10)
        save(fig, os.path.join(d, "paper_profiles.png"))

    # MSD per species at 3 Umf, both media.
    msd = {m: three[m] for m in MEDIA if three[m] and os.path.exists(os.path.join(three[m], "msd.csv"))}
    if msd:
        fig, ax = plt.subplots(figsize=(7, 4))
        for m, r in msd.items():
            c = read_csv(os.path.join(r, "msd.csv"))
            names = species_names(summary_of(r) or {})
            for k, ls in (("msd_species_0_m2", "-"), ("msd_species_1_m2", "--")):
                if k in c:
                    ax.semilogy(c["time_s"], c[k] * 1e6, ls, color=colour[m],
                                label="{}, {}".format(m, names.get(k.split("_")[2], k)))
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("mean square displacement (mm$^2$)")
        ax.set_title("Us/Umf = 3")
        ax.legend(fontsize=7)
        save(fig, os.path.join(d, "paper_msd.png"))

    # PDFs at the study's instants: coordination number, contact force, drag force.
    pdf_runs = {m: three[m] for m in MEDIA if three[m]}
    if pdf_runs:
        fig, axes = plt.subplots(2, 3, figsize=(13, 7))
        for row, m in enumerate(MEDIA):
            r = pdf_runs.get(m)
            if not r:
                continue
            if os.path.exists(os.path.join(r, "coordination_number.csv")):
                c = read_csv(os.path.join(r, "coordination_number.csv"))
                times = np.unique(c["time_s"])
                for t in (0, 2, 2.2, 16.8):
                    near = times[np.argmin(np.abs(times - t))] if len(times) else None
                    if near is None or abs(near - t) > 0.006:
                        continue
                    sel = (np.abs(c["time_s"] - near) < 1e-9) & (c["species"] == "all")
                    axes[row][0].plot(c["coordination_number"][sel], c["pdf"][sel], ".-", label=f"t = {t:g} s")
            for col, stem in ((1, "contact_force_pdf"), (2, "drag_force_pdf")):
                for f in sorted(os.listdir(r)):
                    mt = re.fullmatch(stem + r"_t([0-9p]+)s\.csv", f)
                    if not mt:
                        continue
                    c = read_csv(os.path.join(r, f))
                    if not len(c.get("species", [])):
                        continue
                    sel = c["species"] == "all"
                    axes[row][col].plot(c["force_centre_n"][sel] * 1e3, c["pdf_per_n"][sel] * 1e-3, ".-",
                                        label="t = {} s".format(mt.group(1).replace("p", ".")))
                if col == 1:
                    axes[row][col].set_yscale("log")
            axes[row][0].set_ylabel(f"{m}: PDF")
            axes[row][0].set_xlabel("coordination number (-)")
            axes[row][1].set_xlabel("total contact force (mN)")
            axes[row][2].set_xlabel("drag force (mN)")
            for ax in axes[row]:
                if ax.get_legend_handles_labels()[0]:
                    ax.legend(fontsize=7)
        save(fig, os.path.join(d, "paper_pdfs.png"))

    # Where the weight goes: the force balance per unit area beside dP, per medium.
    fb = {m: s_ for m, s_ in sums.items() if s_ and "force_balance_fluid_net_pa" in s_}
    if fb:
        fig, ax = plt.subplots(figsize=(8, 4))
        keys = [("force_balance_weight_net_pa", "net weight"), ("force_balance_drag_pa", "drag"),
                ("force_balance_fluid_net_pa", "fluid force net of buoyancy"), ("force_balance_floor_pa", "floor"),
                ("force_balance_side_wall_pa", "side wall"), ("force_balance_lid_pa", "lid"),
                ("pressure_drop_mean_pa", "dP inlet to surface")]
        w = 0.38
        for k_, m in enumerate(fb):
            vals = [fb[m].get(k, np.nan) / fb[m]["force_balance_weight_net_pa"] for k, _ in keys]
            ax.bar(np.arange(len(keys)) + (k_ - 0.5) * w, vals, w, color=colour[m], label=m)
        ax.set_xticks(np.arange(len(keys)))
        ax.set_xticklabels([n for _, n in keys], rotation=25, ha="right", fontsize=8)
        ax.set_ylabel("per unit area / net bed weight (-)")
        ax.axhline(1, color="k", lw=0.6, ls="--")
        ax.set_title("where the weight goes, Us/Umf = 3, averaging window")
        ax.legend(fontsize=8)
        save(fig, os.path.join(d, "paper_force_balance.png"))

    write_paper_table(d, runs, sums)


def write_paper_table(d, runs, sums):
    """paper_table.md: every number of the study beside grainflow's (or why it is missing)."""
    def f(v, fmt="{:.3g}"):
        return fmt.format(v) if isinstance(v, (int, float)) and v == v and v != -1 else "—"

    lines = ["# The study's numbers against grainflow's", "",
             "Generated by `examples/plot.py " + d + "` from the run folders; a dash is a run not yet finished.", "",
             "| quantity | study water | grainflow water | study air | grainflow air |", "|---|---|---|---|---|"]
    sw, sa = sums.get("water") or {}, sums.get("air") or {}
    row = lambda name, a, b, c, e: lines.append(f"| {name} | {a} | {b} | {c} | {e} |")  # noqa: E731
    row("bed weight per area (Pa)", f(STUDY["water"]["bed_weight_pa"]), f(sw.get("bed_weight_pa")),
        f(STUDY["air"]["bed_weight_pa"]), f(sa.get("bed_weight_pa")))
    row("dP mean at 3 Umf, 8-20 s (Pa)", f(STUDY["water"]["dp_mean_pa"]), f(sw.get("pressure_drop_mean_pa")),
        f(STUDY["air"]["dp_mean_pa"]), f(sa.get("pressure_drop_mean_pa")))
    row("dP std at 3 Umf (Pa)", f(STUDY["water"]["dp_std_pa"]), f(sw.get("pressure_drop_std_pa")),
        f(STUDY["air"]["dp_std_pa"]), f(sa.get("pressure_drop_std_pa")))
    row("dP relative fluctuation at 3 Umf (%)", f(100 * STUDY["water"]["dp_rel"]),
        f(100 * sw["pressure_drop_relative_fluctuation"]) if "pressure_drop_relative_fluctuation" in sw else "—",
        f(100 * STUDY["air"]["dp_rel"]),
        f(100 * sa["pressure_drop_relative_fluctuation"]) if "pressure_drop_relative_fluctuation" in sa else "—")
    row("mean bed height at 3 Umf (m)", "fig.", f(sw.get("bed_height_mean_m")), "fig.", f(sa.get("bed_height_mean_m")))
    for cell in ("5mm", "7p5mm", "10mm"):
        row(f"Lacey at 3 Umf, 15-20 s, {cell.replace('p', '.')} cells (by number)",
            "0.86-0.91", f(sw.get("lacey_mean_" + cell)), "0.93-0.96", f(sa.get("lacey_mean_" + cell)))
        row(f"  valid cells / mean occupancy, {cell.replace('p', '.')}", "table",
            f(sw.get("lacey_valid_cells_" + cell), "{:.0f}") + " / " + f(sw.get("lacey_mean_occupancy_" + cell)),
            "table", f(sa.get("lacey_valid_cells_" + cell), "{:.0f}") + " / " + f(sa.get("lacey_mean_occupancy_" + cell)))
    row("u'_fz / Umf at 3 Umf", "fig.", f(sw.get("fluid_velocity_fluctuation_over_umf")), "fig.",
        f(sa.get("fluid_velocity_fluctuation_over_umf")))
    row("final MSD small / large (mm^2)", "fig.",
        f(1e6 * sw["msd_small_final"]) + " / " + f(1e6 * sw["msd_large_final"]) if "msd_small_final" in sw else "—",
        "fig.", f(1e6 * sa["msd_small_final"]) + " / " + f(1e6 * sa["msd_large_final"]) if "msd_small_final" in sa else "—")
    sweep = {}
    for m in MEDIA:
        p_ = os.path.join(d, m, "sweep_summary.json")
        if os.path.exists(p_):
            with open(p_) as fh:
                sweep[m] = json.load(fh)
    row("Umf numerical / Umf Wen-Yu (tangent, six points)", f(STUDY["umf_num_over_wy"]),
        f(sweep.get("water", {}).get("umf_numerical_over_wen_yu")), f(STUDY["umf_num_over_wy"]),
        f(sweep.get("air", {}).get("umf_numerical_over_wen_yu")))
    lines += ["", "Runs found (Us/Umf: finished or how far it got):", ""]
    for m in MEDIA:
        parts = []
        for x, r in runs[m].items():
            s_ = summary_of(r)
            if s_:
                parts.append(f"{x:g}: done")
            else:
                c = read_csv(os.path.join(r, "timeseries.csv"))
                parts.append("{:g}: {:.2f} s so far".format(x, c["time"][-1] if len(c.get("time", [])) else 0.0))
        lines.append(f"- {m}: " + (", ".join(parts) if parts else "none"))
    path = os.path.join(d, "paper_table.md")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    written.append(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", help="a run directory (summary.json) or a sweep directory (sweep.csv)")
    ap.add_argument("--no-runs", action="store_true", help="sweep: skip the figures of each run")
    ap.add_argument("--profile-height", type=float, default=None,
                    help="height (m) of the lateral profile of the mean void fraction (default: half the mean bed "
                         "height)")
    a = ap.parse_args()
    global PROFILE_HEIGHT
    PROFILE_HEIGHT = a.profile_height
    d = a.dir
    if any(os.path.isdir(os.path.join(d, m)) for m in MEDIA) and not os.path.exists(os.path.join(d, "sweep.csv")):
        plot_paper(d)
        if not a.no_runs:
            for m in MEDIA:
                for r in run_dirs(d, m).values():
                    if summary_of(r):
                        plot_run(r)
    elif os.path.exists(os.path.join(d, "sweep.csv")):
        plot_sweep(d)
        if not a.no_runs:
            for sub in sorted(os.listdir(d)):
                if os.path.exists(os.path.join(d, sub, "summary.json")):
                    plot_run(os.path.join(d, sub))
    elif os.path.exists(os.path.join(d, "summary.json")):
        plot_run(d)
    else:
        sys.exit(f"error: {d} holds neither summary.json (a run), sweep.csv (a sweep) nor water/ or air/ (the study); "
                 "give the --out directory of water_bed, air_bed or sweep, or results/paper")
    for w in written:
        print(w)
    if not written:
        sys.exit(f"error: nothing to plot in {d}")


if __name__ == "__main__":
    main()
