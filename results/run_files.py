"""What the results scripts share: reading a collected (possibly partial) run's files and writing
a figure whole. Standard library only (matplotlib comes with the figure)."""
import csv
import os


def last_time(folder):
    """Simulated time of the last row of a (partial) run's timeseries.csv; 0 if none."""
    path = os.path.join(folder, "timeseries.csv")
    if not os.path.exists(path):
        return 0.0
    with open(path) as f:
        rows = list(csv.reader(f))
    return float(rows[-1][0]) if len(rows) > 1 else 0.0


def save_figure(fig, out):
    """fig to `out` through a temporary file, so that a stopped script leaves no half PNG."""
    fig.tight_layout()
    fig.savefig(out + ".tmp.png", dpi=110)
    os.replace(out + ".tmp.png", out)
    print(f"written {out}")
