#!/usr/bin/env python3
"""Plots of one `softshape experiment` output folder (summary.json, logs/*.csv, backbone.csv),
in the spirit of the thesis's Figs. 7-17:

  responses.png   step responses per controller (q and reference over time)
  metrics.png     bars of steady-state error, settling time, overshoot, peak time per controller
  sweep.png       VP/VI/MG/Vp: metrics against the swept quantity, one line per controller
  saturation.png  Vp: the polynomial saturation s_p(y) = y / (1 + |y|^p)^(1/p) for each p (+ tanh)
  backbone.png    3-D view of the backbone at the snapshot times, one panel per case (every case;
                  backbone_2.png, ... beyond nine), equal axis scales, failed cases marked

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
except ImportError:  # pragma: no cover
    print("plot_experiment.py: matplotlib is not installed; plots skipped", file=sys.stderr)
    sys.exit(3)

METRICS = [("steady_state_error", "Steady-state error (%)"),
           ("settling_time", "Settling time (s)"),
           ("overshoot", "Overshoot (%)"),
           ("peak_time", "Peak time (s)")]


def save_figure(fig, path, dpi):
    """Writes the figure atomically: to a temporary file in the same folder, then renamed over
    `path`, so a plot is either the old one or the new one, never a half-written PNG."""
    tmp = path + ".tmp.png"
    try:
        fig.savefig(tmp, dpi=dpi)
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


def moving_coordinates(summary):
    """Coordinates whose target changes somewhere (the ones worth plotting), bending only."""
    coords = summary["coordinates"]
    moving = set()
    for case in summary["cases"]:
        for sp in case.get("setpoints", []):
            for k, v in enumerate(sp["target"]):
                if abs(v) > 1e-6 and not coords[k].endswith(".dL"):
                    moving.add(k)
    return sorted(moving) or [0]


def plot_responses(folder, summary, plots):
    # Failed (diverged) runs are left out: their growth would hide the others (see table Status).
    cases = [c for c in summary["cases"] if c.get("log") and c["status"] == "ok"]
    if not cases:
        return
    coords = summary["coordinates"]
    moving = moving_coordinates(summary)
    sweep = summary["sweep"] != "none"
    groups = {}
    for c in cases:
        groups.setdefault(c["controller"], []).append(c)
    if sweep:
        # One panel per controller, the main coordinate (largest step), one line per level.
        main = moving[-1]
        fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.4), squeeze=False)
        for ax, (name, members) in zip(axes[0], groups.items()):
            for c in members:
                _, log = read_log(os.path.join(folder, c["log"]))
                ax.plot(log["t"], log[column("q", coords[main])], label=c["variation"], lw=1.0)
            _, log = read_log(os.path.join(folder, members[0]["log"]))
            ax.plot(log["t"], log[column("ref", coords[main])], "k--", lw=0.8, label="reference")
            ax.set_title(name)
            ax.set_xlabel("t (s)")
            ax.set_ylabel(coords[main] + " (rad)")
            ax.grid(alpha=0.3)
        axes[0][-1].legend(fontsize=6, loc="best")
    else:
        fig, axes = plt.subplots(len(moving), 1, figsize=(7.5, 2.6 * len(moving)), squeeze=False)
        for row, k in enumerate(moving):
            ax = axes[row][0]
            for c in cases:
                _, log = read_log(os.path.join(folder, c["log"]))
                ax.plot(log["t"], log[column("q", coords[k])], label=c["controller"], lw=1.0)
            _, log = read_log(os.path.join(folder, cases[0]["log"]))
            ax.plot(log["t"], log[column("ref", coords[k])], "k--", lw=0.8, label="reference")
            ax.set_ylabel(coords[k] + " (rad)")
            ax.grid(alpha=0.3)
        axes[-1][0].set_xlabel("t (s)")
        axes[0][0].legend(fontsize=7, ncol=3)
    fig.suptitle(f"{summary['experiment']} on {summary['robot']}: responses")
    fig.tight_layout()
    save_figure(fig, os.path.join(plots, "responses.png"), 120)
    plt.close(fig)


def value(m, key):
    v = m.get(key)
    return float("nan") if v is None else v


def plot_metrics(summary, plots):
    cases = [c for c in summary["cases"] if c["status"] == "ok" and c["steps"]]
    if summary["sweep"] != "none" or not cases:
        return
    segments = summary["segments"]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    labels = []
    for c in cases:
        for k, _ in enumerate(c["steps"]):
            labels.append(c["controller"] + (f" #{k + 1}" if len(c["steps"]) > 1 else ""))
    width = 0.8 / len(segments)
    for ax, (key, title) in zip(axes.flat, METRICS):
        for s, seg in enumerate(segments):
            ys = [value(step["segments"][s], key) for c in cases for step in c["steps"]]
            xs = [i + (s - (len(segments) - 1) / 2) * width for i in range(len(ys))]
            ax.bar(xs, ys, width=width, label=seg)
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=45, ha="right", fontsize=7)
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].legend()
    fig.suptitle(f"{summary['experiment']} on {summary['robot']}: metrics")
    fig.tight_layout()
    save_figure(fig, os.path.join(plots, "metrics.png"), 120)
    plt.close(fig)


def plot_sweep(summary, plots):
    if summary["sweep"] == "none":
        return
    segments = summary["segments"]
    groups = {}
    for c in summary["cases"]:
        groups.setdefault(c["controller"], []).append(c)
    fig, axes = plt.subplots(len(segments), 2, figsize=(10, 3.3 * len(segments)), squeeze=False)
    goal = summary["sweep"] == "goal"
    for s, seg in enumerate(segments):
        for col, (key, title) in enumerate(METRICS[:2]):
            ax = axes[s][col]
            for name, members in groups.items():
                xs, ys = [], []
                for c in members:
                    x = c["variation_value"] * (100.0 if summary["sweep"] in ("kp", "ki") else 1.0)
                    y = value(c["steps"][0]["segments"][s], key) if c["status"] == "ok" else math.nan
                    xs.append(x)
                    ys.append(y)
                ax.plot(xs, ys, "o-", label=name, ms=3)
            if goal:
                first = groups[next(iter(groups))]
                ax.set_xticks([c["variation_value"] for c in first])
                ax.set_xticklabels([c["variation"] for c in first], rotation=30, fontsize=7)
            xlabel = {"kp": "ΔK_P (%)", "ki": "ΔK_I (%)", "goal": "goal", "p": "p"}[summary["sweep"]]
            ax.set_xlabel(xlabel)
            ax.set_title(f"{title}, {seg}")
            if key == "steady_state_error":
                ax.axhspan(-10, 10, color="g", alpha=0.06)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{summary['experiment']} on {summary['robot']}: sweep over {summary['sweep']}")
    fig.tight_layout()
    save_figure(fig, os.path.join(plots, "sweep.png"), 120)
    plt.close(fig)


def plot_saturation(summary, plots):
    ps = sorted({c["p"] for c in summary["cases"] if c["law"] == "psatid-poly"})
    if summary["sweep"] != "p" and len(ps) < 1:
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    ys = [-3 + 6 * i / 600 for i in range(601)]
    for p in ps:
        ax.plot(ys, [y / (1 + abs(y) ** p) ** (1 / p) for y in ys], label=f"s_p, p={p}")
    ax.plot(ys, [math.tanh(y) for y in ys], "k--", label="s_t = tanh")
    ax.set_xlabel("y")
    ax.set_ylabel("s(y)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Saturation functions")
    fig.tight_layout()
    save_figure(fig, os.path.join(plots, "saturation.png"), 120)
    plt.close(fig)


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
            for (c, t), pts in sorted(data.items()):
                if c != cid:
                    continue
                ax.plot([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts],
                        label=f"t = {t:g} s")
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
    plot_metrics(summary, plots)
    plot_sweep(summary, plots)
    plot_saturation(summary, plots)
    plot_backbone(folder, summary, plots)
    return 0


if __name__ == "__main__":
    sys.exit(main())
