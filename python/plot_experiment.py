#!/usr/bin/env python3
"""Plots of one `softshape experiment` output folder (summary.json, logs/*.csv, backbone.csv),
in the spirit of the thesis's Figs. 7-17:

  responses.png   q and reference over time, a panel per moving coordinate (and, for a sweep, per
                  controller), one line per case
  metrics.png     bars of steady-state error, settling time, overshoot, peak time per case
  sweep.png       VP/VI/Vp: metrics against the swept quantity, one line per controller; MG: the
                  goals as categories (markers, goal labels on the axis)
  saturation.png  the polynomial saturation s_p(y) = y / (1 + |y|^p)^(1/p) for each p (+ tanh)
  backbone.png    3-D view of the backbone at the snapshot times, one panel per case (every case;
                  backbone_2.png, ... beyond nine), equal axis scales, failed cases marked

Every case is in every figure: a failed or diverged case is drawn up to where its log ends and
named in the legend with its status ("PD (diverged at 0.75 s)"). Every numeric axis names its unit
((rad), (m), (s), (%), (-) for dimensionless). Lines of one panel differ in dash pattern, marker or
width, not only in colour, and two lines that coincide are said to in the legend
("coincides with ...").

Each figure has a builder that returns it (responses_figure, metrics_figure, sweep_figure,
saturation_figure, backbone_figures), so tests can inspect the matplotlib objects.

Usage: plot_experiment.py <experiment output folder>. Exit status 3 when matplotlib is missing.
"""
import csv
import json
import math
import os
import re
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
except ImportError:  # pragma: no cover
    print("plot_experiment.py: matplotlib is not installed; plots skipped", file=sys.stderr)
    sys.exit(3)

METRICS = [("steady_state_error", "Steady-state error", "%"),
           ("settling_time", "Settling time", "s"),
           ("overshoot", "Overshoot", "%"),
           ("peak_time", "Peak time", "s")]

# Line styles of one panel: (dash pattern, marker, width), all different, so lines that lie on
# top of each other stay distinguishable; colours come from matplotlib's cycle on top.
_DASHES = ["-", (0, (5, 2)), (0, (1, 1.5)), (0, (6, 2, 1, 2)), (0, (2, 2)), (0, (8, 2, 1, 2, 1, 2))]
_MARKERS = [None, "o", "s", "^", "v", "D", "x", "+"]
_GOAL_MARKERS = ["o", "s", "^", "v", "D", "P", "*", "h"]
REFERENCE_STYLE = {"color": "black", "linestyle": (0, (3, 3)), "linewidth": 0.9}
FAILED_COLOUR = "#c0392b"


def line_style(i):
    """The i-th style of a panel: unique (dash, marker, width) for i < 96."""
    dash = _DASHES[i % len(_DASHES)]
    marker = _MARKERS[(i // len(_DASHES)) % len(_MARKERS)]
    width = 1.1 + 0.5 * ((i // (len(_DASHES) * len(_MARKERS))) % 2)
    return {"linestyle": dash, "marker": marker, "linewidth": width, "color": f"C{i % 10}"}


def save_figure(fig, path, dpi):
    """Writes the figure atomically: to a temporary file in the same folder, then renamed over
    `path`, so a plot is either the old one or the new one, never a half-written PNG."""
    tmp = path + ".tmp.png"
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def read_log(path):
    """A softshape run log (docs/log-format.md): plain CSV, metadata in the <log>.json sidecar."""
    meta = {}
    if os.path.exists(path + ".json"):
        with open(path + ".json") as f:
            meta = json.load(f)
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols = {name: [] for name in header}
        for row in reader:
            for name, value in zip(header, row):
                cols[name].append(float(value))
    return meta, cols


def column(prefix, coordinate):
    """Log column of a coordinate, e.g. column("q", "S1.dx") = "q_S1_dx"."""
    return prefix + "_" + re.sub(r"[^A-Za-z0-9_]", "_", coordinate)


def unit_of(coordinate):
    """rad for the bending angles, m for an elongation."""
    return "m" if coordinate.endswith(".dL") else "rad"


def moving_coordinates(summary):
    """Every coordinate whose target is not zero somewhere or changes between set-points."""
    coords = summary["coordinates"]
    moving = set()
    for case in summary["cases"]:
        sps = case.get("setpoints", [])
        for sp in sps:
            for k, v in enumerate(sp["target"]):
                if abs(v) > 1e-9 or abs(v - sps[0]["target"][k]) > 1e-9:
                    moving.add(k)
    return sorted(moving) or [0]


def case_name(case):
    return case["controller"] + (" " + case["variation"] if case.get("variation") else "")


class Logs:
    """The logs of a folder, read once; `end(case)` is the time its log ends [s]."""

    def __init__(self, folder):
        self.folder = folder
        self._cache = {}

    def get(self, case):
        name = case.get("log")
        if not name:
            return None
        if name not in self._cache:
            path = os.path.join(self.folder, name)
            self._cache[name] = read_log(path)[1] if os.path.exists(path) else None
        return self._cache[name]

    def end(self, case):
        log = self.get(case)
        if not log or not log["t"]:
            return None
        finite = [t for t in log["t"] if math.isfinite(t)]
        return finite[-1] if finite else None


def status_note(case, logs):
    """"" for a case that completed, else "diverged at 0.75 s" (the end of its log) or
    "setup error, no log"."""
    if case["status"] == "ok":
        return ""
    end = logs.end(case) if logs is not None else None
    return f"{case['status']} at {end:.2f} s" if end is not None else f"{case['status']}, no log"


def label_of(case, logs):
    note = status_note(case, logs)
    return case_name(case) + (f" ({note})" if note else "")


def finite_range(values):
    v = [x for x in values if x is not None and math.isfinite(x)]
    return (min(v), max(v)) if v else None


def _interp(t, y, ts):
    """y(t) linearly interpolated at ts (t increasing); None outside."""
    out = []
    j = 0
    for s in ts:
        while j + 1 < len(t) and t[j + 1] < s:
            j += 1
        if j + 1 >= len(t) or s < t[0]:
            out.append(None)
            continue
        a, b = t[j], t[j + 1]
        w = 0.0 if b == a else (s - a) / (b - a)
        out.append(y[j] + w * (y[j + 1] - y[j]))
    return out


def coincidence(x1, y1, x2, y2, tolerance):
    """Largest |y1 - y2| over the common x (after interpolation) when it is within tolerance and
    they share at least two points, else None."""
    ys = _interp(list(x2), list(y2), list(x1))
    diffs = [abs(a - b) for a, b in zip(y1, ys)
             if b is not None and math.isfinite(a) and math.isfinite(b)]
    if len(diffs) < 2:
        return None
    worst = max(diffs)
    return worst if worst <= tolerance else None


def note_coincident_lines(ax, unit, fraction=0.01, categorical=False):
    """Appends "(coincides with <other>: max |Δ| <d> <unit>)" to the label of every labelled data
    line of `ax` that lies within `fraction` of the panel's height of an earlier one (categorical:
    compared category by category, x rounded to the category's index)."""
    lines = [ln for ln in ax.get_lines()
             if not ln.get_label().startswith("_") and ln.get_transform() is ax.transData]
    lo, hi = ax.get_ylim()
    tolerance = fraction * (hi - lo)
    for i, a in enumerate(lines):
        for b in lines[:i]:
            if b.get_label().startswith("reference") or a.get_label().startswith("reference"):
                continue
            xa, ya = a.get_data()
            xb, yb = b.get_data()
            if categorical:
                xa = [round(float(x)) for x in xa]
                xb = [round(float(x)) for x in xb]
                common = {x: y for x, y in zip(xb, yb)}
                diffs = [abs(float(y) - float(common[x])) for x, y in zip(xa, ya) if x in common]
                diffs = [d for d in diffs if math.isfinite(d)]
                if len(diffs) >= 2 and max(diffs) <= tolerance:
                    base = b.get_label().split(" (coincides")[0]
                    a.set_label(f"{a.get_label()} (coincides with {base}: max |Δ| {max(diffs):.2g} {unit})")
                    break
                continue
            d = coincidence(list(map(float, xa)), list(map(float, ya)),
                            list(map(float, xb)), list(map(float, yb)), tolerance)
            if d is not None:
                base = b.get_label().split(" (coincides")[0]
                a.set_label(f"{a.get_label()} (coincides with {base}: max |Δ| {d:.2g} {unit})")
                break


def _clip_limits(ax, ok_values, failed_present):
    """y limits from the completed cases (a diverged line leaves the panel, it does not squash the
    others to a flat line)."""
    r = finite_range(ok_values)
    if r is None or not failed_present:
        return
    lo, hi = r
    pad = 0.15 * (hi - lo) if hi > lo else max(abs(hi), 1e-3) * 0.5
    ax.set_ylim(lo - pad, hi + pad)


def _draw_case(ax, log, coordinate, label, style, failed):
    t = log["t"]
    y = log[column("q", coordinate)]
    ax.plot(t, y, label=label, markevery=max(1, len(t) // 12), markersize=3.5, **style)
    if failed:
        # where the log ends, on the panel's edge when the value has left it
        ends = [(a, b) for a, b in zip(t, y) if math.isfinite(a) and math.isfinite(b)]
        if ends:
            ax.plot([ends[-1][0]], [ends[-1][1]], marker="X", color=FAILED_COLOUR, markersize=7,
                    linestyle="None", label="_log end", clip_on=False)


def _draw_reference(ax, logs, members, coordinate):
    refs = []
    for c in members:
        log = logs.get(c)
        if log and column("ref", coordinate) in log:
            refs.append((log["t"], log[column("ref", coordinate)]))
    if not refs:
        return []
    same = all(a == b for r in refs for a, b in zip(r[1], refs[0][1]))  # on the common times
    if same:
        t, y = max(refs, key=lambda r: len(r[0]))
        ax.plot(t, y, label="reference", **REFERENCE_STYLE)
        return list(y)
    for k, (t, y) in enumerate(refs):
        ax.plot(t, y, label="reference (each case's)" if k == 0 else "_reference",
                **REFERENCE_STYLE)
    return [v for _, y in refs for v in y]


def _finish_legend(ax, fontsize=6, **kwargs):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, fontsize=fontsize, **kwargs)


def responses_figure(folder, summary):
    """q and the reference over time: a panel per moving coordinate (rows) and, for a sweep, per
    controller (columns); one line per case, failed cases included."""
    cases = summary["cases"]
    if not cases:
        return None
    logs = Logs(folder)
    coords = summary["coordinates"]
    moving = moving_coordinates(summary)
    sweep = summary["sweep"] != "none"
    groups = {}
    for c in cases:
        groups.setdefault(c["controller"] if sweep else "", []).append(c)
    ncols = len(groups)
    fig, axes = plt.subplots(len(moving), ncols,
                             figsize=(max(9.0, 5.2 * ncols), max(3.8, 2.9 * len(moving))),
                             squeeze=False, layout="constrained")
    for col, (name, members) in enumerate(groups.items()):
        for row, k in enumerate(moving):
            ax = axes[row][col]
            ok_values = []
            failed_present = False
            for i, c in enumerate(members):
                label = label_of(c, logs) if not sweep else (
                    (c["variation"] or c["controller"]) +
                    (f" ({status_note(c, logs)})" if c["status"] != "ok" else ""))
                log = logs.get(c)
                failed = c["status"] != "ok"
                failed_present = failed_present or failed
                if log is None:
                    # no log to draw: the case is still named, with its status
                    ax.plot([], [], label=label, **line_style(i))
                    continue
                _draw_case(ax, log, coords[k], label, line_style(i), failed)
                if not failed:
                    ok_values += log[column("q", coords[k])]
            ok_values += _draw_reference(ax, logs, members, coords[k])
            _clip_limits(ax, ok_values, failed_present)
            lo, hi = ax.get_ylim()
            for ln in ax.get_lines():  # a log's end outside the panel: marked on its edge
                if ln.get_label() == "_log end":
                    ln.set_ydata([min(max(float(ln.get_ydata()[0]), lo), hi)])
            note_coincident_lines(ax, unit_of(coords[k]))
            ax.set_ylabel(f"{coords[k]} ({unit_of(coords[k])})")
            ax.set_xlabel("t (s)")
            if sweep and row == 0:
                ax.set_title(name)
            ax.grid(alpha=0.3)
            if len(members) > 6:  # many lines: the legend beside the panel
                _finish_legend(ax, fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
            else:
                _finish_legend(ax, fontsize=6)
    fig.suptitle(f"{summary['experiment']} on {summary['robot']}: responses")
    return fig


def value(m, key):
    v = m.get(key)
    return float("nan") if v is None else v


def metrics_figure(folder, summary):
    """Bars of the four metrics per case (and step), a bar per segment; a failed case keeps its
    place on the axis, without bars, and is named in the legend with its status."""
    cases = summary["cases"]
    if summary["sweep"] != "none" or not cases:
        return None
    logs = Logs(folder)
    segments = summary["segments"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    slots = []  # (label, case, step or None)
    for c in cases:
        steps = c["steps"] if c["status"] == "ok" else []
        if steps:
            for k, step in enumerate(steps):
                slots.append((case_name(c) + (f" #{k + 1}" if len(steps) > 1 else ""), c, step))
        else:
            slots.append((case_name(c) + " ✗", c, None))
    width = 0.8 / len(segments)
    for ax, (key, title, unit) in zip(axes.flat, METRICS):
        for s, seg in enumerate(segments):
            xs = [i + (s - (len(segments) - 1) / 2) * width for i in range(len(slots))]
            ys = [value(step["segments"][s], key) if step is not None else math.nan
                  for _, _, step in slots]
            ax.bar(xs, ys, width=width, label=seg, color=f"C{s}",
                   hatch=None if s == 0 else "//", edgecolor="white")
        for i, (_, c, step) in enumerate(slots):
            if step is None:
                ax.text(i, 0.02, status_note(c, logs), rotation=90, ha="center", va="bottom",
                        fontsize=7, color=FAILED_COLOUR, transform=ax.get_xaxis_transform())
            elif all(step["segments"][s].get(key) is None for s in range(len(segments))):
                # a completed case without this metric (settling and peak time when not settled)
                ax.text(i, 0.02, "not settled", rotation=90, ha="center", va="bottom",
                        fontsize=7, color="0.35", transform=ax.get_xaxis_transform())
        ax.set_xticks(range(len(slots)))
        ax.set_xticklabels([label for label, _, _ in slots], rotation=45, ha="right", fontsize=7)
        for tick, (_, c, _) in zip(ax.get_xticklabels(), slots):
            if c["status"] != "ok":
                tick.set_color(FAILED_COLOUR)
        ax.set_ylabel(f"{title} ({unit})")
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        for c in cases:
            if c["status"] != "ok":
                handles.append(Patch(facecolor="none", edgecolor=FAILED_COLOUR))
                labels.append(f"{label_of(c, logs)}: no metrics")
        ax.legend(handles, labels, fontsize=6)
    fig.suptitle(f"{summary['experiment']} on {summary['robot']}: metrics")
    fig.tight_layout()
    return fig


SWEEP_AXES = {"kp": ("ΔK_P", "%", 100.0), "ki": ("ΔK_I", "%", 100.0), "p": ("p", "-", 1.0)}


def sweep_figure(folder, summary):
    """Metrics against the swept quantity, one line per controller; the MG goals are categories
    (markers side by side, goal labels on the axis). Failed levels are marked with an X at the
    bottom of the panel and named in the legend."""
    if summary["sweep"] == "none":
        return None
    logs = Logs(folder)
    segments = summary["segments"]
    groups = {}
    for c in summary["cases"]:
        groups.setdefault(c["controller"], []).append(c)
    goal = summary["sweep"] == "goal"
    fig, axes = plt.subplots(len(segments), 2, figsize=(13, 3.8 * len(segments)), squeeze=False,
                             layout="constrained")
    goals = []
    for c in summary["cases"]:
        if c["variation"] not in goals:
            goals.append(c["variation"])
    for s, seg in enumerate(segments):
        for col, (key, title, unit) in enumerate(METRICS[:2]):
            ax = axes[s][col]
            for g, (name, members) in enumerate(groups.items()):
                style = line_style(g)
                xs, ys, failed = [], [], []
                for c in members:
                    if goal:
                        x = goals.index(c["variation"]) + (g - (len(groups) - 1) / 2) * 0.8 / len(groups)
                    else:
                        x = c["variation_value"] * SWEEP_AXES.get(summary["sweep"], ("", "", 1.0))[2]
                    if c["status"] == "ok" and c["steps"]:
                        xs.append(x)
                        ys.append(value(c["steps"][0]["segments"][s], key))
                    else:
                        failed.append((x, c))
                if goal:  # categories: markers only, each controller its own
                    style = dict(style, linestyle="None", marker=_GOAL_MARKERS[g % len(_GOAL_MARKERS)])
                else:
                    style = dict(style, marker=style["marker"] or _GOAL_MARKERS[g % len(_GOAL_MARKERS)])
                ax.plot(xs, ys, label=name, markersize=4.5, **style)
                unsettled = [x for x, y in zip(xs, ys) if not math.isfinite(y)]
                if unsettled:  # no value (not settled): an open marker on the top edge
                    ax.plot(unsettled, [1.0] * len(unsettled), marker=style["marker"],
                            markerfacecolor="none", color=style["color"], linestyle="None",
                            markersize=5, transform=ax.get_xaxis_transform(), clip_on=False,
                            label=f"{name}: not settled (top edge)")
                if failed:
                    # a legend entry per failed level; many levels of one controller share one
                    if len(failed) <= 3:
                        labels = [label_of(c, logs) for _, c in failed]
                    else:
                        ends = [logs.end(c) for _, c in failed if logs.end(c) is not None]
                        statuses = sorted({c["status"] for _, c in failed})
                        when = f" at {min(ends):.2f}–{max(ends):.2f} s" if ends else ""
                        labels = [f"{name} ({len(failed)} levels {'/'.join(statuses)}{when}: "
                                  + ", ".join(c["variation"] for _, c in failed) + ")"]
                        labels += ["_" + label_of(c, logs) for _, c in failed[1:]]
                    for (x, c), label in zip(failed, labels):
                        ax.plot([x], [0.0], marker="X", color=FAILED_COLOUR, markersize=7,
                                linestyle="None", label=label,
                                transform=ax.get_xaxis_transform(), clip_on=False)
            if goal:
                ax.set_xticks(range(len(goals)))
                ax.set_xticklabels(goals, rotation=30, fontsize=7)
                passive = summary.get("target_coordinates") == "passive"
                ax.set_xlabel("goal q̄_u (rad)" if passive else "goal q̄_a (rad, rad, m)")
            else:
                quantity, xunit, _ = SWEEP_AXES.get(summary["sweep"], (summary["sweep"], "-", 1.0))
                ax.set_xlabel(f"{quantity} ({xunit})")
            ax.set_ylabel(f"{title} ({unit})")
            ax.set_title(f"{title}, {seg}")
            if key == "steady_state_error":
                ax.axhspan(-10, 10, color="g", alpha=0.06)
            ax.grid(alpha=0.3)
            note_coincident_lines(ax, unit, categorical=goal)
            if len(ax.get_legend_handles_labels()[1]) > 8:  # crowded: the legend beside the panel
                _finish_legend(ax, fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
            else:
                _finish_legend(ax, fontsize=6)
    fig.suptitle(f"{summary['experiment']} on {summary['robot']}: sweep over {summary['sweep']}")
    return fig


def saturation_figure(folder, summary):
    """s_p(y) for each p of the polynomial-saturation cases, and tanh; a p whose case failed says
    so in the legend."""
    poly = [c for c in summary["cases"] if c["law"] == "psatid-poly"]
    ps = sorted({c["p"] for c in poly})
    if summary["sweep"] != "p" and not ps:
        return None
    logs = Logs(folder)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    ys = [-3 + 6 * i / 600 for i in range(601)]
    for i, p in enumerate(ps):
        failed = [label_of(c, logs) for c in poly if c["p"] == p and c["status"] != "ok"]
        label = f"s_p, p={p}" + (f" (case {', '.join(failed)})" if failed else "")
        ax.plot(ys, [y / (1 + abs(y) ** p) ** (1 / p) for y in ys], label=label, markevery=50,
                markersize=3.5, **line_style(i))
    ax.plot(ys, [math.tanh(y) for y in ys], label="s_t = tanh", markevery=50, markersize=3.5,
            **dict(line_style(len(ps)), color="black"))
    ax.set_xlabel("y (-)")
    ax.set_ylabel("s(y) (-)")
    ax.grid(alpha=0.3)
    note_coincident_lines(ax, "")
    ax.legend(fontsize=7)
    ax.set_title("Saturation functions")
    fig.tight_layout()
    return fig


def _save(fig, plots, name, dpi=120):
    if fig is not None:
        save_figure(fig, os.path.join(plots, name), dpi)
        plt.close(fig)


def plot_responses(folder, summary, plots):
    _save(responses_figure(folder, summary), plots, "responses.png")


def plot_metrics(folder, summary, plots):
    _save(metrics_figure(folder, summary), plots, "metrics.png")


def plot_sweep(folder, summary, plots):
    _save(sweep_figure(folder, summary), plots, "sweep.png")


def plot_saturation(folder, summary, plots):
    _save(saturation_figure(folder, summary), plots, "saturation.png")


BACKBONE_PANELS_PER_PAGE = 9


def backbone_figures(folder, summary):
    """The backbone views of an experiment: one 3-D panel per case, every case (pages of
    BACKBONE_PANELS_PER_PAGE panels), the same scale on the three axes and the same limits in
    every panel, failed or diverged cases marked in the title. Returns [(figure, case ids)]."""
    path = os.path.join(folder, "backbone.csv")
    if not os.path.exists(path):
        return []
    data = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (int(row["case"]), float(row["time"]))
            data.setdefault(key, []).append((float(row["x"]), float(row["y"]), float(row["z"])))
    if not data:
        return []
    cases = {c["index"]: c for c in summary["cases"]}
    names = {i: c["controller"] + (" " + c["variation"] if c["variation"] else "")
             for i, c in cases.items()}
    # One cube for every panel: equal scales on x, y and z, so a bend looks as large as it is.
    xs = [p[0] for pts in data.values() for p in pts]
    ys = [p[1] for pts in data.values() for p in pts]
    zs = [p[2] for pts in data.values() for p in pts]
    centre = [(min(v) + max(v)) / 2 for v in (xs, ys, zs)]
    half = max(max(v) - min(v) for v in (xs, ys, zs)) / 2 * 1.05 or 0.05
    case_ids = sorted({k[0] for k in data})
    figures = []
    for page in range(0, len(case_ids), BACKBONE_PANELS_PER_PAGE):
        ids = case_ids[page:page + BACKBONE_PANELS_PER_PAGE]
        ncols = min(3, len(ids))
        nrows = math.ceil(len(ids) / ncols)
        fig = plt.figure(figsize=(4.4 * ncols, 4.4 * nrows))
        for i, cid in enumerate(ids):
            ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
            snapshots = [(t, pts) for (c, t), pts in sorted(data.items()) if c == cid]
            for k, (t, pts) in enumerate(snapshots):
                ax.plot([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts],
                        label=f"t = {t:g} s", markevery=max(1, len(pts) // 5), markersize=3,
                        **line_style(k))
            ax.set_xlim(centre[0] - half, centre[0] + half)
            ax.set_ylim(centre[1] - half, centre[1] + half)
            ax.set_zlim(centre[2] - half, centre[2] + half)
            ax.set_box_aspect((1, 1, 1))
            status = cases.get(cid, {}).get("status", "ok")
            title = names.get(cid, str(cid))
            if status != "ok":
                title += f" ({status})"
            ax.set_title(title, fontsize=8, color="black" if status == "ok" else "red")
            ax.set_xlabel("x (m)", fontsize=7)
            ax.set_ylabel("y (m)", fontsize=7)
            ax.set_zlabel("z (m)", fontsize=7, labelpad=6)
            ax.tick_params(labelsize=6)
            ax.legend(fontsize=6)
        pages = math.ceil(len(case_ids) / BACKBONE_PANELS_PER_PAGE)
        suffix = f" ({page // BACKBONE_PANELS_PER_PAGE + 1}/{pages})" if pages > 1 else ""
        fig.suptitle(f"{summary['experiment']} on {summary['robot']}: backbone, equal axis "
                     f"scales{suffix}")
        fig.subplots_adjust(left=0.02, right=0.95, bottom=0.04, top=0.9, wspace=0.15, hspace=0.2)
        figures.append((fig, ids))
    return figures


def plot_backbone(folder, summary, plots):
    for k, (fig, _) in enumerate(backbone_figures(folder, summary)):
        name = "backbone.png" if k == 0 else f"backbone_{k + 1}.png"
        save_figure(fig, os.path.join(plots, name), 110)
        plt.close(fig)


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder = sys.argv[1]
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    plots = os.path.join(folder, "plots")
    os.makedirs(plots, exist_ok=True)
    plot_responses(folder, summary, plots)
    plot_metrics(folder, summary, plots)
    plot_sweep(folder, summary, plots)
    plot_saturation(folder, summary, plots)
    plot_backbone(folder, summary, plots)
    return 0


if __name__ == "__main__":
    sys.exit(main())
