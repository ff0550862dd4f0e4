#!/usr/bin/python3
"""Speed of `hosmid identify` against a user's SciPy script with numba on the same record.

What it measures: the whole-process wall time and peak memory (GNU time's "Elapsed (wall
clock) time" and "Maximum resident set size"; its user + system CPU time too) of
  * hosmid: `hosmid identify --input REC.csv --output OUT.json` (default pipeline: glitch
    screen, offline differentiation, equation-error start, output-error fit, uncertainty,
    residual tests), its fit alone from OUT.json (diagnostics.wall_time_s, the output-error
    stage; diagnostics.total_wall_time_s, the pipeline);
  * the peer: this script's --peer-fit mode, what a user would write with NumPy, SciPy and
    numba: numpy.loadtxt of the CSV; the nonlinear model (docs/model.md §1, D = Jy)
        Jy th'' + h ps' cos th + D ps'^2 sin th cos th = tau1 - k1 th - k2 th'
        (Jz - D sin^2 th) ps'' - h th' cos th - 2 D sin th cos th th' ps' = tau2 - k3 ps - k4 ps'
    with x = [th, th', ps, ps'], the torques held over [t_k, t_k+1), integrated by fixed-step
    RK4 with 3 substeps per sample in a @numba.njit(cache=False) loop, x(t_0) = x0;
    unknowns the 7 parameters divided by their start values (so they are O(1)) and x0 (th0,
    ps0 start at the first measured angles, the rates at the first difference);
    residuals = simulated - measured angles (2N); scipy.optimize.least_squares(method='trf',
    jac='2-point', default tolerances). Start: every parameter x1.05 (--start scaled, the
    default; it leaves the nutation frequency h / sqrt(Jy Jz) at the truth's) or alternately
    +5 % / -5 % in the order h, Jy, Jz, k1 .. k4 (--start alternate). Its fit_seconds is
    time.perf_counter around least_squares alone, after a warm-up call of the simulation
    that triggers numba's compile (compile_seconds, reported apart); nfev counts residual
    evaluations, model_runs also those of the finite-difference Jacobians.
Agreement: max over the 7 of |peer - hosmid| / hosmid's standard error (OUT.json's
"standard_errors"), and both against the truth.
Record: `hosmid simulate --params paper --excitation multisine --duration 10 --rate 3000
--noise 1e-6 --seed 11`, the paper's gyroscope (Eq. 35: h 0.44, Jy 7e-4, Jz 9e-4, k1 4e-3,
k2 3.1e-3, k3 4e-3, k4 3.1e-3; docs/model.md §2), CSV columns t, theta, psi, tau1, tau2.

Command (from the repo root, after scripts/build; needs Debian's python3-numpy,
python3-scipy and python3-numba, scripts/setup-deps installs them):
    /usr/bin/python3 experiments/peers/identify_speed_peer.py --out docs/results/identify_speed_peer
  options: --hosmid PATH (default build/bin/hosmid, relative to the repo root), --out DIR
  (default results/identify_speed_peer), --work DIR (records and hosmid's JSONs, default
  /tmp/identify_speed_peer), --repeats R (default 5), --seed S (11), --duration (10 s),
  --rate (3000 Hz), --start scaled|alternate, --smoke (1 s record, 1 repetition: a check that
  the script works). --peer-fit REC.csv runs the peer alone and prints one JSON line.
  Full run 11 s on 2 cores (measured, hosmid 5cb9220 with a modified work tree).
Each repetition runs hosmid, then the peer, each under `/usr/bin/time -v -o FILE`; the
report gives the medians over the R repetitions. Timings are noisy on a shared machine: the
load average (`uptime`) before and after is recorded. Progress goes to stderr.
Writes DIR/identify_speed_peer.md (table, commands, machine) and DIR/identify_speed_peer.json.
"""
import argparse
import hashlib
import importlib.util
import json
import math
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[2]
NAMES = ["h", "Jy", "Jz", "k1", "k2", "k3", "k4"]
PAPER_GYROSCOPE = {"h": 0.44, "Jy": 7e-4, "Jz": 9e-4,  # Eq. 35, docs/model.md §2
                   "k1": 4e-3, "k2": 3.1e-3, "k3": 4e-3, "k4": 3.1e-3}
SUBSTEPS = 3
RETRIES = 4  # the binary may be rebuilt under us: "text file busy" or missing, wait and retry


def log(message):
    print(f"identify_speed_peer: {message}", file=sys.stderr, flush=True)


def make_simulator(numba, np):
    """The RK4 zero-order-hold simulation of the angles [theta_0..theta_N-1, psi_0..psi_N-1]."""

    @numba.njit(cache=False)
    def derivative(x, p, tau1, tau2, out):
        h, jy, jz, k1, k2, k3, k4 = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
        s, c = math.sin(x[0]), math.cos(x[0])
        out[0] = x[1]
        out[1] = (tau1 - k1 * x[0] - k2 * x[1] - h * x[3] * c - jy * x[3] * x[3] * s * c) / jy
        out[2] = x[3]
        out[3] = ((tau2 - k3 * x[2] - k4 * x[3] + h * x[1] * c + 2.0 * jy * s * c * x[1] * x[3])
                  / (jz - jy * s * s))

    @numba.njit(cache=False)
    def simulate_angles(p, x0, t, tau1, tau2, substeps):
        n = t.shape[0]
        out = np.empty(2 * n)
        x = x0.copy()
        stages = np.empty((4, 4))
        y = np.empty(4)
        out[0], out[n] = x[0], x[2]
        for k in range(n - 1):
            step = (t[k + 1] - t[k]) / substeps
            for _ in range(substeps):
                derivative(x, p, tau1[k], tau2[k], stages[0])
                for stage, weight in ((1, 0.5), (2, 0.5), (3, 1.0)):
                    for i in range(4):
                        y[i] = x[i] + weight * step * stages[stage - 1, i]
                    derivative(y, p, tau1[k], tau2[k], stages[stage])
                for i in range(4):
                    x[i] += step / 6.0 * (stages[0, i] + 2.0 * stages[1, i]
                                          + 2.0 * stages[2, i] + stages[3, i])
            out[k + 1], out[n + k + 1] = x[0], x[2]
        return out

    return simulate_angles


def start_point(kind):
    signs = [1 if i % 2 == 0 else -1 for i in range(len(NAMES))] if kind == "alternate" else [1] * 7
    return [PAPER_GYROSCOPE[name] * (1 + 0.05 * sign) for name, sign in zip(NAMES, signs)]


def peer_fit(path, start_kind):
    """The user's script: fit the 7 parameters and x0 to REC.csv; one JSON line on stdout."""
    import numba
    import numpy as np
    import scipy.optimize

    data = np.loadtxt(path, delimiter=",", skiprows=1)
    t, theta, psi, tau1, tau2 = (np.ascontiguousarray(data[:, i]) for i in range(5))
    measured = np.concatenate([theta, psi])
    p_start = np.array(start_point(start_kind))
    rate0 = [(theta[1] - theta[0]) / (t[1] - t[0]), (psi[1] - psi[0]) / (t[1] - t[0])]
    z_start = np.concatenate([np.ones(7), [theta[0], rate0[0], psi[0], rate0[1]]])
    simulate = make_simulator(numba, np)
    runs = [0]

    def residuals(z):
        runs[0] += 1
        return simulate(z[:7] * p_start, z[7:].copy(), t, tau1, tau2, SUBSTEPS) - measured

    begin = time.perf_counter()
    residuals(z_start)  # warm-up: numba compiles here
    compile_seconds = time.perf_counter() - begin
    begin = time.perf_counter()
    residuals(z_start)
    one_run_seconds = time.perf_counter() - begin
    runs[0] = 0
    begin = time.perf_counter()
    result = scipy.optimize.least_squares(residuals, z_start, method="trf", jac="2-point")
    fit_seconds = time.perf_counter() - begin
    estimate = result.x[:7] * p_start
    print(json.dumps({
        "fit_seconds": fit_seconds, "compile_seconds": compile_seconds,
        "one_simulation_seconds": one_run_seconds, "nfev": int(result.nfev),
        "njev": int(result.njev), "model_runs": runs[0], "cost": float(result.cost),
        "status": int(result.status), "message": result.message, "start": start_kind,
        "samples": int(t.size), "parameters": dict(zip(NAMES, map(float, estimate))),
        "initial_state": dict(zip(["theta", "theta_d", "psi", "psi_d"], map(float, result.x[7:]))),
        "versions": {"numpy": np.__version__, "scipy": scipy.__version__,
                     "numba": numba.__version__, "python": platform.python_version()}}))


def run(cmd, capture=True):
    """Run cmd, retrying when the binary is being rebuilt; its stdout."""
    for attempt in range(RETRIES + 1):
        done = subprocess.run(cmd, capture_output=capture, text=True)
        if done.returncode == 0:
            return done.stdout
        busy = "text file busy" in (done.stderr or "").lower() or "No such file" in (done.stderr or "")
        if attempt < RETRIES and busy:
            log(f"retrying in 30 s: {done.stderr.strip()[-200:]}")
            time.sleep(30)
            continue
        sys.exit("failed: " + " ".join(map(str, cmd)) + "\n" + (done.stderr or ""))


def gnu_time(path):
    """Wall seconds, CPU seconds (user + system) and peak RSS (MB) from `/usr/bin/time -v -o`."""
    fields = {}
    for line in pathlib.Path(path).read_text().splitlines():
        key, _, value = line.strip().rpartition(": ")
        fields[key] = value
    clock = [float(part) for part in fields["Elapsed (wall clock) time (h:mm:ss or m:ss)"].split(":")]
    wall = sum(value * 60 ** i for i, value in enumerate(reversed(clock)))
    cpu = float(fields["User time (seconds)"]) + float(fields["System time (seconds)"])
    return wall, cpu, int(fields["Maximum resident set size (kbytes)"]) / 1024


def machine_facts(hosmid):
    def out(cmd):
        return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO).stdout.strip()
    dirty = out(["git", "status", "--porcelain", "--untracked-files=no"]).splitlines()
    return {"nproc": out(["nproc"]), "uname_m": out(["uname", "-m"]),
            "git_head": out(["git", "rev-parse", "--short", "HEAD"]),
            "tracked_files_modified": len(dirty),
            "hosmid_sha256": hashlib.sha256(pathlib.Path(hosmid).read_bytes()).hexdigest()[:16]}


def load_average():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def agreement(peer, hosmid_json):
    se, est = hosmid_json["standard_errors"], hosmid_json["parameters"]
    rows = {name: {"hosmid": est[name], "peer": peer["parameters"][name], "hosmid_se": se[name],
                   "diff_in_se": (peer["parameters"][name] - est[name]) / se[name],
                   "hosmid_rel_err": est[name] / PAPER_GYROSCOPE[name] - 1,
                   "peer_rel_err": peer["parameters"][name] / PAPER_GYROSCOPE[name] - 1}
            for name in NAMES}
    worst = max(NAMES, key=lambda name: abs(rows[name]["diff_in_se"]))
    return {"per_parameter": rows, "max_abs_diff_in_se": abs(rows[worst]["diff_in_se"]),
            "worst": worst, "cost_hosmid": hosmid_json["diagnostics"]["cost_final"],
            "cost_peer": peer["cost"]}


def study(args):
    work, out = pathlib.Path(args.work), pathlib.Path(args.out)
    work.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    hosmid = str((REPO / args.hosmid) if not os.path.isabs(args.hosmid) else args.hosmid)
    record = work / f"rec_seed{args.seed}_{args.duration:g}s_{args.rate:g}Hz.csv"
    simulate_cmd = [hosmid, "simulate", "--params", "paper", "--excitation", "multisine",
                    "--duration", f"{args.duration:g}", "--rate", f"{args.rate:g}",
                    "--noise", "1e-6", "--seed", str(args.seed), "--output", str(record)]
    run(simulate_cmd)
    facts = machine_facts(hosmid)
    load_before = load_average()
    log(f"record {record}; {args.repeats} repetitions; {load_before}")
    hosmid_json_path = work / "hosmid_identify.json"
    identify_cmd = [hosmid, "identify", "--input", str(record), "--output", str(hosmid_json_path)]
    peer_cmd = ["/usr/bin/python3", str(pathlib.Path(__file__).resolve()), "--peer-fit",
                str(record), "--start", args.start]
    runs = []
    for rep in range(args.repeats):
        row = {}
        for tool, cmd in (("hosmid", identify_cmd), ("peer", peer_cmd)):
            time_file = work / f"time_{tool}.txt"
            stdout = run(["/usr/bin/time", "-v", "-o", str(time_file)] + cmd)
            row[tool + "_wall_s"], row[tool + "_cpu_s"], row[tool + "_rss_mb"] = gnu_time(time_file)
            if tool == "hosmid":
                hosmid_json = json.loads(hosmid_json_path.read_text())
                row["hosmid_fit_s"] = hosmid_json["diagnostics"]["wall_time_s"]
                row["hosmid_pipeline_s"] = hosmid_json["diagnostics"]["total_wall_time_s"]
                row["hosmid_jacobian_evaluations"] = hosmid_json["diagnostics"]["jacobian_evaluations"]
                row["hosmid_iterations"] = hosmid_json["diagnostics"]["iterations"]
            else:
                peer = json.loads(stdout.strip().splitlines()[-1])
                for key in ("fit_seconds", "compile_seconds", "one_simulation_seconds",
                            "nfev", "njev", "model_runs"):
                    row["peer_" + key] = peer[key]
        row["agreement"] = agreement(peer, hosmid_json)
        log(f"run {rep + 1}/{args.repeats}: hosmid {row['hosmid_wall_s']:.2f} s "
            f"({row['hosmid_rss_mb']:.1f} MB), peer {row['peer_wall_s']:.2f} s "
            f"({row['peer_rss_mb']:.1f} MB; fit {row['peer_fit_seconds']:.2f} s, compile "
            f"{row['peer_compile_seconds']:.2f} s, nfev {row['peer_nfev']}); peer - hosmid "
            f"max {row['agreement']['max_abs_diff_in_se']:.2g} standard errors")
        runs.append(row)
    medians = {key: statistics.median(row[key] for row in runs)
               for key in runs[0] if key != "agreement"}
    medians["ratio_peer_over_hosmid_wall"] = medians["peer_wall_s"] / medians["hosmid_wall_s"]
    medians["ratio_peer_fit_over_hosmid_wall"] = medians["peer_fit_seconds"] / medians["hosmid_wall_s"]
    medians["ratio_peer_fit_over_hosmid_fit"] = medians["peer_fit_seconds"] / medians["hosmid_fit_s"]
    facts_after = machine_facts(hosmid)
    if facts_after["hosmid_sha256"] != facts["hosmid_sha256"]:
        log("warning: the hosmid binary changed during the study")
    result = {"record": {"path": str(record), "command": simulate_cmd, "samples": peer["samples"]},
              "commands": {"hosmid": ["/usr/bin/time", "-v"] + identify_cmd,
                           "peer": ["/usr/bin/time", "-v"] + peer_cmd},
              "repeats": args.repeats, "medians": medians, "runs": runs,
              "agreement": runs[-1]["agreement"], "peer_status": peer["status"],
              "peer_message": peer["message"], "peer_start": args.start,
              "peer_versions": peer["versions"], "machine": facts,
              "hosmid_binary_changed": facts_after["hosmid_sha256"] != facts["hosmid_sha256"],
              "load_before": load_before, "load_after": load_average(),
              "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    (out / "identify_speed_peer.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "identify_speed_peer.md").write_text(report(result))
    log(f"wrote {out}/identify_speed_peer.md and .json")


def report(r):
    m, a, f = r["medians"], r["agreement"], r["machine"]
    rows = [("whole process, wall", f"{m['hosmid_wall_s']:.2f} s", f"{m['peer_wall_s']:.2f} s",
             f"{m['ratio_peer_over_hosmid_wall']:.2f}"),
            ("whole process, CPU (user + sys)", f"{m['hosmid_cpu_s']:.2f} s",
             f"{m['peer_cpu_s']:.2f} s", f"{m['peer_cpu_s'] / m['hosmid_cpu_s']:.2f}"),
            ("peer fit alone vs hosmid whole process", f"{m['hosmid_wall_s']:.2f} s",
             f"{m['peer_fit_seconds']:.2f} s", f"{m['ratio_peer_fit_over_hosmid_wall']:.2f}"),
            ("fit alone (hosmid: output-error stage)", f"{m['hosmid_fit_s']:.2f} s",
             f"{m['peer_fit_seconds']:.2f} s", f"{m['ratio_peer_fit_over_hosmid_fit']:.2f}"),
            ("hosmid pipeline (total_wall_time_s)", f"{m['hosmid_pipeline_s']:.2f} s", "", ""),
            ("peer numba compile (warm-up call)", "", f"{m['peer_compile_seconds']:.2f} s", ""),
            ("peak memory (max RSS)", f"{m['hosmid_rss_mb']:.1f} MB", f"{m['peer_rss_mb']:.1f} MB",
             f"{m['peer_rss_mb'] / m['hosmid_rss_mb']:.2f}"),
            ("evaluations", f"{m['hosmid_jacobian_evaluations']:.0f} Jacobians "
             f"({m['hosmid_iterations']:.0f} iterations)",
             f"nfev {m['peer_nfev']:.0f}, njev {m['peer_njev']:.0f} "
             f"({m['peer_model_runs']:.0f} model runs)", "")]
    lines = ["# hosmid identify against a user's SciPy + numba script", "",
             f"Record: {r['record']['samples']} samples, `{' '.join(r['record']['command'][1:])}`."
             f" Medians of {r['repeats']} repetition(s) (hosmid, then the peer, in each), "
             f"{r['date_utc']}.", "",
             "| what | hosmid | peer | peer / hosmid |", "|---|---|---|---|"]
    lines += [f"| {' | '.join(row)} |" for row in rows]
    lines += ["", f"Agreement (same optimum?): largest |peer − hosmid| = "
              f"{a['max_abs_diff_in_se']:.3g} of hosmid's standard errors ({a['worst']}); "
              f"cost (½ Σ r²) hosmid {a['cost_hosmid']:.10g}, peer {a['cost_peer']:.10g}. "
              f"Peer status {r['peer_status']} ({r['peer_message']}), start `--start {r['peer_start']}`.",
              f"Same optimum (below 0.1 standard error): "
              f"{'yes' if a['max_abs_diff_in_se'] < 0.1 else 'NO'}.", "",
              "| parameter | truth | hosmid | ± se | (hosmid − truth) / se | peer "
              "| (peer − hosmid) / se |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {n} | {PAPER_GYROSCOPE[n]:g} | {p['hosmid']:.8g} | {p['hosmid_se']:.3g} | "
              f"{(p['hosmid'] - PAPER_GYROSCOPE[n]) / p['hosmid_se']:.2f} | {p['peer']:.8g} | "
              f"{p['diff_in_se']:.2g} |" for n, p in a["per_parameter"].items()]
    lines += ["", "Commands (each run under GNU time, `-o FILE` for its report):", "",
              "    " + " ".join(r["record"]["command"]),
              "    " + " ".join(r["commands"]["hosmid"]),
              "    " + " ".join(r["commands"]["peer"]), "",
              f"Machine: nproc {f['nproc']}, {f['uname_m']}; hosmid at {f['git_head']} "
              f"({f['tracked_files_modified']} tracked files modified in the work tree; binary "
              f"sha256 {f['hosmid_sha256']}{', changed during the run' if r['hosmid_binary_changed'] else ''}); "
              f"peer {', '.join(f'{k} {v}' for k, v in r['peer_versions'].items())}.",
              f"Load: before `{r['load_before']}`; after `{r['load_after']}`.", "",
              "Wall times on a shared machine are noisy: read the ratios and the CPU times, "
              "not single figures.", ""]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--peer-fit", metavar="REC.csv", help="run the peer alone on REC.csv")
    parser.add_argument("--start", choices=["scaled", "alternate"], default="scaled")
    parser.add_argument("--hosmid", default="build/bin/hosmid")
    parser.add_argument("--out", default="results/identify_speed_peer")
    parser.add_argument("--work", default="/tmp/identify_speed_peer")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=3000.0)
    parser.add_argument("--smoke", action="store_true", help="1 s record, 1 repetition")
    args = parser.parse_args()
    if importlib.util.find_spec("numba") is None:
        print("identify_speed_peer: numba (Debian python3-numba) is missing; study skipped")
        return 0
    if args.peer_fit:
        peer_fit(args.peer_fit, args.start)
        return 0
    if args.smoke:
        args.duration, args.repeats = 1.0, 1
    study(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
