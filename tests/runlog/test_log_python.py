"""A softshape log reads with pandas.read_csv and numpy.genfromtxt(names=True), no options.

Run by CTest (tests/runlog/CMakeLists.txt) with SOFTSHAPE_TEST_LOG set to a log written by
tests/runlog/write_sample.cpp: the standard columns of robot sv1, 50 rows,
value(r, c) = r + c / 1000, t = r * 0.01, row 3: nan, 1e-300, -0.0, 0.1 + 0.2 in columns 1..4.
"""
import json
import math
import os

import numpy as np
import pandas as pd
import pytest

LOG = os.environ.get("SOFTSHAPE_TEST_LOG", "")
COORDS = ["S1_dx", "S1_dy", "S1_dL"]
TENDONS = ["T1", "T2", "T3", "T4"]
MOTORS = ["M1", "M2", "M3", "M4"]
EXPECTED = (
    ["t"]
    + [f"{p}_{c}" for p in ("q", "qd", "q_est", "qd_est", "ref", "tau") for c in COORDS]
    + [f"{p}_{j}" for p in ("F_cmd", "F") for j in TENDONS]
    + [f"{p}_{m}" for p in ("i_cmd", "i") for m in MOTORS]
    + ["status_stack", "status_backend", "tick_io_s", "tick_compute_s"]
)


def value(r, c):
    return float(r) + float(c) / 1000.0


@pytest.fixture(scope="module")
def path():
    if not LOG or not os.path.exists(LOG):
        pytest.fail(f"SOFTSHAPE_TEST_LOG={LOG!r}: no log (run through ctest)")
    return LOG


def check_values(get):
    assert get(0, "t") == 0.0
    assert get(7, "t") == 7 * 0.01
    c = EXPECTED.index("F_T2")
    assert get(11, "F_T2") == value(11, c)
    assert math.isnan(get(3, EXPECTED[1]))
    assert get(3, EXPECTED[2]) == 1e-300
    assert get(3, EXPECTED[3]) == 0.0 and math.copysign(1.0, get(3, EXPECTED[3])) == -1.0
    assert get(3, EXPECTED[4]) == 0.1 + 0.2
    assert get(49, "tick_compute_s") == value(49, len(EXPECTED) - 1)


def test_pandas_read_csv(path):
    # No option needed for the structure; pandas' default float parser ("high") is only
    # accurate to ~1e-14 relative (tens of ulp), float_precision="round_trip" reads exactly.
    df = pd.read_csv(path)
    assert list(df.columns) == EXPECTED
    assert len(df) == 50
    assert all(dtype == np.float64 for dtype in df.dtypes)
    exact = pd.read_csv(path, float_precision="round_trip")
    check_values(lambda r, name: float(exact[name].iloc[r]))
    a = df.to_numpy()
    b = exact.to_numpy()
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(b)
    assert np.allclose(a[ok], b[ok], rtol=1e-13, atol=0.0)


def test_numpy_genfromtxt_names(path):
    # genfromtxt converts with Python's float(): exact.
    a = np.genfromtxt(path, delimiter=",", names=True)
    assert list(a.dtype.names) == EXPECTED
    assert a.shape == (50,)
    check_values(lambda r, name: float(a[name][r]))


def test_sidecar(path):
    with open(path + ".json", encoding="utf-8") as f:
        meta = json.load(f)
    assert meta["format"] == "softshape-log"
    assert meta["format_version"] == 1
    assert meta["robot"] == "sv1"
    assert meta["seed"] == 2**53 - 1
    assert meta["columns_units"]["tau"] == "N*m|N"
    with open(path, encoding="utf-8") as f:
        assert f.readline().startswith("t,q_S1_dx,")
