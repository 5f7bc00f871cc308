"""A log written by the real `softshape simulate --out` reads with plain pandas and numpy.

Run by CTest (tests/apps/CMakeLists.txt) with SOFTSHAPE_SIM_LOG set to the log of
`softshape simulate --robot sv2 --path stack --target 0.2,0,0 --duration 1 --out <log>`
(docs/log-format.md): standard columns of sv2, 101 rows at 100 Hz, sidecar <log>.json.
"""
import json
import math
import os

import numpy as np
import pandas as pd
import pytest

LOG = os.environ.get("SOFTSHAPE_SIM_LOG", "")
COORDS = ["S1_dx", "S1_dy", "S1_dL", "S2_dx", "S2_dy"]
TENDONS = ["T1", "T2", "T3", "T4"]
MOTORS = ["M1", "M2", "M3", "M4"]
EXPECTED = (
    ["t"]
    + [f"{p}_{c}" for p in ("q", "qd", "q_est", "qd_est", "ref", "tau") for c in COORDS]
    + [f"{p}_{j}" for p in ("F_cmd", "F") for j in TENDONS]
    + [f"{p}_{m}" for p in ("i_cmd", "i") for m in MOTORS]
    + ["status_stack", "status_backend", "tick_io_s", "tick_compute_s"]
)
ROWS = 101  # t = 0, 0.01, ..., 1 s


@pytest.fixture(scope="module")
def path():
    if not LOG or not os.path.exists(LOG):
        pytest.fail(f"SOFTSHAPE_SIM_LOG={LOG!r}: no log (run through ctest)")
    return LOG


def test_pandas_read_csv(path):
    df = pd.read_csv(path)
    assert list(df.columns) == EXPECTED
    assert len(df) == ROWS
    # Numbers only (status columns hold integers, which pandas reads as int64).
    assert all(pd.api.types.is_numeric_dtype(dtype) for dtype in df.dtypes)
    assert df["t"].iloc[0] == 0.0
    assert df["t"].iloc[-1] == pytest.approx(1.0)
    assert np.all(np.diff(df["t"].to_numpy()) > 0)
    # The stack path fills the tension and current commands: non-trivial, finite.
    for j in TENDONS:
        assert np.all(np.isfinite(df[f"F_cmd_{j}"]))
    assert (df[[f"F_cmd_{j}" for j in TENDONS]].to_numpy() > 0).any()
    for m in MOTORS:
        assert np.all(np.isfinite(df[f"i_cmd_{m}"]))
    assert (df[[f"i_cmd_{m}" for m in MOTORS]].to_numpy() != 0).any()
    # The reference is the target on S1.dx; the robot moves towards it.
    assert (df["ref_S1_dx"] == 0.2).all()
    assert df["q_S1_dx"].iloc[-1] > 0.1
    # No real-time timing in simulation.
    assert df["tick_io_s"].isna().all() and df["tick_compute_s"].isna().all()


def test_numpy_genfromtxt(path):
    a = np.genfromtxt(path, delimiter=",", names=True)
    assert list(a.dtype.names) == EXPECTED
    assert a.shape == (ROWS,)
    assert a["t"][0] == 0.0
    assert (np.stack([a[f"F_cmd_{j}"] for j in TENDONS]) > 0).any()
    # genfromtxt reads %.17g exactly: the same numbers as pandas' round-trip parser.
    df = pd.read_csv(path, float_precision="round_trip")
    for name in ("q_S1_dx", "F_cmd_T1", "i_cmd_M1", "tau_S1_dx"):
        assert np.array_equal(a[name], df[name].to_numpy())


def test_sidecar(path):
    with open(path + ".json", encoding="utf-8") as f:
        meta = json.load(f)
    assert meta["format"] == "softshape-log"
    assert meta["robot"] == "sv2"
    assert meta["path"] == "stack"
    assert meta["backend"] == "sim"
    assert isinstance(meta["seed"], int) and 0 <= meta["seed"] < 2**53
    assert float(meta["seed"]) == meta["seed"]  # exact as a double
    assert isinstance(meta["version"], str) and meta["version"]
    assert isinstance(meta["git_hash"], str) and meta["git_hash"]
    assert meta["rate_hz"] == 100.0 and meta["duration_s"] == 1.0
    assert not math.isnan(meta["rtol"])
