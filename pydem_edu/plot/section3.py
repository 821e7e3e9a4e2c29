"""Figures of the paper's section 3: snapshots with the 20 m window enlarged (Figures 4, 6, 8), the
frictional work rate and the ledger in time (Figure 5), and deposit/flow parameters against the
friction angle (Figure 7), and several finished runs side by side (``compare_runs_figure``: the
full versions of tutorials 4-6).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch

from pydem_edu.io.runs import AvalancheRun
from pydem_edu.measure.deposit import front_position, rear_position, solid_thickness_profile
from pydem_edu.measure.flow import SlopeWindow
from pydem_edu.plot.snapshots import draw_discs, draw_walls
from pydem_edu.walls import Wall


def _pick_times(times: Sequence[float], count: int = 3) -> list[int]:
    """Frame indices at about 1/6, 1/2 and the end of the run (the paper shows three stages)."""
    times = np.asarray(times)
    targets = np.array([times[-1] / 6.0, times[-1] / 2.0, times[-1]])[:count]
    return sorted({int(np.argmin(np.abs(times - t))) for t in targets})


def avalanche_snapshots(frames: Mapping[str, list], radii: np.ndarray, walls: Sequence[Wall], window: SlopeWindow,
                        window_state: Mapping | None, flow: Mapping | None, title: str = "",
                        paper: Mapping | None = None, ours: Mapping | None = None) -> plt.Figure:
    """Figure 4-like: three snapshots of the whole mass, the window's velocity vectors at t_s, and the profile."""
    figure = plt.figure(figsize=(14, 8.5), layout="constrained")
    grid = figure.add_gridspec(2, 3, height_ratios=[1.25, 1.0], width_ratios=[1.3, 1.0, 0.8])
    ax = figure.add_subplot(grid[0, :])
    draw_walls(ax, walls)
    picks = _pick_times(frames["time"])
    colours = ["tab:blue", "tab:orange", "tab:red"]
    handles = []
    for colour, k in zip(colours, picks, strict=False):
        collection = draw_discs(ax, np.asarray(frames["centres"][k]), radii)
        collection.set_facecolor(colour)
        handles.append(Patch(color=colour, label=f"t = {frames['time'][k]:.1f} s"))
    corners = window.corners()
    ax.fill(corners[:, 0], corners[:, 1], fill=False, edgecolor="k", lw=1.0, ls="--")
    handles.append(Patch(fill=False, edgecolor="k", ls="--", label=f"{window.width:g} m window"))
    # frame the mass, not the stray grains: each snapshot's extent by the deposit's gap rules (a
    # grain bounced a kilometre ahead would shrink the rest below a pixel), and the window
    diameter = 2.0 * float(np.mean(radii))
    spans = [(rear_position(c[:, 0], diameter), front_position(c[:, 0], diameter))
             for c in (np.asarray(frames["centres"][k]) for k in picks)]
    x_low = min(min(low for low, _ in spans), float(corners[:, 0].min())) - 20.0
    x_high = max(max(high for _, high in spans), float(corners[:, 0].max())) + 40.0
    every = np.vstack([frames["centres"][k] for k in picks])
    shown = every[(every[:, 0] >= x_low) & (every[:, 0] <= x_high)]
    ax.set_xlim(x_low, x_high)
    ax.set_ylim(float(shown[:, 1].min()) - 15.0, max(float(shown[:, 1].max()), float(corners[:, 1].max())) + 20.0)
    outside = len(every) - len(shown)
    if outside:
        handles.append(Patch(fill=False, edgecolor="none", label=f"{outside} grain positions beyond the frame"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(handles=handles, loc="upper right", fontsize=9)
    if ours is not None:
        text = "ours: " + ", ".join(f"{k} = {ours[k]:.4g}" for k in ("L", "F", "G", "Lf", "Tf") if ours.get(k) is not None)
        if paper:
            text += "\npaper: " + ", ".join(f"{k} = {paper[k]:.4g}" for k in ("L", "F", "G", "Lf", "Tf") if k in paper)
        ax.text(0.01, 0.03, text, transform=ax.transAxes, fontsize=9, va="bottom",
                bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"})

    ax_window = figure.add_subplot(grid[1, 0:2])
    ax_profile = figure.add_subplot(grid[1, 2])
    if window_state is not None and len(window_state["position"]):
        s, h = window.coordinates(window_state["position"])
        v_along = window_state["velocity"] @ window.downslope
        v_normal = window_state["velocity"] @ window.normal
        quiver = ax_window.quiver(s, h, v_along, v_normal, np.hypot(v_along, v_normal), angles="xy",
                                  scale_units="xy", scale=6.0, cmap="viridis", width=0.003)
        figure.colorbar(quiver, ax=ax_window, label="speed [m/s]", shrink=0.8)
        ax_window.set_xlim(-0.5 * window.width - 2.0, 0.5 * window.width + 10.0)
        ax_window.set_ylim(-0.5, max(5.0, float(h.max()) + 3.0))
        profile = window_state["profile"]
        filled = profile["count"] > 0
        ax_profile.plot(profile["velocity"][filled], profile["height"][filled], "o-", color="tab:green")
        ax_profile.set_ylim(ax_window.get_ylim())
    ax_window.axhline(0.0, color="0.2", lw=1.5)
    ax_window.set_aspect("equal")
    ax_window.set_xlabel("distance along the slope from the window centre [m]")
    ax_window.set_ylabel("height above the bed [m]")
    label = "velocity vectors in the window"
    if flow:
        label += (f" at t = {flow['t_s']:.1f} s: N_d = {flow['N_d']}, V_m = {flow['V_m']:.1f} m/s, "
                  f"zeta = {flow['zeta']:.2f}")
    ax_window.set_title(label, fontsize=10)
    ax_profile.set_xlabel("mean down-slope velocity [m/s]")
    ax_profile.set_ylabel("height above the bed [m]")
    ax_profile.set_title("velocity profile", fontsize=10)
    ax_profile.grid(alpha=0.3)
    if title:
        figure.suptitle(title)
    return figure


def timeseries_figure(series: Mapping[str, Sequence[float]], title: str = "") -> plt.Figure:
    """Figure 5 (frictional work rate against time), the front and rear positions, and the ledger."""
    t = np.asarray(series["time_s"])
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.2), layout="constrained")
    axes[0].plot(t, np.asarray(series["friction_power_W"]) / 1e6, color="tab:red")
    axes[0].set_ylabel("frictional work rate [MW per m of thickness]")
    axes[0].set_title("energy dissipated by sliding, per second (Figure 5)", fontsize=10)
    axes[1].plot(t, series["X_front_m"], label="X_front (40 d gap rule)")
    axes[1].plot(t, series["X_rear_m"], label="X_rear (7.5 d gap rule)")
    axes[1].set_ylabel("x [m]")
    axes[1].legend(fontsize=9)
    for key, label in (("kinetic_J", "kinetic"), ("dissipated_friction_J", "dissipated: friction"),
                       ("dissipated_normal_J", "dissipated: normal (CR)"), ("dissipated_damping_J", "dissipated: damping"),
                       ("residual_J", "balance residual")):
        values = np.asarray(series[key])
        if np.any(values != 0.0):
            axes[2].plot(t, values / 1e9, label=label)
    axes[2].set_ylabel("energy [GJ per m of thickness]")
    axes[2].legend(fontsize=9)
    for ax in axes:
        ax.set_xlabel("time after release [s]")
        ax.grid(alpha=0.3)
    if title:
        figure.suptitle(title)
    return figure


def friction_sweep_figure(rows: Sequence[Mapping], title: str = "", ours_label: str = "pydem-edu") -> plt.Figure:
    """Figure 7: flow (V_m, zeta) and deposit (L, G, F, Lf) parameters against phi_m = delta (models 3-9).

    ``rows``: one mapping per model with ``friction_deg`` [deg] and, for each quantity, ``ours`` and
    ``paper`` sub-mappings (m, deg, m/s; a missing or None value is not drawn).  An optional
    ``ours_sd`` sub-mapping (same units) draws ours with error bars of that size, e.g. the sample
    standard deviation of an ensemble of packings whose means are ``ours`` (None: no bar).
    """
    quantities = (("V_m", "V_m [m/s]"), ("zeta", "zeta"), ("L", "L [m]"), ("Lf", "Lf [m]"), ("G", "G [deg]"),
                  ("F", "F [deg]"))

    def values(row: Mapping, part: str, key: str) -> float:
        value = (row.get(part) or {}).get(key)
        return np.nan if value is None else float(value)

    rows = sorted(rows, key=lambda r: r["friction_deg"])
    x = [r["friction_deg"] for r in rows]
    spread = any("ours_sd" in r for r in rows)
    figure, axes = plt.subplots(2, 3, figsize=(13, 7), layout="constrained")
    for ax, (key, label) in zip(axes.ravel(), quantities, strict=True):
        ax.plot(x, [values(r, "paper", key) for r in rows], "s--", color="0.4", label="paper (PFC2D)")
        ours = [values(r, "ours", key) for r in rows]
        if spread:
            ax.errorbar(x, ours, yerr=[values(r, "ours_sd", key) for r in rows], fmt="o-", color="tab:blue",
                        ecolor="tab:blue", elinewidth=1.0, capsize=3, label=ours_label)
        else:
            ax.plot(x, ours, "o-", color="tab:blue", label=ours_label)
        ax.set_xlabel("phi_m = delta [deg]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=9)
    if title:
        figure.suptitle(title)
    return figure


def compare_runs_figure(runs: Mapping[str, AvalancheRun], title: str = "") -> plt.Figure:
    """Several finished section 3 runs side by side (the full versions of tutorials 3, 4 and 5).

    (a) the deposits' solid thickness along x (``solid_thickness_profile``), with L ours / paper;
    (b) the front X_front against time; (c) the frictional work rate (Figure 5); (d) the velocity
    profile in the 20 m window at t_s (the insets of Figures 4, 6 and 8).  ``runs``: label -> run.
    """
    figure = plt.figure(figsize=(14, 8.5), layout="constrained")
    grid = figure.add_gridspec(2, 3)
    ax_deposit = figure.add_subplot(grid[0, :])
    ax_front, ax_friction, ax_profile = (figure.add_subplot(grid[1, k]) for k in range(3))
    left, right = np.inf, -np.inf
    for k, (label, run) in enumerate(runs.items()):
        colour = f"C{k}"
        ours, paper = run.metrics["ours"], run.metrics.get("paper") or {}
        length = f"L = {ours['L']:.0f} m" + (f" (paper {paper['L']:.0f})" if "L" in paper else "")
        x, thickness = solid_thickness_profile(run.final["centres"], run.final["radii"])
        ax_deposit.step(x, thickness, where="mid", color=colour, lw=1.5, label=f"{label}: {length}")
        ax_deposit.axvline(ours["X_front"], color=colour, lw=0.8, ls=":")
        ax_deposit.axvline(ours["X_rear"], color=colour, lw=0.8, ls="--")
        left, right = min(left, ours["X_rear"] - 60.0), max(right, ours["X_front"] + 100.0)
        series = run.series
        ax_front.plot(series["time_s"], series["X_front_m"], color=colour, label=label)
        ax_friction.plot(series["time_s"], series["friction_power_W"] / 1e6, color=colour, label=label)
        filled = run.profile["particles"] > 0
        ax_profile.plot(run.profile["mean_downslope_velocity_mps"][filled], run.profile["height_above_bed_m"][filled],
                        "o-", color=colour, ms=3, label=label)
    ax_deposit.set_xlim(left, right)
    ax_deposit.set_ylim(bottom=0.0)
    ax_deposit.set_xlabel("x [m] (0: the foot of the slope's arc; dashed: X_rear, dotted: X_front)")
    ax_deposit.set_ylabel("solid thickness [m]")
    ax_deposit.set_title("deposits at rest: disc area per metre of x, in 10 m columns", fontsize=10)
    ax_deposit.legend(fontsize=9, loc="upper right")
    ax_front.set_ylabel("X_front [m]")
    ax_front.set_title("front against time", fontsize=10)
    ax_friction.set_ylabel("frictional work rate [MW per m]")
    ax_friction.set_title("work done by friction (Figure 5)", fontsize=10)
    for ax in (ax_front, ax_friction):
        ax.set_xlabel("time after release [s]")
    ax_profile.set_xlabel("mean down-slope velocity [m/s]")
    ax_profile.set_ylabel("height above the bed [m]")
    ax_profile.set_title("velocity profile in the 20 m window at t_s", fontsize=10)
    for ax in (ax_deposit, ax_front, ax_friction, ax_profile):
        ax.grid(alpha=0.3)
    ax_profile.legend(fontsize=8)
    if title:
        figure.suptitle(title)
    return figure
