"""Figures that tell the truth: the backbone views of python/plot_experiment.py drawn where the
model puts the robot, at equal axis scales, every case drawn (in pages), failed cases marked."""
import csv
import importlib.util
import json
import math
import os
import re
import subprocess

import numpy as np
import pytest

import softshape

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "python", "plot_experiment.py")


def load_script():
    spec = importlib.util.spec_from_file_location("plot_experiment", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(experiment, robot, name, folder_name=None):
    out = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", "."), name)
    done = subprocess.run([os.environ["SOFTSHAPE_CLI"], "experiment", experiment, "--robot", robot,
                           "--no-plots", "--out", out, "--force"], capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr  # 1: some case failed (reported, not lost)
    folder = os.path.join(out, robot, folder_name or experiment.lower())
    with open(os.path.join(folder, "summary.json"), encoding="utf-8") as f:
        return folder, json.load(f)


def log_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_the_backbone_is_drawn_where_the_model_puts_it_at_equal_scales():
    plots = load_script()
    folder, summary = run("SI", "sv2", "plots_si_sv2")
    figures = plots.backbone_figures(folder, summary)
    assert len(figures) == 1
    fig, ids = figures[0]
    assert ids == [c["index"] for c in summary["cases"]]  # every case has its panel
    robot = softshape.Robot("sv2")
    logs = sorted(n for n in os.listdir(os.path.join(folder, "logs")) if n.endswith(".csv"))
    axes = fig.axes
    assert len(axes) == len(ids) == 6
    for ax, case, log_name in zip(axes, summary["cases"], logs):
        ranges = [b - a for a, b in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
        assert max(ranges) - min(ranges) < 1e-12 * max(ranges)  # equal scales
        rows = log_rows(os.path.join(folder, "logs", log_name))
        times = np.array([float(r["t"]) for r in rows])
        for line in ax.get_lines():
            t = float(line.get_label().split("=")[1].split()[0])
            x, y, z = line.get_data_3d()
            k = int(np.argmin(np.abs(times - t)))
            assert abs(times[k] - t) < 1e-9, (case["controller"], t)
            q = np.array([float(rows[k]["q_" + c.replace(".", "_")]) for c in robot.coordinates])
            tip, _ = robot.frame_pose(q, 1)
            assert np.allclose([x[-1], y[-1], z[-1]], tip, rtol=0, atol=1e-9), (case["controller"], t)
    matplotlib.pyplot.close("all")


def pages_spec():
    """Ten controllers with backbone snapshots, one of them M1's PD of Table IV, which diverges at
    100 Hz (tests/control/sampled_stability_test.cpp)."""
    lines = ["id: PAGES", "robot: sv1", "duration: 1.0", "snapshot_times: [0.0, 0.5, 1.0]",
             "reference: [{time: 0, target: [0.2, 0, 0]}]", "controllers:",
             '  - {label: "PD 32/3", law: pd, kp: 32, kd: 3}']
    lines += [f'  - {{label: "PD+ {kp}", law: pdplus, kp: {kp}, kd: 1}}' for kp in range(12, 21)]
    spec_path = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", "."), "plots_pages.yaml")
    with open(spec_path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return spec_path


def test_every_case_is_drawn_in_pages_and_failed_cases_are_marked():
    plots = load_script()
    folder, summary = run(pages_spec(), "sv1", "plots_pages", "pages")
    figures = plots.backbone_figures(folder, summary)
    n = len(summary["cases"])
    assert n > plots.BACKBONE_PANELS_PER_PAGE
    assert len(figures) == math.ceil(n / plots.BACKBONE_PANELS_PER_PAGE)
    drawn = [i for _, ids in figures for i in ids]
    assert drawn == [c["index"] for c in summary["cases"]]
    titles = [ax.get_title() for fig, _ in figures for ax in fig.axes]
    failed = [c for c in summary["cases"] if c["status"] != "ok"]
    assert [c["controller"] for c in failed] == ["PD 32/3"]
    for c in failed:
        assert f"({c['status']})" in titles[drawn.index(c["index"])]
    matplotlib.pyplot.close("all")


# ---- the other figures: every moving coordinate, every case, units, categories, styles ----------

UNIT = re.compile(r"\((rad|m|s|%|-|N·m|N)\)$")


def figures_of(plots, folder, summary):
    figs = [plots.responses_figure(folder, summary), plots.metrics_figure(folder, summary),
            plots.sweep_figure(folder, summary), plots.saturation_figure(folder, summary)]
    figs += [fig for fig, _ in plots.backbone_figures(folder, summary)]
    return [f for f in figs if f is not None]


def legend_texts(fig):
    texts = []
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is not None:
            texts += [t.get_text() for t in legend.get_texts()]
    return texts


def is_categorical(axis):
    labels = [t.get_text() for t in axis.get_ticklabels()]
    if not labels or any(not s for s in labels):
        return False
    try:
        [float(s.replace("−", "-")) for s in labels]
        return False
    except ValueError:
        return True


def data_lines(ax):
    return [ln for ln in ax.get_lines()
            if not ln.get_label().startswith("_") and ln.get_transform() is ax.transData]


def expected_moving(summary):
    coords = summary["coordinates"]
    return sorted({coords[k] for c in summary["cases"] for sp in c["setpoints"]
                   for k, v in enumerate(sp["target"]) if abs(v) > 1e-9})


def log_end(folder, case):
    rows = log_rows(os.path.join(folder, case["log"]))
    return float(rows[-1]["t"])


def test_responses_have_a_panel_for_every_moving_coordinate():
    plots = load_script()
    # SI on SV2: S1.dx (the actuated reference) and S2.dx (the passive goal) both move.
    folder, summary = run("SI", "sv2", "plots_si_sv2")
    fig = plots.responses_figure(folder, summary)
    moving = expected_moving(summary)
    assert moving == ["S1.dx", "S2.dx"]
    assert [ax.get_ylabel() for ax in fig.axes] == [f"{c} (rad)" for c in moving]
    for ax in fig.axes:
        labels = [ln.get_label().split(" (")[0] for ln in data_lines(ax)]
        assert labels == [c["controller"] for c in summary["cases"]] + ["reference"]
    # MG (a sweep over goals): a row per moving coordinate, a column per controller, a line per
    # goal; the goals move S1.dx, S1.dy, S2.dx and S2.dy.
    folder, summary = run("MG", "sv2", "plots_mg_sv2")
    fig = plots.responses_figure(folder, summary)
    moving = expected_moving(summary)
    assert moving == ["S1.dx", "S1.dy", "S2.dx", "S2.dy"]
    controllers = list(dict.fromkeys(c["controller"] for c in summary["cases"]))
    grid = fig.axes
    assert len(grid) == len(moving) * len(controllers)
    for i, ax in enumerate(grid):
        row, col = divmod(i, len(controllers))
        assert ax.get_ylabel() == f"{moving[row]} (rad)"
        goals = [c["variation"] for c in summary["cases"] if c["controller"] == controllers[col]]
        assert [ln.get_label().split(" (")[0] for ln in data_lines(ax)][:len(goals)] == goals
    matplotlib.pyplot.close("all")


def test_failed_cases_are_in_every_figure_with_where_their_log_ends():
    plots = load_script()
    folder, summary = run(pages_spec(), "sv1", "plots_pages", "pages")
    failed = [c for c in summary["cases"] if c["status"] != "ok"]
    assert [c["controller"] for c in failed] == ["PD 32/3"]
    note = f"PD 32/3 (diverged at {log_end(folder, failed[0]):.2f} s)"
    responses = plots.responses_figure(folder, summary)
    for ax in responses.axes:
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert note in texts
        # drawn up to where its log ends
        line = next(ln for ln in data_lines(ax) if ln.get_label() == note)
        assert float(line.get_xdata()[-1]) == pytest.approx(log_end(folder, failed[0]))
    metrics = plots.metrics_figure(folder, summary)
    for ax in metrics.axes:
        assert note + ": no metrics" in [t.get_text() for t in ax.get_legend().get_texts()]
        assert "PD 32/3 ✗" in [t.get_text() for t in ax.get_xticklabels()]
    # A sweep and the saturation figure: one MG case and one polynomial-saturation case marked
    # failed in the summary (their logs kept) are named in the legends.
    folder, summary = run("MG", "sv2", "plots_mg_sv2")
    summary = json.loads(json.dumps(summary))
    victim = next(c for c in summary["cases"] if c["law"] == "psatid-poly")
    victim["status"] = "diverged"
    note = f"{victim['controller']} {victim['variation']} (diverged at {log_end(folder, victim):.2f} s)"
    sweep = plots.sweep_figure(folder, summary)
    for ax in sweep.axes:
        assert note in [t.get_text() for t in ax.get_legend().get_texts()]
    saturation = plots.saturation_figure(folder, summary)
    assert any(note in t for t in legend_texts(saturation))
    matplotlib.pyplot.close("all")


def test_every_numeric_axis_names_its_unit():
    plots = load_script()
    for experiment, name in (("SI", "plots_si_sv2"), ("MG", "plots_mg_sv2")):
        folder, summary = run(experiment, "sv2", name)
        for fig in figures_of(plots, folder, summary):
            fig.canvas.draw()
            for ax in fig.axes:
                axes = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])
                for axis in axes:
                    label = axis.get_label().get_text()
                    if is_categorical(axis):
                        continue
                    assert UNIT.search(label), (experiment, fig.texts and fig.texts[0].get_text(),
                                                ax.get_title(), label)
    matplotlib.pyplot.close("all")


def test_mg_goals_are_categories_not_joined_by_lines():
    plots = load_script()
    folder, summary = run("MG", "sv2", "plots_mg_sv2")
    goals = list(dict.fromkeys(c["variation"] for c in summary["cases"]))
    fig = plots.sweep_figure(folder, summary)
    for ax in fig.axes:
        assert [t.get_text() for t in ax.get_xticklabels()] == goals
        assert is_categorical(ax.xaxis)
        for line in data_lines(ax):
            assert line.get_linestyle() == "None", line.get_label()
            assert line.get_marker() not in (None, "None", "")
    matplotlib.pyplot.close("all")


def test_lines_that_overlap_differ_in_style_and_say_they_coincide():
    plots = load_script()
    folder, summary = run("SI", "sv2", "plots_si_sv2")
    for fig in figures_of(plots, folder, summary):
        for ax in fig.axes:
            seen = {}
            for ln in data_lines(ax):
                # not the colour alone: dash pattern, marker or width
                key = (str(ln._dash_pattern), str(ln.get_marker()), ln.get_linewidth())
                assert key not in seen, (ax.get_title(), ln.get_label(), seen.get(key))
                seen[key] = ln.get_label()
    # The P-SatI-D s_t and s_p responses lie within 1 % of the panel of each other: the legend
    # says so (checked on the logs, independently of the plot).
    cases = {c["controller"]: c for c in summary["cases"]}
    fig = plots.responses_figure(folder, summary)
    for ax, coordinate in zip(fig.axes, expected_moving(summary)):
        col = "q_" + coordinate.replace(".", "_")
        a = np.array([float(r[col]) for r in log_rows(os.path.join(folder, cases["P-SatI-D s_t"]["log"]))])
        b = np.array([float(r[col]) for r in log_rows(os.path.join(folder, cases["P-SatI-D s_p"]["log"]))])
        lo, hi = ax.get_ylim()
        assert np.max(np.abs(a - b)) < 0.01 * (hi - lo)
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any(t.startswith("P-SatI-D s_p (coincides with P-SatI-D s_t") for t in texts), texts
    matplotlib.pyplot.close("all")
