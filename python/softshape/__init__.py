"""softshape: model-based shape regulation of soft robots (PCC, Δ-parameterisation).

    import softshape
    robot = softshape.Robot("sv2")                    # a built-in robot or a robot YAML file
    M = robot.mass_matrix([0.3, -0.1, -0.002, 0.2, 0.1])
    cases = softshape.run_experiment("SI", robot="sv2")   # a built-in ID, a spec file, YAML or a dict
    log, meta = softshape.read_log("run.csv")             # columns as numpy arrays, sidecar dict

Units: SI throughout; q = (Δx [rad], Δy [rad], δL [m]) per segment. Errors of the library are
raised as softshape.Error with the library's message.
"""
import json
import os

from ._softshape import (Controller, Error, Robot, builtin_experiments, builtin_robots,
                         git_hash, version)
from . import _softshape

__all__ = ["Controller", "Error", "Robot", "builtin_experiments", "builtin_robots", "git_hash", "version",
           "run_experiment", "read_log", "log_array", "log_frame"]
__version__ = version()


def _spec_text(spec, model):
    """(YAML text, source name) of a spec given as a built-in ID, a file, YAML text or a dict."""
    if isinstance(spec, dict):
        return json.dumps(spec), "<dict>"  # JSON is YAML
    if not isinstance(spec, str):
        raise TypeError("spec: expected a built-in experiment ID, a path, YAML text or a dict")
    if spec in builtin_experiments() or spec.lower() == "si":
        return _softshape._builtin_experiment_text(spec, model), f"built-in {spec} (M{model})"
    if "\n" not in spec and os.path.exists(spec):
        with open(spec, encoding="utf-8") as f:
            return f.read(), spec
    if "\n" in spec:
        return spec, "<text>"
    raise Error(f"spec '{spec}': not a built-in experiment ({', '.join(builtin_experiments())}), "
                "not a readable file and not YAML text")


def run_experiment(spec, robot=None, variant=None, jobs=1, backend=None, rig=None):
    """Runs an experiment spec on the simulated robot and returns one dict per case: label, law,
    variation, status, message, steps (per set-point: t_start, t_end, target, and per coordinate
    the metrics steady_state_error_pct, settled, settling_time_s (None if not settled),
    overshoot_pct, peak_time_s, rise_time_s, ...) and log (column name -> numpy array, the
    columns of docs/log-format.md).

    spec: a built-in experiment ID ('SI', 'MG', ...; robot 'sv1' runs M1, others M2), a spec file,
    YAML text or a dict with the spec's keys. robot: overrides the spec's robot. variant: one of
    the spec's named variants ('plain', ...). backend: 'sim' (default: the simulated robot in
    process), 'virtual' (the emulated rig: the real drivers over pseudo-terminals, in real time)
    or 'devices' (the real rig, with rig = the rig.yaml); the rig backends need the stack path
    and run one case at a time."""
    model = 1 if robot == "sv1" else 2
    text, source = _spec_text(spec, model)
    return _softshape._run_experiment(text, source, robot or "", variant or "", jobs,
                                      backend or "", os.fspath(rig) if rig else "")


def read_log(path):
    """Reads a run log (CSV + its .json sidecar): (columns: dict name -> numpy array, metadata:
    dict)."""
    columns, metadata = _softshape._read_log(os.fspath(path))
    return columns, json.loads(metadata)


def log_array(columns):
    """A numpy structured array (one float64 field per column, in the log's order) of a log's
    columns (read_log()[0] or a case's 'log')."""
    import numpy
    names = list(columns)
    return numpy.rec.fromarrays([numpy.asarray(columns[n], dtype=numpy.float64) for n in names],
                                names=names)


def log_frame(columns):
    """A pandas DataFrame of a log's columns (read_log()[0] or a case's 'log'); needs pandas."""
    import pandas  # optional dependency
    return pandas.DataFrame(columns)
