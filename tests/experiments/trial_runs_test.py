#!/usr/bin/env python3
"""End-to-end tests of an experiment binary's trials (experiments/support/trials.h).

    trial_runs_test.py mpi BINARY OUT MPIEXEC
        `MPIEXEC -np 2 BINARY --quick --threads 1` and `BINARY --quick --threads 1` write
        identical results.json numbers; the MPI run records mpi_ranks = 2 and prints its
        report once.
    trial_runs_test.py resume BINARY OUT [MPIEXEC]
        A run killed after 2 trial files (HOSMID_EXPERIMENT_KILL_AFTER_TRIALS; under
        `MPIEXEC -np 2` when given), then restarted with --resume on one process,
        recomputes only the missing trials and writes the numbers of an uninterrupted run.

OUT is emptied first. Uses compare_results.py beside this file.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import compare_results  # noqa: E402


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def mpiexec_command(mpiexec, ranks):
    command = [mpiexec]
    version = subprocess.run([mpiexec, "--version"], capture_output=True, text=True)
    if "OpenRTE" in version.stdout or "Open MPI" in version.stdout:
        # Open MPI refuses root without the first and more ranks than cores without the second.
        command += ["--allow-run-as-root", "--oversubscribe"]
    return command + ["-np", str(ranks)]


def run(command, env=None, expect_success=True):
    print("$", " ".join(command), flush=True)
    result = subprocess.run(command, capture_output=True, text=True, env=env)
    if expect_success and result.returncode != 0:
        fail(f"exit code {result.returncode}\nstdout:\n{result.stdout}\nstderr:\n{result.stderr}")
    return result


def load(path):
    with open(path) as f:
        return json.load(f)


def expect_identical(a, b):
    found = list(compare_results.differences(load(a), load(b)))
    for where, x, y in found[:20]:
        print(f"{where}: {x!r} != {y!r}")
    if found:
        fail(f"{len(found)} differences between {a} and {b}")
    print(f"identical results: {a} and {b}")


def test_mpi(binary, out, mpiexec):
    a, b = out / "mpi", out / "single"
    result = run(mpiexec_command(mpiexec, 2) + [binary, "--quick", "--threads", "1", "--out", str(a)])
    if result.stdout.count("results in ") != 1:
        fail(f"the MPI run printed its report {result.stdout.count('results in ')} times:\n{result.stdout}")
    run([binary, "--quick", "--threads", "1", "--out", str(b)])
    ranks = load(a / "results.json")["config"]["mpi_ranks"]
    if ranks != 2 or load(b / "results.json")["config"]["mpi_ranks"] != 1:
        fail(f"mpi_ranks: {ranks} under mpirun -np 2")
    expect_identical(a / "results.json", b / "results.json")


def trial_files(folder):
    return sorted(p.name for p in (folder / "trials").glob("*.json")) if (folder / "trials").exists() else []


def test_resume(binary, out, mpiexec):
    full, killed = out / "full", out / "killed"
    run([binary, "--quick", "--threads", "2", "--out", str(full)])
    total = len(trial_files(full))
    if total < 3:
        fail(f"the quick run has {total} trials; the test needs at least 3")

    env = dict(os.environ, HOSMID_EXPERIMENT_KILL_AFTER_TRIALS="2")
    prefix = mpiexec_command(mpiexec, 2) if mpiexec else []
    result = run(prefix + [binary, "--quick", "--threads", "1", "--out", str(killed)], env=env,
                 expect_success=False)
    if result.returncode == 0 or (killed / "results.json").exists():
        fail(f"the run was not interrupted (exit code {result.returncode})")
    if len(trial_files(killed)) != 2:
        fail(f"the interrupted run left {trial_files(killed)}, not 2 trial files")

    result = run([binary, "--quick", "--resume", "--out", str(killed)])
    if f"2 of {total} trials resumed" not in result.stderr:
        fail(f"--resume did not report 2 of {total} trials resumed:\n{result.stderr}")
    trials = load(killed / "results.json")["config"]["trials"]
    if trials != {"computed": total - 2, "resumed": 2}:
        fail(f"results.json config.trials = {trials}, expected {total - 2} computed, 2 resumed")
    expect_identical(full / "results.json", killed / "results.json")


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in ("mpi", "resume"):
        sys.exit(__doc__)
    mode, binary, out = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
    mpiexec = sys.argv[4] if len(sys.argv) > 4 else None
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    if mode == "mpi":
        if not mpiexec:
            sys.exit(__doc__)
        test_mpi(binary, out, mpiexec)
    else:
        test_resume(binary, out, mpiexec)
    print("PASS")


if __name__ == "__main__":
    main()
