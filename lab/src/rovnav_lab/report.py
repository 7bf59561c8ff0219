"""PNG plots of a lockstep run (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_track(log: dict, planned_xy: np.ndarray, radii_m: list[float], path: Path, title: str) -> None:
    """Planned vs estimated vs true track seen from above (east right, north up)."""
    fig, ax = plt.subplots(figsize=(7, 7))
    p = np.asarray(planned_xy)
    ax.plot(p[:, 1], p[:, 0], "--", color="tab:red", lw=1.5, label="planned")
    for (x, y), r in zip(p[1:], radii_m):
        ax.add_patch(plt.Circle((y, x), r, fill=False, color="tab:red", alpha=0.4))
    ax.plot(log["est_y_m"], log["est_x_m"], color="tab:blue", lw=1.2, label="estimated")
    ax.plot(log["true_y_m"], log["true_x_m"], color="black", lw=1.2, label="true")
    sig = np.asarray(log["est_sigma_m"])
    if sig.size:
        step = max(1, sig.size // 12)
        for i in range(0, sig.size, step):
            ax.add_patch(plt.Circle((log["est_y_m"][i], log["est_x_m"][i]), sig[i], fill=False,
                                    color="tab:blue", alpha=0.25, ls=":"))
    ax.plot(p[0, 1], p[0, 0], "o", color="tab:red", label="start")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# The attitude and depth plots also serve logs without truth (a real vehicle's CAN log,
# ``rovnav replay-can``): a series absent from ``log`` is not drawn.

def plot_attitude(log: dict, path: Path, t_label: str = "t [s]") -> None:
    t = log["t_s"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for ax, name in zip(axes, ("roll", "pitch", "yaw")):
        if f"true_{name}_rad" in log:
            ax.plot(t, np.degrees(log[f"true_{name}_rad"]), color="black", lw=1, label="true")
        ax.plot(t, np.degrees(log[f"est_{name}_rad"]), color="tab:blue", lw=1, label="estimated")
        if f"raw_{name}_rad" in log:
            ax.plot(t, np.degrees(log[f"raw_{name}_rad"]), color="tab:orange", lw=0.6, alpha=0.6,
                    label="unfiltered")
        ax.set_ylabel(f"{name} [deg]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(t_label)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_depth(log: dict, path: Path, t_label: str = "t [s]") -> None:
    t = log["t_s"]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    if "true_z_m" in log:
        ax.plot(t, log["true_z_m"], color="black", lw=1, label="true")
    ax.plot(t, log["est_z_m"], color="tab:blue", lw=1, label="estimated")
    if "setpoint_z_m" in log:
        ax.plot(t, log["setpoint_z_m"], "--", color="tab:red", lw=1, label="setpoint")
    ax.invert_yaxis()
    ax.set_ylabel("depth [m]")
    ax.set_xlabel(t_label)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_thrusters(log: dict, path: Path) -> None:
    t = log["t_s"]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for name, color in (("port", "tab:red"), ("starboard", "tab:green"), ("vertical", "tab:blue")):
        ax.plot(t, log[f"thr_{name}"], color=color, lw=0.8, label=name)
    ax.set_ylim(-1.05, 1.05)
    ax.set_ylabel("normalized thrust (wire)")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(log: dict, planned_xy, radii_m, out_dir: Path, title: str) -> list[str]:
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"track.png": lambda p: plot_track(log, planned_xy, radii_m, p, title),
             "attitude.png": lambda p: plot_attitude(log, p),
             "depth.png": lambda p: plot_depth(log, p),
             "thrusters.png": lambda p: plot_thrusters(log, p)}
    for name, fn in files.items():
        fn(out_dir / name)
    return sorted(files)


