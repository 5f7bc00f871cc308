#!/usr/bin/env python3
"""Plots of one campaign folder of `softshape experiment` (a spec with `campaign:`; cases.csv,
factors.csv, robustness.json), drawn into <folder>/plots/:

  campaign_pass.png      pass fraction per controller (the spec's criteria), failed runs marked
  campaign_factors.png   worst-segment |steady-state error| against each factor, one colour per
                         controller; cases that fail the criteria hollow
  campaign_dist.png      distributions (empirical CDFs) of |e_ss| and settling time per controller
  campaign_map.png       success-region map: the first two factors, one panel per controller,
                         passing cases filled, failing ones crossed

Usage: plot_campaign.py <campaign folder>. Exit status 3 when matplotlib is missing, 2 when the
folder is not a campaign folder.
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    print("plot_campaign.py: matplotlib is not installed; plots skipped", file=sys.stderr)
    sys.exit(3)

FIXED = {"index", "controller", "law", "scenario", "seed", "status", "pass"}


def save_figure(fig, path, dpi=110):
    """Writes the figure atomically (temporary file in the same folder, then renamed)."""
    tmp = path + ".tmp.png"
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
        plt.close(fig)


def number(text):
    if text in ("", None):
        return math.nan
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_cases(folder):
    with open(os.path.join(folder, "cases.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return [], [], []
    columns = list(rows[0].keys())
    # Factor columns sit between "scenario" and "seed"; metric columns after "pass".
    factors = columns[columns.index("scenario") + 1:columns.index("seed")]
    segments = sorted({c.split(".")[0] for c in columns[columns.index("pass") + 1:]})
    return rows, factors, segments


def worst(row, segments, metric):
    values = [number(row.get(f"{s}.{metric}")) for s in segments]
    values = [v for v in values if not math.isnan(v)]
    return max(values) if values else math.inf


def controllers_of(rows):
    seen = []
    for r in rows:
        if r["controller"] not in seen:
            seen.append(r["controller"])
    return seen


def plot_pass(folder, out):
    with open(os.path.join(folder, "robustness.json")) as f:
        summary = json.load(f)
    ctrls = summary["controllers"]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    names = [c["controller"] for c in ctrls]
    ax.bar(names, [100 * c["pass_fraction"] for c in ctrls], color="tab:green")
    for i, c in enumerate(ctrls):
        ax.text(i, 100 * c["pass_fraction"] + 1, f"{c['passed']}/{c['cases']}", ha="center",
                fontsize=8)
        if c["failed_runs"]:
            ax.text(i, 3, f"{c['failed_runs']} failed", ha="center", color="tab:red", fontsize=7)
    k = summary["criteria"]
    ts = "any" if k["settling_time"] is None else f"{k['settling_time']:g} s"
    ax.set_title(f"Pass fraction: |e_ss| <= {k['steady_state_error']:g} %, overshoot <= "
                 f"{k['overshoot']:g} %, settled ({ts})", fontsize=9)
    ax.set_ylabel("cases passing (%)")
    ax.set_ylim(0, 110)
    ax.tick_params(axis="x", labelsize=8)
    fig.tight_layout()
    save_figure(fig, os.path.join(out, "campaign_pass.png"))


def plot_factors(rows, factors, segments, out):
    ctrls = controllers_of(rows)
    n = len(factors)
    cols = min(3, n)
    lines = math.ceil(n / cols)
    fig, axes = plt.subplots(lines, cols, figsize=(4.2 * cols, 3.2 * lines), squeeze=False)
    for k, factor in enumerate(factors):
        ax = axes[k // cols][k % cols]
        for ci, c in enumerate(ctrls):
            mine = [r for r in rows if r["controller"] == c]
            x = [number(r[factor]) for r in mine]
            y = [worst(r, segments, "abs_steady_state_error") for r in mine]
            ok = [r["pass"] == "1" for r in mine]
            color = f"C{ci}"
            ax.scatter([a for a, p in zip(x, ok) if p], [b for b, p in zip(y, ok) if p], s=10,
                       color=color, label=c)
            ax.scatter([a for a, p in zip(x, ok) if not p], [b for b, p in zip(y, ok) if not p],
                       s=10, facecolors="none", edgecolors=color)
        ax.set_xlabel(factor, fontsize=8)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
        ax.set_ylabel("|e_ss| worst segment (%)", fontsize=8)
        ax.set_yscale("symlog", linthresh=0.1)
    for k in range(n, lines * cols):
        axes[k // cols][k % cols].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Steady-state error against each factor (hollow: fails the criteria)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, os.path.join(out, "campaign_factors.png"))


def plot_distributions(rows, segments, out):
    ctrls = controllers_of(rows)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for ci, c in enumerate(ctrls):
        mine = [r for r in rows if r["controller"] == c]
        for ax, metric in zip(axes, ("abs_steady_state_error", "settling_time")):
            values = sorted(worst(r, segments, metric) for r in mine)
            finite = [v for v in values if math.isfinite(v)]
            if not finite:
                continue
            y = [(i + 1) / len(values) for i in range(len(finite))]
            ax.step(finite, y, where="post", color=f"C{ci}", label=c)
    axes[0].set_xlabel("|e_ss| worst segment (%)")
    axes[0].set_xscale("symlog", linthresh=0.1)
    axes[1].set_xlabel("settling time (s); not settled: never reached")
    for ax in axes:
        ax.set_ylabel("fraction of cases")
        ax.set_ylim(0, 1.02)
    axes[0].legend(fontsize=7)
    fig.suptitle("Distributions over the campaign's cases", fontsize=10)
    fig.tight_layout()
    save_figure(fig, os.path.join(out, "campaign_dist.png"))


def plot_map(rows, factors, out):
    if len(factors) < 2:
        return
    fx, fy = factors[0], factors[1]
    ctrls = controllers_of(rows)
    cols = min(3, len(ctrls))
    lines = math.ceil(len(ctrls) / cols)
    fig, axes = plt.subplots(lines, cols, figsize=(4 * cols, 3.4 * lines), squeeze=False)
    for k, c in enumerate(ctrls):
        ax = axes[k // cols][k % cols]
        mine = [r for r in rows if r["controller"] == c]
        good = [r for r in mine if r["pass"] == "1"]
        bad = [r for r in mine if r["pass"] != "1"]
        ax.scatter([number(r[fx]) for r in good], [number(r[fy]) for r in good], s=14,
                   color="tab:green", label="passes")
        ax.scatter([number(r[fx]) for r in bad], [number(r[fy]) for r in bad], s=14,
                   marker="x", color="tab:red", label="fails")
        ax.set_title(f"{c}: {len(good)}/{len(mine)} pass", fontsize=9)
        ax.set_xlabel(fx, fontsize=8)
        ax.set_ylabel(fy, fontsize=8)
    for k in range(len(ctrls), lines * cols):
        axes[k // cols][k % cols].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, os.path.join(out, "campaign_map.png"))


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder = argv[1]
    if not os.path.exists(os.path.join(folder, "cases.csv")):
        print(f"plot_campaign.py: {folder}: no cases.csv (not a campaign folder)", file=sys.stderr)
        return 2
    rows, factors, segments = read_cases(folder)
    out = os.path.join(folder, "plots")
    os.makedirs(out, exist_ok=True)
    if not rows:
        return 0
    plot_pass(folder, out)
    if factors:
        plot_factors(rows, factors, segments, out)
        plot_map(rows, factors, out)
    plot_distributions(rows, segments, out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
