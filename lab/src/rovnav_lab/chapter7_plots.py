"""The chapter-7 report's figures (matplotlib, headless), after the thesis's Figs. 7.6, 7.8, 7.10."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rovnav_lab import chapter7 as c7  # noqa: E402

VARIANT_STYLE = {"seed": ("tab:blue", "seed (thesis) estimator"),
                 "default": ("tab:orange", "default estimator")}


def plot_all(results: dict[str, dict[str, c7.Outcome]], out: Path) -> list[str]:
    """Write the PNGs into ``out``; their file names, in report order."""
    names = []
    for name, fn in (("stationary.png", _stationary), ("depth.png", _depth),
                     ("heading.png", _heading), ("square.png", _square)):
        fig = fn(results)
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
        names.append(name)
    return names


def _stationary(results: dict[str, Any]) -> Any:
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for variant, o in results["stationary"].items():
        colour, label = VARIANT_STYLE[variant]
        s = o.series
        for ax, key in zip(axes, ("roll_rad", "pitch_rad", "yaw_rad")):
            ax.plot(s["t_s"] / 60.0, s[key], color=colour, lw=1, label=label)
            ax.set_ylabel(key.replace("_rad", " [rad]"))
    axes[0].set_title("Stationary filter test (thesis Figs. 7.5, 7.6): centred to zero")
    axes[-1].set_xlabel("time [min]")
    axes[0].legend(loc="best")
    fig.tight_layout()
    return fig


def _depth(results: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6, 5))
    depths = np.array(c7.DEPTHS_M)
    ax.plot(depths, np.array(c7.THESIS_DEPTHS_M) - depths, "ks", label="thesis (sensor)")
    for variant, o in results["depth"].items():
        colour, label = VARIANT_STYLE[variant]
        ax.plot(o.series["true_m"], np.array(o.series["est_m"]) - np.array(o.series["true_m"]),
                "o", color=colour, label=label)
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("depth held [m]")
    ax.set_ylabel("reading - depth [m]")
    ax.set_title("Depth measurements (thesis 7.2)")
    ax.legend(loc="best")
    fig.tight_layout()
    return fig


def _heading(results: dict[str, Any]) -> Any:
    fig, axes = plt.subplots(len(c7.HEADING_KI), 2, figsize=(10, 8), sharex=True)
    for row, ki in enumerate(c7.HEADING_KI):
        for variant, o in results[f"heading_ki_{ki:.2f}"].items():
            colour, label = VARIANT_STYLE[variant]
            s = o.series
            axes[row, 0].plot(s["t_s"], s["yaw_deg"], color=colour, lw=1, label=label)
            axes[row, 1].plot(s["t_s"], s["thr_port"], color=colour, lw=1)
            axes[row, 1].plot(s["t_s"], s["thr_starboard"], color=colour, lw=1, ls="--")
        axes[row, 0].axhline(90.0, color="tab:red", lw=1)
        axes[row, 0].set_ylabel(f"Ki {ki:.2f}: yaw [deg]")
        axes[row, 1].set_ylabel("port, stbd")
    axes[0, 0].set_title("Yaw step (thesis Fig. 7.8); red: setpoint")
    axes[0, 1].set_title("control inputs (dashed: starboard)")
    axes[0, 0].legend(loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def _square(results: dict[str, Any]) -> Any:
    variants = list(results["square"].items())
    fig, axes = plt.subplots(1, len(variants), figsize=(6 * len(variants), 6))
    for ax, (variant, o) in zip(np.atleast_1d(axes), variants):
        log, planned = o.series["log"], np.asarray(o.series["planned_xy"])
        ax.plot(planned[:, 1], planned[:, 0], "r--", lw=1.5, label="planned")
        ax.plot(log["est_y_m"], log["est_x_m"], color="tab:blue", lw=1.2, label="estimated")
        ax.plot(log["true_y_m"], log["true_x_m"], color="black", lw=0.8, alpha=0.6, label="true")
        tracked = o.series.get("tracked_xy")
        if tracked is not None and len(tracked):
            ax.plot(tracked[:, 1], tracked[:, 0], ".", color="tab:purple", ms=3,
                    label="overhead tracker")
        ax.plot(planned[0, 1], planned[0, 0], "ro", label="start")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_title(f"Square with cable pull: {VARIANT_STYLE[variant][1]}")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig
