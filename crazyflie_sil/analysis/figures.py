"""The report's figures as PNG files (report §IV, Figs. 4–9, plus controller internals).

Why ``Figure`` + ``FigureCanvasAgg`` and not ``pyplot``: no global backend or figure state,
so the report works headless, in threads and next to a user's interactive session, and no
figure is ever left open. Every function takes the flight, its metrics and optionally a
compared flight with its :class:`~crazyflie_sil.analysis.compare.Alignment`, writes one PNG
and returns its path. Long streams are decimated to at most :data:`MAX_POINTS` points per
line (a 60 s flight has 30,000 samples per stream; the eye cannot see more than the pixels).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401 - registers the "3d" projection

from crazyflie_sil.analysis import metrics as M
from crazyflie_sil.analysis.compare import Alignment, aligned_times
from crazyflie_sil.analysis.load import FlightData, Series

MAX_POINTS = 6000
DPI = 110
THIS = "C0"
OTHER = "C1"
AXIS_COLORS = ("C0", "C2", "C3")
MOTOR_COLORS = ("C0", "C1", "C2", "C3")



MAX_SPHERES = 200
"""Distinct waypoint positions drawn with their tolerance sphere and label (beyond: points)."""
MAX_LABELS = 8
"""Waypoint numbers written at one position (a revisited point lists the first few)."""
MAX_BARS = 500
"""Waypoints drawn as bars in the time-per-waypoint figure (beyond: as filled steps)."""
MAX_BAR_LABELS = 60
"""Waypoints whose bar gets its time written on it and its own tick (beyond: the bars only)."""

def _dec(n: int) -> slice:
    return slice(None, None, max(1, int(np.ceil(n / MAX_POINTS))))


def _label(data: FlightData, default: str) -> str:
    return f"{default} ({data.source.name})" if data.source.name else default


def _save(fig: Figure, path: Path) -> Path:
    # fast zlib level: a 1 MB figure encodes in a tenth of the default time, size ×1.5
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 1})
    return path


def _grid(rows: int, figsize: tuple[float, float], top: float = 0.93) -> tuple[Figure, Any]:
    """A column of shared-x axes with fixed margins (constrained layout costs an extra draw)."""
    fig = Figure(figsize=figsize)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.07, top=top, hspace=0.2)
    return fig, axes


def _title(fig: Figure, text: str) -> None:
    """Figure title on the left, clear of the legend above the first axes (on the right)."""
    fig.suptitle(text, x=0.09, ha="left", fontsize=11)


def _min_span(ax: Any, span: float) -> None:
    """Keep at least ``span`` of y range, so a flat signal does not zoom into float noise."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = (hi + lo) / 2
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _legend_above(ax: Any, ncol: int) -> None:
    """Legend in the gap above the axes, so it never hides data."""
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 0.98), ncol=ncol, fontsize=7,
              frameon=False, borderaxespad=0.0)


def _waypoints(metrics: dict[str, Any]) -> list[list[float]]:
    return [w["position"] for w in metrics.get("waypoints", [])]


def trajectory_3d(data: FlightData, metrics: dict[str, Any], path: Path,
                  other: FlightData | None = None, al: Alignment | None = None) -> Path:
    """Fig. 4/7: the 3-D path, the waypoints and their tolerance spheres."""
    fig = Figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    pos = data.position
    assert pos is not None
    s = _dec(len(pos))
    name = "ground truth" if pos is data.truth else "estimate"
    ax.plot(*pos.position[s].T, color=THIS, lw=1.2, label=_label(data, f"this flight, {name}"))
    if other is not None and other.position is not None:
        op = other.position
        t = aligned_times(op.t, al)
        sel = M.window(t, metrics.get("t_first"), metrics.get("t_end"))
        sel = sel if sel.any() else np.ones(len(t), bool)
        p = op.position[sel][_dec(int(sel.sum()))]
        ax.plot(*p.T, color=OTHER, lw=1.2, ls="--", label=_label(other, "compared"))
    tol = float((metrics.get("config") or {}).get("tolerance") or M.TOLERANCE)
    u, v = np.mgrid[0:2 * np.pi:16j, 0:np.pi:9j]
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    wps = _waypoints(metrics)
    # one sphere and one label per distinct position (a plan may revisit a point, or have
    # thousands of waypoints: grouping keeps this linear, and past MAX_SPHERES distinct
    # points only the points are drawn)
    groups: dict[tuple[float, ...], list[int]] = {}
    for i, w in enumerate(wps):
        groups.setdefault(tuple(round(c, 6) for c in w), []).append(i + 1)
    spheres = len(groups) <= MAX_SPHERES
    if wps:
        ax.scatter(*np.asarray(wps, dtype=float).T, color="red", s=25, depthshade=False,
                   label=f"waypoints ({tol * 100:g} cm spheres)" if spheres else
                   f"waypoints ({len(groups)} distinct points)")
    for key, indices in groups.items() if spheres else ():
        w = np.asarray(key)
        ax.plot_wireframe(*(w[:, None, None] + tol * sphere), color="red", lw=0.4, alpha=0.6)
        label = ",".join(str(j) for j in indices[:MAX_LABELS])
        if len(indices) > MAX_LABELS:
            label += f",… ({len(indices)})"
        ax.text(w[0], w[1], w[2] + 0.06, label, color="darkred", fontsize=9)
    pts = np.vstack([pos.position, np.asarray(wps).reshape(-1, 3)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 0.2)
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span[0] / 2 - 0.05, mid[0] + span[0] / 2 + 0.05)
    ax.set_ylim(mid[1] - span[1] / 2 - 0.05, mid[1] + span[1] / 2 + 0.05)
    ax.set_zlim(max(0.0, mid[2] - span[2] / 2 - 0.05), mid[2] + span[2] / 2 + 0.05)
    ax.set_box_aspect(tuple(span + 0.1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ft = metrics.get("flight_time")
    ax.set_title(f"Trajectory — {metrics.get('status')}, flight time "
                 f"{ft:.2f} s" if ft is not None else f"Trajectory — {metrics.get('status')}")
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, path)


def _mark_waypoints(ax: Any, metrics: dict[str, Any]) -> None:
    done = [w["t_done"] for w in metrics.get("waypoints", []) if w.get("t_done") is not None]
    if done and len(done) <= MAX_BARS:  # thousands of lines would only grey the plot
        ax.vlines(done, 0, 1, transform=ax.get_xaxis_transform(), color="0.7", lw=0.6,
                  ls=":")


def position_profiles(data: FlightData, metrics: dict[str, Any], path: Path,
                      other: FlightData | None = None, al: Alignment | None = None) -> Path:
    """Fig. 5/8: x, y, z against time with the setpoint and its tolerance band."""
    fig, axes = _grid(3, (10, 8))
    pos = data.position
    assert pos is not None
    s = _dec(len(pos))
    tol = float((metrics.get("config") or {}).get("tolerance") or M.TOLERANCE)
    for j, ax in enumerate(axes):
        ax.plot(pos.t[s], pos.position[s, j], color=THIS, lw=1.1,
                label="ground truth" if pos is data.truth else "estimate")
        if data.setpoint is not None and len(data.setpoint):
            sp = data.setpoint
            ax.step(sp.t, sp.v[:, j], where="post", color="k", lw=0.9, label="setpoint")
            ax.fill_between(sp.t, sp.v[:, j] - tol, sp.v[:, j] + tol, step="post",
                            color="k", alpha=0.08, lw=0, label=f"±{tol * 100:g} cm")
        if other is not None and other.position is not None:
            op = other.position
            so = _dec(len(op))
            ax.plot(aligned_times(op.t, al)[so], op.position[so, j], color=OTHER, lw=1.1,
                    ls="--", label=_label(other, "compared"))
        _mark_waypoints(ax, metrics)
        ax.set_ylabel(f"{M.AXES[j]} [m]")
        _min_span(ax, 0.2)
        ax.grid(alpha=0.3)
    _legend_above(axes[0], ncol=4)
    axes[-1].set_xlabel("time [s] (this flight's clock)")
    t0, t1 = metrics.get("t_first"), metrics.get("t_end")
    if t0 is not None and t1 is not None:
        axes[-1].set_xlim(min(t0, pos.t[0]), max(t1, t0 + 1e-3) + 0.5)
    _title(fig, "Position profiles")
    return _save(fig, path)


MAX_EVENT_LINES = 1000
"""Commands drawn as lines in the commands figure (their names up to MAX_BAR_LABELS)."""


def sequence_commands(data: FlightData, metrics: dict[str, Any], path: Path) -> Path:
    """A sequence plan's flight as the drone saw it: each command it handled (a line at its
    time, red if refused), the setpoint's modes per axis and the high-level commander's
    planner state (``controller/setpoint``)."""
    from crazyflie_sil.firmware.planner import PlannerState
    from crazyflie_sil.firmware.setpoint import Mode
    from crazyflie_sil.streams import SETPOINT_JOINTS

    fig = Figure(figsize=(10, 6.5))
    axes = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.09, top=0.9, hspace=0.12)
    full = data.series.get("setpoint_full")
    ax = axes[0]
    if full is not None and full.v.shape[1] == len(SETPOINT_JOINTS):
        for k, axis in enumerate(("x", "y", "z", "yaw")):
            col = SETPOINT_JOINTS.index(f"mode.{axis}")
            ax.step(full.t, full.v[:, col] + 0.06 * (k - 1.5), where="post", lw=1.2,
                    label=f"mode.{axis}")
        col = SETPOINT_JOINTS.index("planner.state")
        axes[1].step(full.t, full.v[:, col], where="post", color="k", lw=1.2)
    ax.set_yticks([int(m) for m in Mode], [m.name.lower() for m in Mode])
    ax.set_ylabel("setpoint mode")
    axes[1].set_yticks([int(p) for p in PlannerState], [p.name.lower() for p in PlannerState])
    axes[1].set_ylabel("planner")
    axes[1].set_xlabel("time [s]")
    for e in data.events[:MAX_EVENT_LINES]:
        color = "0.6" if e.get("accepted") else "red"
        for a in axes:
            a.axvline(float(e["t"]), color=color, lw=0.5, ls="--", zorder=0)
        if len(data.events) <= MAX_BAR_LABELS:
            ax.text(float(e["t"]), 2.35, str(e.get("command", "")), rotation=90,
                    fontsize=7, va="top", ha="right", color=color)
    ax.set_ylim(-0.3, 2.4)
    ax.legend(fontsize=8, loc="center right")
    refused = sum(1 for e in data.events if not e.get("accepted"))
    _title(fig, f"Commands: {len(data.events)} handled" + (f", {refused} refused" if refused
                                                             else ""))
    return _save(fig, path)


def waypoint_times(data: FlightData, metrics: dict[str, Any], path: Path,
                   other: FlightData | None = None, compare: dict[str, Any] | None = None,
                   ) -> Path:
    """Fig. 6/9: time spent on each waypoint, split into reaching it and holding it."""
    fig = Figure(figsize=(9, 5))
    ax = fig.add_subplot()
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.11, top=0.92)
    rows = metrics.get("waypoints", [])
    idx = np.array([w["index"] for w in rows], dtype=float)
    groups = [("this flight", THIS, rows)]
    if compare is not None:
        groups.append((_label(other, "compared") if other else "compared", OTHER,
                       [{"index": w["index"], "time": w["time"],
                         "time_to_reach": w["time_to_reach"], "time_held": w["time_held"]}
                        for w in compare["waypoints"]]))
    width = 0.8 / len(groups)
    top = 0.0
    for g, (name, color, rs) in enumerate(groups):
        x = idx[: len(rs)] - 0.4 + width * (g + 0.5)
        reach = np.array([w.get("time_to_reach") or 0.0 for w in rs])
        held = np.array([w.get("time_held") or 0.0 for w in rs])
        total = np.array([w.get("time") if w.get("time") is not None else np.nan for w in rs])
        if len(rs) <= MAX_BARS:
            ax.bar(x, reach, width, color=color, alpha=0.9, label=f"{name}: reaching")
            ax.bar(x, held, width, bottom=reach, color=color, alpha=0.45, hatch="//",
                   label=f"{name}: holding")
        elif len(x):  # thousands of waypoints: the same two areas as steps (bars cost ~ms
            # each; a filled ``stairs`` patch computes its limits vertex by vertex in Python)
            edges = np.append(x - width / 2, x[-1] + width / 2)
            lo, hi = np.append(reach, reach[-1]), np.append(reach + held, (reach + held)[-1])
            ax.fill_between(edges, 0.0, lo, step="post", color=color, alpha=0.9, lw=0,
                            label=f"{name}: reaching")
            ax.fill_between(edges, lo, hi, step="post", color=color, alpha=0.45, lw=0,
                            label=f"{name}: holding")
        top = max(top, float(np.nanmax(total, initial=0.0)), float(np.max(reach + held,
                                                                        initial=0.0)))
        for xi, ti in zip(x, total, strict=True) if len(rs) <= MAX_BAR_LABELS else ():
            if np.isfinite(ti):
                ax.text(xi, ti, f"{ti:.2f}", ha="center", va="bottom", fontsize=7)
        # the waypoint that was active when the flight ended (crash, timeout, cut bag)
        t_end = metrics.get("t_end") if g == 0 else None
        for xi, w in zip(x, rs, strict=True) if t_end is not None else ():
            if t_end is not None and w.get("t_start") is not None and w.get("t_done") is None:
                spent = max(t_end - w["t_start"], 0.0)
                ax.bar(xi, spent, width, color="none", edgecolor="red", hatch="xx", lw=0.8,
                       label="unfinished (until the end)")
                ax.text(xi, spent, f"{spent:.2f}+", ha="center", va="bottom", fontsize=7,
                        color="red")
                top = max(top, spent)
    if len(idx) <= MAX_BAR_LABELS:
        ax.set_xticks(idx, [f"{int(i)}" for i in idx])
    ax.set_xlabel("waypoint")
    ax.set_ylabel("time [s]")
    ft = metrics.get("flight_time")
    title = "Time per waypoint"
    if ft is not None:
        title += f" — flight time {ft:.2f} s"
    if compare is not None and compare.get("flight_time") is not None:
        title += f" vs {compare['flight_time']:.2f} s"
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    ax.set_ylim(0.0, max(top, 0.1) * 1.3)  # headroom for the legend above the bars
    ax.legend(fontsize=8, loc="upper left", ncol=3)
    return _save(fig, path)


def attitude(data: FlightData, metrics: dict[str, Any], path: Path,
             other: FlightData | None = None, al: Alignment | None = None) -> Path:
    """Roll, pitch, yaw of the ground truth against the attitude setpoint, and the tilt."""
    fig, axes = _grid(4, (10, 9))
    pos = data.position
    assert pos is not None
    s = _dec(len(pos))
    eul = np.degrees(M.quat_to_euler(pos.orientation[s]))
    names = ("roll", "pitch", "yaw")
    for j in range(3):
        ax = axes[j]
        ax.plot(pos.t[s], eul[:, j], color=THIS, lw=1.0, label="ground truth")
        if data.attitude_sp is not None and len(data.attitude_sp):
            a = data.attitude_sp
            sa = _dec(len(a))
            ax.plot(a.t[sa], np.degrees(a.v[sa, j]), color="k", lw=0.7, alpha=0.7,
                    label="setpoint")
        if other is not None and other.position is not None and (
                j == 2 or other.truth is not None):
            op = other.position
            so = _dec(len(op))
            ax.plot(aligned_times(op.t, al)[so], np.degrees(M.quat_to_euler(
                op.orientation[so])[:, 2]), color=OTHER, lw=1.0, ls="--",
                label=_label(other, "compared"))
        ax.set_ylabel(f"{names[j]} [deg]")
        _min_span(ax, 2.0)
        ax.grid(alpha=0.3)
        _legend_above(ax, ncol=3)
    axes[3].plot(pos.t[s], M.tilt_deg(pos.orientation[s]), color=THIS, lw=1.0)
    if metrics.get("peak_tilt_deg") is not None:
        axes[3].axhline(metrics["peak_tilt_deg"], color="r", lw=0.7, ls="--",
                        label=f"peak {metrics['peak_tilt_deg']:.1f}°")
        axes[3].legend(loc="upper right", fontsize=8)
    axes[3].set_ylabel("tilt [deg]")
    _min_span(axes[3], 2.0)
    axes[3].set_xlabel("time [s]")
    axes[3].grid(alpha=0.3)
    _title(fig, "Attitude (ZYX, standard pitch sign) vs controller setpoint")
    return _save(fig, path)


def motors(data: FlightData, metrics: dict[str, Any], path: Path) -> Path:
    """PWM per motor with the 0 and 65535 limits, and rotor thrust when recorded."""
    panels = 2 if data.rotor_thrust is not None else 1
    fig, axes = _grid(panels, (10, 3.5 * panels + 1), top=0.92)
    m = data.motors
    ax = axes[0]
    if m is not None and len(m):
        s = _dec(len(m))
        stats = metrics.get("motors", {})
        # raw commands faint, a 50 ms moving mean on top: PWM chatters by several thousand
        # counts per tick (design.md §3), which hides the trend
        dt = float(np.median(np.diff(m.t))) if len(m) > 1 else 0.002
        win = max(1, round(0.05 / dt))
        kernel = np.ones(win) / win
        for j in range(m.v.shape[1]):
            name = f"m{j + 1}"
            st = stats.get(name, {})
            color = MOTOR_COLORS[j % 4]
            ax.plot(m.t[s], m.v[s, j], color=color, lw=0.4, alpha=0.25)
            ax.plot(m.t[s], np.convolve(m.v[:, j], kernel, mode="same")[s], color=color,
                    lw=1.1, label=f"{name}: mean {st.get('mean') or 0:.0f}, sat. "
                    f"{st.get('saturation_time') or 0:.2f} s")
        ax.axhline(M.PWM_MAX, color="r", lw=0.8, ls="--")
        ax.axhline(0.0, color="r", lw=0.8, ls="--")
        _legend_above(ax, ncol=4)
    ax.set_ylabel("PWM [counts]")
    ax.grid(alpha=0.3)
    if panels == 2:
        r = data.rotor_thrust
        assert r is not None
        s = _dec(len(r))
        for j in range(r.v.shape[1]):
            axes[1].plot(r.t[s], r.v[s, j], color=MOTOR_COLORS[j % 4], lw=0.6,
                         label=f"m{j + 1}")
        axes[1].set_ylabel("rotor thrust [N]")
        _legend_above(axes[1], ncol=4)
        axes[1].grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    _title(fig, "Motor commands (faint: every tick; solid: 50 ms mean)")
    return _save(fig, path)


def _series_plot(ax: Any, series: Series | None, scale: float,
                 names: tuple[str, str, str]) -> None:
    if series is None or not len(series):
        return
    s = _dec(len(series))
    # z last in the legend but drawn first and faint: the yaw-rate setpoint chatters (yaw
    # noise through the yaw kd) and would hide the roll/pitch setpoints otherwise
    for j in range(min(3, series.v.shape[1])):
        ax.plot(series.t[s], series.v[s, j] * scale, color=AXIS_COLORS[j], lw=0.8, ls="--",
                alpha=0.4 if j == 2 else 0.9, zorder=1.5 if j == 2 else 2.0,
                label=f"setpoint {names[j]}")


def controller_stages(data: FlightData, metrics: dict[str, Any], path: Path) -> Path:
    """The cascade's setpoints (dashed) against the measured quantity (solid), per stage."""
    fig, axes = _grid(3, (10, 10))
    tr = data.truth
    if tr is not None and len(tr):
        s = _dec(len(tr))
        vw = M.body_to_world(tr.orientation[s], tr.linear[s])
        eul = np.degrees(M.quat_to_euler(tr.orientation[s]))
        rates = np.degrees(tr.angular[s])
        for j in range(3):
            axes[0].plot(tr.t[s], vw[:, j], color=AXIS_COLORS[j], lw=0.9, zorder=3,
                         label=("vx", "vy", "vz")[j])
            axes[1].plot(tr.t[s], eul[:, j], color=AXIS_COLORS[j], lw=0.9, zorder=3,
                         label=("roll", "pitch", "yaw")[j])
            axes[2].plot(tr.t[s], rates[:, j], color=AXIS_COLORS[j], lw=0.6, alpha=0.9, zorder=3,
                         label=("p", "q", "r")[j])
    _series_plot(axes[0], data.velocity_sp, 1.0, ("vx", "vy", "vz"))
    _series_plot(axes[1], data.attitude_sp, np.degrees(1.0), ("roll", "pitch", "yaw"))
    _series_plot(axes[2], data.rate_sp, np.degrees(1.0), ("p", "q", "r"))
    axes[0].set_ylabel("velocity, world [m/s]")
    axes[1].set_ylabel("attitude [deg]")
    axes[2].set_ylabel("body rate [deg/s]")
    for ax, span in zip(axes, (0.2, 2.0, 10.0), strict=True):
        _min_span(ax, span)
    for ax in axes:
        ax.grid(alpha=0.3)
        _legend_above(ax, ncol=6)
    axes[-1].set_xlabel("time [s]")
    _title(fig, "Controller stages: setpoint (dashed) vs ground truth (solid)")
    return _save(fig, path)


def all_figures(data: FlightData, metrics: dict[str, Any], out: Path,
                other: FlightData | None = None, al: Alignment | None = None,
                compare: dict[str, Any] | None = None) -> dict[str, str]:
    """Write every figure into ``out``; ``{name: path}``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "trajectory_3d": trajectory_3d(data, metrics, out / "trajectory_3d.png", other, al),
        "position": position_profiles(data, metrics, out / "position.png", other, al),
    }
    if data.is_sequence:
        paths["commands"] = sequence_commands(data, metrics, out / "commands.png")
    else:
        paths["waypoint_times"] = waypoint_times(data, metrics, out / "waypoint_times.png",
                                                 other, compare)
    paths["attitude"] = attitude(data, metrics, out / "attitude.png", other, al)
    if data.motors is not None:
        paths["motors"] = motors(data, metrics, out / "motors.png")
    if data.truth is not None:
        paths["controller"] = controller_stages(data, metrics, out / "controller.png")
    return {k: str(v) for k, v in paths.items()}
