"""PNG plots of a CAN-log replay (``rovnav replay-can``): track, attitude, depth (headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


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


def plot_attitude(log: dict, path: Path) -> None:
    t = log["t_s"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for ax, name in zip(axes, ("roll", "pitch", "yaw")):
        ax.plot(t, np.degrees(log[f"est_{name}_rad"]), color="tab:blue", lw=1, label="estimated")
        ax.plot(t, np.degrees(log[f"raw_{name}_rad"]), color="tab:orange", lw=0.6, alpha=0.6,
                label="unfiltered")
        ax.set_ylabel(f"{name} [deg]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s] from the first frame")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_depth(log: dict, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(log["t_s"], log["est_z_m"], color="tab:blue", lw=1, label="estimated")
    ax.invert_yaxis()
    ax.set_ylabel("depth [m]")
    ax.set_xlabel("t [s] from the first frame")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(log: dict, out_dir: Path, title: str) -> list[str]:
    files = {"track.png": lambda p: plot_track(log, p, title),
             "attitude.png": lambda p: plot_attitude(log, p),
             "depth.png": lambda p: plot_depth(log, p)}
    for name, fn in files.items():
        fn(out_dir / name)
    return sorted(files)
