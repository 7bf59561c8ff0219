"""PNG plots of a CAN-log replay (``rovnav replay-can``): track, attitude, depth (headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rovnav_lab.report import plot_attitude, plot_depth  # noqa: E402 - the mission report's


def plot_track(log: dict, path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(log["est_y_m"], log["est_x_m"], color="tab:blue", lw=1.2, label="estimated")
    ax.plot(log["est_y_m"][:1], log["est_x_m"][:1], "o", color="tab:red", label="start")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(f"{title}: dead reckoning, no thrust in a CAN log")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


T_LABEL = "t [s] from the first frame"


def write_all(log: dict, out_dir: Path, title: str) -> list[str]:
    files = {"track.png": lambda p: plot_track(log, p, title),
             "attitude.png": lambda p: plot_attitude(log, p, T_LABEL),
             "depth.png": lambda p: plot_depth(log, p, T_LABEL)}
    for name, fn in files.items():
        fn(out_dir / name)
    return sorted(files)
