"""The solvers stay quiet from Python (solvers/solver_logging.h) as from the CLI.

The record is one the output-error fit struggles with (tests/experiments/quiet_solvers_test.cc):
a spring-free gyroscope at 50 Hz for 60 s, its multisine clipped to 60 % of its peak,
1e-4 rad of noise, and a fit forced to fail on it (the nominal model with k2 held at
1 N·m·s/rad): Ceres logs its failed evaluations through glog, which went to stderr from
hosmid.identify before. glog writes to file descriptor 2, so the calls run in a child
interpreter whose stderr is captured whole.
"""

import os
import re
import subprocess
import sys
import textwrap

import hosmid

_CHILD = textwrap.dedent("""
    import sys
    import numpy as np
    import hosmid

    params = {"h": 0.116, "Jy": 0.0037, "Jz": 0.0229, "k1": 0.0, "k2": 1e-4, "k3": 0.0, "k4": 1e-4}
    multisine = hosmid.simulate(params, duration=60.0, rate=50.0)
    limit = 0.6 * max(np.abs(multisine.tau1).max(), np.abs(multisine.tau2).max())
    torques = (multisine.t, np.clip(multisine.tau1, -limit, limit), np.clip(multisine.tau2, -limit, limit))
    record = hosmid.simulate(params, torques, noise=1e-4)

    def mark(text):
        sys.stderr.write(f"---- {text}\\n")
        sys.stderr.flush()

    forced = dict(model="nominal", fix={"k2": 1.0})
    if sys.argv[1] == "verbose":
        hosmid.identify(record, check=False, verbose=True, **forced)
        mark("then quiet")  # verbose=True holds for its own call only
    hosmid.identify(record, check=False)
    hosmid.identify(record, check=False, **forced)
    hosmid.validate(params, record)
    mark("end")
""")

# A glog line: severity, date (glog 0.6 prints the year), time.
_GLOG_LINE = re.compile(r"^[IWEF]\d{4}(\d{4})? \d\d:\d\d:\d\d", re.MULTILINE)
_GLOG_TEXTS = ("Logging before InitGoogleLogging", "Error in evaluating the ResidualBlock",
               "residual_block.cc", "levenberg_marquardt_strategy.cc", "covariance_impl.cc")


def _run_child(tmp_path, mode):
    """The child's stderr; GOOGLE_LOG_DIR is where glog would put log files (none)."""
    package_root = os.path.dirname(os.path.dirname(os.path.abspath(hosmid.__file__)))
    path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
    env = dict(os.environ, PYTHONPATH=path, GOOGLE_LOG_DIR=str(tmp_path))
    run = subprocess.run([sys.executable, "-c", _CHILD, mode], capture_output=True, text=True, env=env,
                         cwd=tmp_path, check=False)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stderr.endswith("---- end\n"), run.stderr[-3000:]
    assert [p.name for p in tmp_path.iterdir() if ".log." in p.name] == []
    return run.stderr


def _assert_quiet(err):
    assert not _GLOG_LINE.search(err), err[:3000]
    for text in _GLOG_TEXTS:
        assert text not in err, text


def test_identify_and_validate_print_no_solver_log(tmp_path):
    _assert_quiet(_run_child(tmp_path, "quiet"))


def test_verbose_shows_the_solvers_own_warnings_for_that_call(tmp_path):
    err = _run_child(tmp_path, "verbose")
    verbose, quiet = err.split("---- then quiet\n")
    # Asked for, Ceres' own warnings appear (glog initialized first: no "Logging before").
    assert _GLOG_LINE.search(verbose), verbose[:3000]
    assert "evaluation failed" in verbose
    assert "Logging before InitGoogleLogging" not in verbose
    _assert_quiet(quiet)


def test_verbose_is_a_keyword_not_a_differentiator_option():
    record = hosmid.simulate(duration=1.0, rate=1000.0, noise=1e-6, seed=3)
    quiet = hosmid.identify(record, "eq11")
    verbose = hosmid.identify(record, "eq11", verbose=True)
    assert verbose.parameters == quiet.parameters
