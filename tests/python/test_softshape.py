"""The softshape Python module against the library: model terms and their properties, dynamics
round trips, kinematics, the experiment runner with specs as IDs, text and dicts, the log reader,
and errors raised with the library's messages."""
import os
import subprocess

import numpy as np
import pytest

import softshape

Q = np.array([0.3, -0.1, -0.002, 0.2, 0.1])
V = np.array([0.1, 0.0, 0.0, 0.2, 0.0])


def test_version_and_builtins():
    assert softshape.__version__ == softshape.version()
    assert len(softshape.git_hash()) > 0
    assert {"sv1", "sv2"} <= set(softshape.builtin_robots())
    assert "SI" in softshape.builtin_experiments()


def test_mass_matrix_is_symmetric_positive_definite_and_gives_the_kinetic_energy():
    robot = softshape.Robot("sv2")
    assert robot.nq == 5
    assert robot.coordinates[0] == "S1.dx"
    m = robot.mass_matrix(Q)
    assert m.shape == (5, 5)
    assert np.max(np.abs(m - m.T)) == 0.0
    assert np.all(np.linalg.eigvalsh(m) > 0.0)
    e = robot.energies(Q, V)
    assert e["kinetic"] == pytest.approx(0.5 * V @ m @ V, rel=1e-12)
    assert e["total"] == pytest.approx(e["kinetic"] + e["gravity"] + e["elastic"], rel=1e-14)
    assert e["elastic"] == pytest.approx(0.5 * Q @ (robot.stiffness * Q), rel=1e-12)


def test_mdot_minus_2c_is_skew_symmetric():
    robot = softshape.Robot("sv2")
    h = 1e-6
    mdot = (robot.mass_matrix(Q + h * V) - robot.mass_matrix(Q - h * V)) / (2 * h)
    n = mdot - 2.0 * robot.coriolis(Q, V)
    assert np.max(np.abs(n + n.T)) < 1e-7 * np.max(np.abs(mdot))


def test_forward_and_inverse_dynamics_are_inverse():
    robot = softshape.Robot("sv2")
    tau = np.array([0.05, -0.02, 1.0, 0.0, 0.0])
    qdd = robot.forward_dynamics(Q, V, tau)
    assert np.allclose(robot.inverse_dynamics(Q, V, qdd), tau, rtol=0, atol=1e-10)
    # At rest with τ = G + K q nothing accelerates.
    hold = robot.gravity(Q) + robot.stiffness * Q
    assert np.max(np.abs(robot.forward_dynamics(Q, np.zeros(5), hold))) < 1e-9


def test_dynamics_derivatives_match_central_differences_and_the_terms():
    robot = softshape.Robot("sv2")
    qdd = np.array([2.0, -1.0, 0.5, 3.0, -2.0])
    d = robot.inverse_dynamics_derivatives(Q, V, qdd)
    assert np.allclose(d["dtau_dqddot"], robot.mass_matrix(Q), rtol=0, atol=1e-14)
    two_c_plus_d = 2.0 * robot.coriolis(Q, V) + np.diag(robot.damping)
    assert np.allclose(d["dtau_dqdot"], two_c_plus_d, rtol=0, atol=1e-12 * np.max(np.abs(two_c_plus_d)))
    h = 1e-6
    fd = np.column_stack(
        [
            (robot.inverse_dynamics(Q + h * e, V, qdd) - robot.inverse_dynamics(Q - h * e, V, qdd)) / (2 * h)
            for e in np.eye(5)
        ]
    )
    assert np.max(np.abs(d["dtau_dq"] - fd)) < 1e-7 * np.max(np.abs(fd))
    tau = np.array([0.05, -0.02, 1.0, 0.0, 0.0])
    j = robot.forward_dynamics_jacobians(Q, V, tau)
    fdq = np.column_stack(
        [
            (robot.forward_dynamics(Q + h * e, V, tau) - robot.forward_dynamics(Q - h * e, V, tau)) / (2 * h)
            for e in np.eye(5)
        ]
    )
    assert np.max(np.abs(j["dqddot_dq"] - fdq)) < 1e-7 * np.max(np.abs(fdq))
    with pytest.raises(softshape.Error, match=r"q has 3 entries: expected nq = 5"):
        robot.forward_dynamics_jacobians(Q[:3], V, tau)


def test_backbone_of_the_straight_robot_is_the_z_axis():
    robot = softshape.Robot("sv1")
    points = robot.backbone(np.zeros(3), points_per_segment=8)
    assert points.shape == (9, 3)
    assert np.allclose(points[:, :2], 0.0, atol=1e-15)
    assert points[-1, 2] == pytest.approx(0.095, rel=1e-12)  # SV1's rest length [m]
    bent = robot.backbone(np.array([0.3, 0.0, 0.0]))
    assert bent[-1, 0] > 0.005  # bends toward +x


def test_errors_are_raised_with_the_librarys_message():
    with pytest.raises(softshape.Error, match="robot 'sv9': not a built-in robot"):
        softshape.Robot("sv9")
    robot = softshape.Robot("sv2")
    with pytest.raises(softshape.Error, match=r"q has 2 entries: expected nq = 5 \(S1\.dx"):
        robot.mass_matrix([0.0, 0.0])
    with pytest.raises(softshape.Error, match="controllers"):
        softshape.run_experiment({"id": "X", "robot": "sv1", "reference": [{"time": 0, "target": [0.1, 0, 0]}]})


def test_a_spec_as_a_dict_runs_and_reaches_its_target():
    spec = {"id": "T", "robot": "sv1", "duration": 2.0,
            "reference": [{"time": 0, "target": [0.2, 0, 0]}],
            "controllers": [{"label": "PD+", "law": "pdplus", "kp": 21, "kd": 1}]}
    cases = softshape.run_experiment(spec)
    assert len(cases) == 1
    case = cases[0]
    assert case["status"] == "ok", case["message"]
    dx = case["steps"][0]["coordinates"]["S1.dx"]
    assert dx["settled"] and dx["settling_time_s"] < 1.5
    assert abs(dx["steady_state_error_pct"]) < 0.5
    log = case["log"]
    assert log["t"][0] == 0.0 and len(log["t"]) == len(log["q_S1_dx"])
    assert log["q_S1_dx"][-1] == pytest.approx(0.2, abs=2e-3)


def test_a_builtin_experiment_by_id_and_variant():
    cases = softshape.run_experiment("SI", robot="sv2", variant="plain", jobs=2)
    assert [c["label"] for c in cases][:3] == ["PD", "PID", "PD+"]
    assert all(c["status"] == "ok" for c in cases)
    pdplus = cases[2]["steps"][0]["coordinates"]["S2.dx"]
    assert pdplus["settled"]


def test_read_log_returns_the_columns_and_the_sidecar():
    out = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", "."), "py_run.csv")
    subprocess.run([os.environ["SOFTSHAPE_CLI"], "simulate", "--robot", "sv1", "--controller",
                    "pdplus", "--gains", "kp=21,kd=1", "--target", "0.2,0,0", "--duration", "0.5",
                    "--out", out, "--force"], check=True, capture_output=True)
    columns, meta = softshape.read_log(out)
    assert columns["t"][-1] == pytest.approx(0.5)
    assert meta["robot"] == "sv1"
    array = softshape.log_array(columns)
    assert array.dtype.names == tuple(columns) and array.shape == columns["t"].shape
    assert np.array_equal(array["q_S1_dx"], columns["q_S1_dx"])
    assert all(array.dtype[name] == np.float64 for name in array.dtype.names)
    try:
        import pandas  # noqa: F401
    except ImportError:
        return
    frame = softshape.log_frame(columns)
    assert list(frame.columns)[0] == "t" and len(frame) == len(columns["t"])
    with pytest.raises(softshape.Error, match="no_such.csv"):
        softshape.read_log(os.path.join(os.path.dirname(out), "no_such.csv"))


def test_controllers_compute_the_laws_torque():
    robot = softshape.Robot("sv1")
    q = np.array([0.15, -0.05, -0.001])
    v = np.array([0.2, 0.1, 0.0])
    q_bar = np.array([0.2, 0.0, 0.0])
    pd = softshape.Controller(robot, "pd", "kp=32,kd=3")
    assert pd.law == "pd"
    assert np.allclose(pd.compute(q, v, q_bar, 0.01), 32 * (q_bar - q) - 3 * v, rtol=0, atol=1e-12)
    # PD+ adds G_a(q) + K_aa q̄_a (every coordinate of SV1 is actuated).
    pdplus = softshape.Controller(robot, "pdplus", "kp=21,kd=1")
    expected = 21 * (q_bar - q) - v + robot.gravity(q) + robot.stiffness * q_bar
    assert np.allclose(pdplus.compute(q, v, q_bar, 0.01), expected, rtol=0, atol=1e-12)
    # PID integrates the error with the period: forward Euler.
    pid = softshape.Controller(robot, "pid", "kp=16,kd=2,ki=11")
    pid.compute(q, v, q_bar, 0.01)
    assert np.allclose(pid.integral, 0.01 * (q_bar - q), rtol=0, atol=1e-15)
    pid.reset()
    assert np.all(pid.integral == 0.0)
    with pytest.raises(softshape.Error, match="q_bar_a has 2 entries: expected 3"):
        pd.compute(q, v, q_bar[:2], 0.01)
    with pytest.raises(softshape.Error, match="ki"):
        softshape.Controller(robot, "pid", "kp=16,kd=2")


def test_equilibrium_and_the_underactuated_reference():
    robot = softshape.Robot("sv2")
    q_star = np.array([0.2, -0.1, -0.001, 0.15, 0.05])
    tau = robot.gravity(q_star) + robot.stiffness * q_star
    eq = robot.equilibrium(tau)
    assert eq["residual"] < 1e-9, eq["message"]
    assert np.allclose(eq["q"], q_star, rtol=0, atol=1e-8)
    ref = robot.underactuated_reference([0.3, 0.0])
    assert ref["residual"] < 1e-8, ref["message"]
    q_bar = ref["q_bar"]
    assert q_bar[robot.unactuated_indices[0]] == pytest.approx(0.3)
    # Held by τ̄_a on the actuated coordinates (0 on the passive ones), the robot stays at rest.
    tau_full = np.zeros(robot.nq)
    tau_full[robot.actuated_indices] = ref["tau_bar_a"]
    assert np.max(np.abs(robot.forward_dynamics(q_bar, np.zeros(robot.nq), tau_full))) < 1e-6


def test_a_mat_export_reads_back_with_the_logs_numbers():
    sio = pytest.importorskip("scipy.io")
    work = os.environ.get("SOFTSHAPE_TEST_DIR", ".")
    log_path = os.path.join(work, "py_export.csv")
    mat_path = os.path.join(work, "py_export.mat")
    cli = os.environ["SOFTSHAPE_CLI"]
    subprocess.run([cli, "simulate", "--robot", "sv2", "--controller", "pidplus", "--gains",
                    "kp=10,kd=1,ki=5", "--passive-target", "0.3,0", "--duration", "0.5",
                    "--out", log_path, "--force"], check=True, capture_output=True)
    done = subprocess.run([cli, "export", log_path, "--mat", mat_path, "--force"],
                          capture_output=True, text=True)
    if done.returncode == 2 and "without libmatio" in done.stderr:
        pytest.skip("built without libmatio")
    assert done.returncode == 0, done.stderr
    columns, meta = softshape.read_log(log_path)
    log = sio.loadmat(mat_path, squeeze_me=True, struct_as_record=False)["log"]
    assert list(log.columns) == list(columns)
    for name, values in columns.items():
        exported = np.atleast_1d(getattr(log, name))
        assert np.array_equal(exported, values, equal_nan=True), name
    units = dict(zip(log.columns, log.units))
    assert units["t"] == "s" and units["q_S1_dx"] == "rad" and units["q_S1_dL"] == "m"
    assert units["qd_S2_dx"] == "rad/s" and units["tau_S1_dL"] == "N"
    assert log.meta.robot == meta["robot"] == "sv2"


def test_the_bindings_give_what_the_cli_gives():
    """M, C, G, K, D, the energies and the tip positions: Python against `softshape model --json`
    (the C++ library through the CLI), to rounding."""
    import json
    q = ",".join(str(x) for x in Q)
    v = ",".join(str(x) for x in V)
    out = subprocess.run([os.environ["SOFTSHAPE_CLI"], "model", "--robot", "sv2", "--q", q,
                          "--qdot", v, "--json"], check=True, capture_output=True, text=True)
    ref = json.loads(out.stdout)
    robot = softshape.Robot("sv2")
    assert robot.coordinates == ref["coordinates"]
    tol = dict(rtol=1e-12, atol=1e-15)
    assert np.allclose(robot.mass_matrix(Q), np.array(ref["M"]), **tol)
    assert np.allclose(robot.coriolis(Q, V), np.array(ref["C"]), **tol)
    assert np.allclose(robot.gravity(Q), np.array(ref["G"]), **tol)
    assert np.allclose(np.diag(robot.stiffness), np.array(ref["K"]), **tol)
    assert np.allclose(np.diag(robot.damping), np.array(ref["D"]), **tol)
    e = robot.energies(Q, V)
    for key in ("kinetic", "gravity", "elastic"):
        assert e[key] == pytest.approx(ref["energy_J"][key], rel=1e-12)
    n = 4
    points = robot.backbone(Q, points_per_segment=n)
    for s, pose in enumerate(ref["tip_poses"]):
        assert np.allclose(points[(s + 1) * n], pose["position_m"], rtol=1e-12, atol=1e-15)
        position, rotation = robot.frame_pose(Q, s)
        assert np.allclose(position, pose["position_m"], rtol=1e-12, atol=1e-15)
        assert np.allclose(rotation, np.array(pose["rotation"]), rtol=1e-12, atol=1e-15)


def test_the_frame_jacobian_is_the_derivative_of_the_tip_position():
    robot = softshape.Robot("sv2")
    j = robot.frame_jacobian(Q, 1)
    assert j.shape == (6, 5)
    h = 1e-7
    for k in range(5):
        dq = np.zeros(5)
        dq[k] = h
        fd = (robot.frame_pose(Q + dq, 1)[0] - robot.frame_pose(Q - dq, 1)[0]) / (2 * h)
        assert np.allclose(j[:3, k], fd, rtol=1e-5, atol=1e-8), k
    with pytest.raises(softshape.Error, match="segment 2: expected 0..1"):
        robot.frame_pose(Q, 2)


def test_the_si_table_is_the_clis_for_the_same_seed():
    """The built-in SI on sv2 through Python and through `softshape experiment` (its
    summary.json): the same metrics for every case and coordinate, to rounding."""
    import json
    work = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", "."), "py_si")
    subprocess.run([os.environ["SOFTSHAPE_CLI"], "experiment", "SI", "--robot", "sv2", "--no-plots",
                    "--no-logs", "--out", work, "--force"], check=True, capture_output=True)
    with open(os.path.join(work, "sv2", "si", "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    cases = softshape.run_experiment("SI", robot="sv2", jobs=2)
    assert len(cases) == len(summary["cases"]) == 6
    names = softshape.Robot("sv2").coordinates
    for ours, theirs in zip(cases, summary["cases"]):
        assert ours["label"] == theirs["controller"]
        for k, coordinate in enumerate(theirs["steps"][0]["coordinates"]):
            mine = ours["steps"][0]["coordinates"][names[k]]
            assert mine["steady_state_error_pct"] == pytest.approx(
                coordinate["steady_state_error"], rel=1e-12, abs=1e-15)
            assert mine["settled"] == coordinate["settled"]
            if coordinate["settled"]:
                assert mine["settling_time_s"] == pytest.approx(coordinate["settling_time"],
                                                                rel=1e-12)
            assert mine["overshoot_pct"] == pytest.approx(coordinate["overshoot"], rel=1e-12,
                                                          abs=1e-15)


def test_the_emulated_rig_backend_runs_the_same_case():
    """The virtual backend (real drivers over pseudo-terminals to the emulators, in real time)
    against the simulated robot on the stack path: the same response within the rig's sensor
    quantisation."""
    spec = {"id": "V", "robot": "sv1", "duration": 1.0, "control_path": "stack",
            "reference": [{"time": 0, "target": [0.2, 0, 0]}],
            "controllers": [{"label": "PD+", "law": "pdplus", "kp": 21, "kd": 1}]}
    sim = softshape.run_experiment(spec)[0]
    rig = softshape.run_experiment(spec, backend="virtual")[0]
    assert sim["status"] == "ok" and rig["status"] == "ok", rig["message"]
    assert "goal_lsb_M1" in rig["log"]  # the rig's own columns
    a = sim["steps"][0]["coordinates"]["S1.dx"]
    b = rig["steps"][0]["coordinates"]["S1.dx"]
    assert b["steady_state_error_pct"] == pytest.approx(a["steady_state_error_pct"], abs=0.5)
    with pytest.raises(softshape.Error, match="backend"):
        softshape.run_experiment(spec, backend="nope")


def test_an_experiment_folder_exports_as_one_struct():
    sio = pytest.importorskip("scipy.io")
    import json
    work = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", "."), "py_results")
    cli = os.environ["SOFTSHAPE_CLI"]
    ran = subprocess.run([cli, "experiment", "SI", "--robot", "sv1", "--variant", "plain",
                          "--no-plots", "--out", work, "--force"], capture_output=True, text=True)
    assert ran.returncode in (0, 1), ran.stderr  # 1: a case failed (M1's PD diverges)
    folder = os.path.join(work, "sv1", "si-plain")
    mat_path = os.path.join(work, "results.mat")
    done = subprocess.run([cli, "export", folder, "--mat", mat_path, "--force"],
                          capture_output=True, text=True)
    if done.returncode == 2 and "without libmatio" in done.stderr:
        pytest.skip("built without libmatio")
    assert done.returncode == 0, done.stderr
    results = sio.loadmat(mat_path, squeeze_me=True, struct_as_record=False)["results"]
    with open(os.path.join(folder, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    assert results.summary.experiment == summary["experiment"] == "SI"
    assert len(results.summary.cases) == len(summary["cases"]) == len(results.logs) == 6
    assert results.summary.cases[1].controller == summary["cases"][1]["controller"]
    first = sorted(os.listdir(os.path.join(folder, "logs")))
    first = [n for n in first if n.endswith(".csv")][1]
    assert results.log_files[1] == first
    columns, _ = softshape.read_log(os.path.join(folder, "logs", first))
    assert np.array_equal(results.logs[1].q_S1_dx, columns["q_S1_dx"], equal_nan=True)
