"""Figures that tell the truth: the backbone views of python/plot_experiment.py drawn where the
model puts the robot, at equal axis scales, every case drawn (in pages), failed cases marked."""
import csv
import importlib.util
import json
import math
import os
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


def test_every_case_is_drawn_in_pages_and_failed_cases_are_marked():
    plots = load_script()
    # Ten controllers with backbone snapshots, one of them M1's PD of Table IV, which diverges at
    # 100 Hz (tests/control/sampled_stability_test.cpp).
    lines = ["id: PAGES", "robot: sv1", "duration: 1.0", "snapshot_times: [0.0, 0.5, 1.0]",
             "reference: [{time: 0, target: [0.2, 0, 0]}]", "controllers:",
             '  - {label: "PD 32/3", law: pd, kp: 32, kd: 3}']
    lines += [f'  - {{label: "PD+ {kp}", law: pdplus, kp: {kp}, kd: 1}}' for kp in range(12, 21)]
    spec_path = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", "."), "plots_pages.yaml")
    with open(spec_path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    folder, summary = run(spec_path, "sv1", "plots_pages", "pages")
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
