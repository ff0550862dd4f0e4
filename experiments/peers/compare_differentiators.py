#!/usr/bin/python3
"""Compare `hosmid differentiate` with the public peer pynumdiff on independent records.

What it measures (issue #16's peer table, regenerated on records no hosmid test or doc uses):
relative RMS error RMS(estimate - truth) / RMS(truth) of the rates theta_d, psi_d and the
accelerations theta_dd, psi_dd, scored from 1 s after the first sample to 0.5 s before the
last, for
  * hosmid: the default `differentiate` (causal, differentiator auto: per channel levant at
    the automatic order when the noise is below its sampling floor, otherwise the causal
    Kalman filter tuned to the channel; its per-channel choice read from the OUTPUT.json
    metadata, theta_setting / psi_setting), `--order auto` (levant at the automatic order, the
    default before auto; its order read from the metadata), `--order best` (the
    reference-scored choice among 9 HOSM settings and the tuned Kalman filter), fixed causal
    settings (levant --order 2..5, filtering n + n_f <= 6 with n 2..4, n_f 1..2),
    `--mode offline` (its own choice; its smoother candidate the tuned RTS smoother),
    savitzky-golay, rts-smoother;
  * pynumdiff: a causal Kalman filter (pynumdiff.kalman_filter forward pass only, the
    constant-acceleration or constant-jerk model of pynumdiff.rtsdiff, order and q/r ratio
    chosen by pynumdiff.optimize with the tvgamma heuristic), and the offline savgoldiff and
    polydiff tuned the same way, and its RTS smoother (rtsdiff's model with pynumdiff.rts_smooth,
    forwardbackward=False) tuned the same way (the README's recommended usage:
    tvgamma = exp(-1.6 ln f_c - 0.71 ln dt - 5.1)).
Records (`hosmid simulate --with-states`, seeds 4242 / 5353 / 6464 / 7575):
  A paper gyroscope, default multisine, 10 s at 3 kHz, 1e-6 rad;
  B another gyroscope (h 0.3, Jy 1.1e-3, Jz 1.4e-3, k 6e-3/2e-3/5e-3/2.5e-3), 6 s at 2 kHz,
    1e-5 rad, x0 = (1e-3, 8e-3, -2e-3, -6e-3);
  C as A at 1e-5 rad;  D as B at 1e-6 rad.
Truth: rates = the simulator's theta_d, psi_d. Accelerations: the simulator's columns are the
right limits under the torque held from each sample; a differentiator of sampled angles
estimates the smooth curve through the samples, whose acceleration is the mean of the left
and right limits (docs/differentiators.md, "What a differentiator of sampled angles can
estimate"), so accelerations are scored against
  theta_dd_s = theta_dd - J_k / 2 + (tau / 12) dJerk_k   (J_k the acceleration jump at t_k,
dJerk_k the jerk jump, from the torque steps and the linear model; see truth()); checked on a
noiseless record: central second differences are 7e-5 / 8e-5 off it, 8 % / 10 % off the
right limits. The right-limit scores are in peers.json too.
pynumdiff returns first derivatives only: the savgoldiff / polydiff accelerations are the same
method with the same parameters applied to its own rate estimate; the Kalman filter's and the
RTS smoother's are their state (pynumdiff.kalman_filter / rts_smooth called directly).
f_c per channel = the highest frequency whose Welch PSD (nperseg 8192) is at least 1e-6 of the
peak and 100x the noise floor (median PSD above fs/4).
pynumdiff.optimize is slow on 30 000 samples in pure Python, so the parameters are optimized
on a segment (savgoldiff and the Kalman filter 2 s, polydiff 1 s with step_size 1 and the
friedrichs kernel fixed, rtsdiff 1 s; starting at 2.5 s, after the multisine's fade-in) and applied to the
whole record.

Getting the peer (it is not part of hosmid; do not commit it here):
    git clone https://github.com/florisvb/PyNumDiff /tmp/pynumdiff
    echo '__version__ = "git"' > /tmp/pynumdiff/pynumdiff/_version.py   # setuptools_scm writes this on pip install
  needs numpy, scipy, tqdm and pywavelets (Debian: apt-get install python3-numpy python3-scipy
  python3-tqdm python3-pywt) and Python >= 3.11. Measured with commit 3ab9394bcc92.
Command (from the repo root, after scripts/build):
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=/tmp/pynumdiff \
      /usr/bin/python3 experiments/peers/compare_differentiators.py --out docs/results/peers \
      --work /tmp/peers_work
  options: --hosmid PATH (default build/bin/hosmid), --out DIR (default results/peers),
  --quick (record A only, shorter optimization segments). Full run 17 min on one core (measured, hosmid 5097fd3).
Writes DIR/peers.md (tables, best causal / best offline marked, issue #16's criteria checked)
and DIR/peers.json; the records and differentiated CSVs go to --work (default DIR/work/).
"""
import argparse
import json
import os
import subprocess
import sys
import time
import warnings

import numpy as np
import scipy.linalg
import scipy.signal

OTHER_GYROSCOPE = {"h": 0.3, "Jy": 1.1e-3, "Jz": 1.4e-3,
                   "k1": 6e-3, "k2": 2e-3, "k3": 5e-3, "k4": 2.5e-3}
PAPER_GYROSCOPE = {"h": 0.44, "Jy": 7e-4, "Jz": 9e-4,  # docs/conventions.md, Eq. 35
                   "k1": 4e-3, "k2": 3.1e-3, "k3": 4e-3, "k4": 3.1e-3}
DERIVATIVES = ["theta_d", "psi_d", "theta_dd", "psi_dd"]
LABELS = {"theta_d": "θ̇", "psi_d": "ψ̇", "theta_dd": "θ̈", "psi_dd": "ψ̈"}


def records(quick):
    paper = dict(params="paper", gyro=PAPER_GYROSCOPE, duration=10, rate=3000, x0=None)
    other = dict(params="other.json", gyro=OTHER_GYROSCOPE, duration=6, rate=2000,
                 x0="1e-3,8e-3,-2e-3,-6e-3")
    all_records = [
        dict(name="A", what="paper gyroscope, 3 kHz, 10 s, 1e-6 rad", noise=1e-6, seed=4242, **paper),
        dict(name="B", what="another gyroscope, 2 kHz, 6 s, 1e-5 rad", noise=1e-5, seed=5353, **other),
        dict(name="C", what="paper gyroscope, 3 kHz, 10 s, 1e-5 rad", noise=1e-5, seed=6464, **paper),
        dict(name="D", what="another gyroscope, 2 kHz, 6 s, 1e-6 rad", noise=1e-6, seed=7575, **other),
    ]
    return all_records[:1] if quick else all_records


def run(cmd):
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit("failed: " + " ".join(cmd) + "\n" + done.stderr)
    return done.stdout


def read_csv(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def hosmid_settings():
    """(label, kind, flags): kind 'default' (no flags: differentiator auto), 'causal-auto'
    (--order auto: levant at the automatic order, the default before auto), 'causal' (fixed
    causal), 'best' (--order best: hosmid's own choice among causal settings, HOSM and tuned
    Kalman filters) or 'offline'."""
    settings = [("default (auto)", "default", []),
                ("--order auto", "causal-auto", ["--order", "auto"]),
                ("--order best", "best", ["--order", "best"])]
    for n in (2, 3, 4, 5):
        settings.append((f"levant {n}", "causal", ["--order", str(n)]))
    for n in (2, 3, 4):
        for nf in (1, 2):
            if n + nf <= 6:
                settings.append((f"filtering {n}+{nf}", "causal",
                                 ["--differentiator", "filtering", "--order", str(n),
                                  "--filtering-order", str(nf)]))
    settings.append(("--mode offline", "offline", ["--mode", "offline"]))
    settings.append(("savitzky-golay", "offline", ["--differentiator", "savitzky-golay"]))
    settings.append(("rts-smoother", "offline", ["--differentiator", "rts-smoother"]))
    return settings


def truth(rec, gyro):
    """Rates, and the accelerations of the smooth curve through the samples (the estimable
    ones); the simulator's right-limit accelerations too.

    Torques are held from each sample, so at t_k the accelerations jump by
    (dtheta_dd, dpsi_dd) = (dtau1_k / Jy, dtau2_k / (Jz - D sin^2 theta)), D = Jy, and the jerk by
    (-(k2 dtheta_dd + h dpsi_dd) / Jy, (h dtheta_dd - k4 dpsi_dd) / Jz) (the linear model's
    rows). The smooth curve's acceleration is the mean of the left and right limits plus
    (tau / 12) times the jerk jump (docs/differentiators.md)."""
    h, jy, jz, k2, k4 = gyro["h"], gyro["Jy"], gyro["Jz"], gyro["k2"], gyro["k4"]
    step = float(np.median(np.diff(rec["t"])))
    jump_theta = np.diff(rec["tau1"], prepend=rec["tau1"][0]) / jy
    jump_psi = np.diff(rec["tau2"], prepend=rec["tau2"][0]) / (jz - jy * np.sin(rec["theta"]) ** 2)
    jerk_jump_theta = -(k2 * jump_theta + h * jump_psi) / jy
    jerk_jump_psi = (h * jump_theta - k4 * jump_psi) / jz
    smooth = {
        "theta_d": rec["theta_d"], "psi_d": rec["psi_d"],
        "theta_dd": rec["theta_dd"] - 0.5 * jump_theta + step / 12 * jerk_jump_theta,
        "psi_dd": rec["psi_dd"] - 0.5 * jump_psi + step / 12 * jerk_jump_psi,
    }
    right = {k: rec[k] for k in DERIVATIVES}
    return smooth, right


def relative_rms(estimate, reference, window):
    e = estimate[window] - reference[window]
    return float(np.sqrt(np.mean(e ** 2) / np.mean(reference[window] ** 2)))


def score(estimates, smooth, right, window):
    return ({k: relative_rms(estimates[k], smooth[k], window) for k in DERIVATIVES},
            {k: relative_rms(estimates[k], right[k], window) for k in DERIVATIVES})


def cutoff_frequency(x, rate):
    f, p = scipy.signal.welch(x - np.mean(x), fs=rate, nperseg=min(8192, len(x)))
    floor = np.median(p[f > rate / 4])
    above = np.nonzero(p >= max(1e-6 * p.max(), 100 * floor))[0]
    return float(f[above.max()])


def tvgamma_of(cutoff_hz, dt):
    return float(np.exp(-1.6 * np.log(cutoff_hz) - 0.71 * np.log(dt) - 5.1))


# --- pynumdiff peers -------------------------------------------------------------------
def make_kalman(pynumdiff, smooth):
    """pynumdiff.rtsdiff's constant-derivative model (same q, r, P0, x0): the forward Kalman
    filter only (smooth=False, causal) or with pynumdiff.rts_smooth (smooth=True, what
    rtsdiff(forwardbackward=False) computes). Returns (x, dx) or, on request, (x, dx, ddx)."""

    def kalman(x, dt, order, log_qr_ratio, return_acceleration=False):
        q = 10 ** int(log_qr_ratio / 2)  # rtsdiff's split of the ratio
        r = q / (10 ** log_qr_ratio)
        a_c = np.diag(np.ones(order), 1)
        q_c = np.zeros(a_c.shape)
        q_c[-1, -1] = q
        c = np.zeros((1, order + 1))
        c[0, 0] = 1
        m = np.block([[a_c, q_c], [np.zeros(a_c.shape), -a_c.T]])
        e_m = scipy.linalg.expm(m * dt)
        a_d = e_m[:order + 1, :order + 1]
        q_d = e_m[:order + 1, order + 1:] @ a_d.T
        xhat0 = np.zeros(order + 1)
        xhat0[0] = x[0]
        filtered = pynumdiff.kalman_filter(x, xhat0, 100 * np.eye(order + 1), a_d, q_d, c,
                                           np.array([[r]]), save_P=smooth)
        if smooth:
            state = pynumdiff.rts_smooth(a_d, *filtered, compute_P_smooth=False)
        else:
            state = filtered
        if return_acceleration:
            return state[:, 0], state[:, 1], state[:, 2]
        return state[:, 0], state[:, 1]

    kalman.__name__ = "rts_kalman" if smooth else "causal_kalman"
    return kalman


def optimize_on_segment(optimize, func, x, dt, tvgamma, segment, search_space_updates=None):
    t0 = time.time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        params, value = optimize(func, x[segment], dt, tvgamma=tvgamma, parallel=False,
                                 search_space_updates=search_space_updates or {})
    return params, float(value), time.time() - t0


def pynumdiff_peers(x_by_channel, dt, rate, quick, t):
    import pynumdiff
    import pynumdiff.optimize as pyopt

    causal_kalman = make_kalman(pynumdiff, smooth=False)
    rts_kalman = make_kalman(pynumdiff, smooth=True)
    for kalman in (causal_kalman, rts_kalman):  # rtsdiff's search space, orders 2 and 3
        pyopt.method_params_and_bounds[kalman] = (
            {"order": {2, 3}, "log_qr_ratio": [float(k) for k in range(-9, 10, 2)] + [12.0, 16.0]},
            {"log_qr_ratio": (-10, 20)})
    start = int(np.searchsorted(t, t[0] + 2.5))
    seg2 = slice(start, start + int((1.0 if quick else 2.0) * rate))
    seg1 = slice(start, start + int((0.5 if quick else 1.0) * rate))
    peers = {"causal Kalman": {}, "savgoldiff": {}, "polydiff": {}, "rtsdiff": {}}
    info = {name: {} for name in peers}
    for channel, x in x_by_channel.items():
        fc = cutoff_frequency(x, rate)
        tvg = tvgamma_of(fc, dt)
        # causal Kalman filter
        p, v, secs = optimize_on_segment(pyopt.optimize, causal_kalman, x, dt, tvg, seg2)
        _, dx, ddx = causal_kalman(x, dt, p["order"], p["log_qr_ratio"], return_acceleration=True)
        peers["causal Kalman"][channel] = (dx, ddx)
        info["causal Kalman"][channel] = dict(params=p, objective=v, optimize_s=secs,
                                              cutoff_hz=fc, tvgamma=tvg)
        # savgoldiff
        p, v, secs = optimize_on_segment(pyopt.optimize, pynumdiff.savgoldiff, x, dt, tvg, seg2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, dx = pynumdiff.savgoldiff(x, dt, **p)
            _, ddx = pynumdiff.savgoldiff(dx, dt, **p)
        peers["savgoldiff"][channel] = (dx, ddx)
        info["savgoldiff"][channel] = dict(params=p, objective=v, optimize_s=secs,
                                           cutoff_hz=fc, tvgamma=tvg)
        # polydiff (step_size 1 and the friedrichs kernel fixed: the full default space took
        # 11 min per channel on a 2 s segment)
        p, v, secs = optimize_on_segment(pyopt.optimize, pynumdiff.polydiff, x, dt, tvg, seg1,
                                         {"step_size": 1, "kernel": "friedrichs"})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, dx = pynumdiff.polydiff(x, dt, **p)
            _, ddx = pynumdiff.polydiff(dx, dt, **p)
        peers["polydiff"][channel] = (dx, ddx)
        info["polydiff"][channel] = dict(params=p, objective=v, optimize_s=secs,
                                         cutoff_hz=fc, tvgamma=tvg)
        # rtsdiff (forwardbackward=False: the RTS smoother; 1 s segment)
        p, v, secs = optimize_on_segment(pyopt.optimize, rts_kalman, x, dt, tvg, seg1)
        _, dx, ddx = rts_kalman(x, dt, p["order"], p["log_qr_ratio"], return_acceleration=True)
        peers["rtsdiff"][channel] = (dx, ddx)
        info["rtsdiff"][channel] = dict(params=p, objective=v, optimize_s=secs,
                                        cutoff_hz=fc, tvgamma=tvg)
        print(f"    pynumdiff {channel}: f_c {fc:.2f} Hz, tvgamma {tvg:.3g}", flush=True)
    estimates = {}
    for name, by_channel in peers.items():
        estimates[name] = {"theta_d": by_channel["theta"][0], "theta_dd": by_channel["theta"][1],
                           "psi_d": by_channel["psi"][0], "psi_dd": by_channel["psi"][1]}
    return estimates, info


# --- report ----------------------------------------------------------------------------
def fmt(v):
    return f"{v:.2g}" if v >= 0.1 else f"{v:.2e}".replace("e-0", "e-")


def product_of_rates(s):
    return s["theta_d"] * s["psi_d"]


def analyse(rows):
    """rows: list of dict(label, kind, scores). Picks best causal / offline and the criteria."""
    by_label = {r["label"]: r for r in rows}
    default = next(r for r in rows if r["kind"] == "default")
    causal_fixed = [r for r in rows if r["kind"] == "causal" and not r["label"].startswith("pynumdiff")]
    best_fixed = {k: min(causal_fixed, key=lambda r: r["scores"][k])
                  for k in DERIVATIVES}
    kalman = by_label["pynumdiff causal Kalman"]
    offline = by_label["--mode offline"]
    py_offline = [by_label["pynumdiff savgoldiff"], by_label["pynumdiff polydiff"],
                  by_label["pynumdiff rtsdiff"]]
    py_offline_issue = py_offline[:2]  # the issue's "best offline": savgoldiff / polydiff
    best_py_issue = {k: min(py_offline_issue, key=lambda r: r["scores"][k]) for k in DERIVATIVES}
    best_py = {k: min(py_offline, key=lambda r: r["scores"][k]) for k in DERIVATIVES}
    crit = {}
    crit["default_vs_causal_peer"] = {
        k: dict(default=default["scores"][k], peer=kalman["scores"][k],
                ratio=default["scores"][k] / kalman["scores"][k],
                passed=default["scores"][k] <= 1.1 * kalman["scores"][k]) for k in DERIVATIVES}
    crit["default_vs_best_fixed_hosmid_causal"] = {
        k: dict(default=default["scores"][k], best=best_fixed[k]["scores"][k],
                best_label=best_fixed[k]["label"],
                ratio=default["scores"][k] / best_fixed[k]["scores"][k],
                passed=default["scores"][k] <= 1.1 * best_fixed[k]["scores"][k]) for k in DERIVATIVES}
    crit["offline_vs_pynumdiff_best"] = {
        k: dict(offline=offline["scores"][k], peer=best_py[k]["scores"][k],
                peer_label=best_py[k]["label"],
                ratio=offline["scores"][k] / best_py[k]["scores"][k]) for k in DERIVATIVES}
    crit["offline_vs_pynumdiff_savgoldiff_polydiff"] = {
        k: dict(offline=offline["scores"][k], peer=best_py_issue[k]["scores"][k],
                peer_label=best_py_issue[k]["label"],
                ratio=offline["scores"][k] / best_py_issue[k]["scores"][k]) for k in DERIVATIVES}
    # every causal row competes for "best causal": fixed settings, the default, --order auto,
    # --order best and the causal peer
    causal_all = causal_fixed + [r for r in rows if r["kind"] in ("default", "causal-auto", "best")] + [kalman]
    offline_all = [r for r in rows if r["kind"] == "offline"] + py_offline
    best = {"causal": {k: min(causal_all, key=lambda r: r["scores"][k])["label"] for k in DERIVATIVES},
            "offline": {k: min(offline_all, key=lambda r: r["scores"][k])["label"] for k in DERIVATIVES}}
    return crit, best


def write_report(out_dir, results, meta):
    lines = ["# hosmid differentiate against pynumdiff on independent records", "",
             "Generated by `experiments/peers/compare_differentiators.py` "
             f"(pynumdiff {meta['pynumdiff_commit']}; hosmid {meta['hosmid']}).",
             "Relative RMS error from 1 s after the start to 0.5 s before the end; rates against the "
             "simulated states, accelerations against the smooth-equivalent (mean-torque) truth "
             "(right-limit scores in peers.json). **bold** = best causal / best offline per column.", ""]
    for res in results:
        rec = res["record"]
        crit, best = res["criteria"], res["best"]
        lines += [f"## {rec['name']}: {rec['what']} (seed {rec['seed']})", "",
                  f"hosmid default (auto) chose: {res['default_choice']}; `--order auto` chose: "
                  f"{res['order_auto_choice']}; `--order best` chose: {res['best_choice']}; "
                  f"`--mode offline` chose: {res['offline_choice']}.", "",
                  "| setting | kind | θ̇ | ψ̇ | θ̈ | ψ̈ |", "|---|---|---|---|---|---|"]
        for row in res["rows"]:
            group = row["group"]
            cells = []
            for k in DERIVATIVES:
                cell = fmt(row["scores"][k])
                cells.append(f"**{cell}**" if best[group][k] == row["label"] else cell)
            lines.append(f"| {row['label']} | {row['kind']} | " + " | ".join(cells) + " |")
        lines += ["", "Criteria (issue #16):", ""]
        c = crit["default_vs_causal_peer"]
        lines.append("- default (auto) causal within 10 % of the causal peer (pynumdiff causal Kalman): " +
                     ", ".join(f"{LABELS[k]} {c[k]['ratio']:.2f}× {'pass' if c[k]['passed'] else 'FAIL'}"
                               for k in DERIVATIVES))
        c = crit["default_vs_best_fixed_hosmid_causal"]
        lines.append("- default (auto) causal within 10 % of the best fixed hosmid causal setting: " +
                     ", ".join(f"{LABELS[k]} {c[k]['ratio']:.2f}× ({c[k]['best_label']}) "
                               f"{'pass' if c[k]['passed'] else 'FAIL'}" for k in DERIVATIVES))
        limit = 1.0 if rec["noise"] >= 1e-5 else 1.5
        for key, what in (("offline_vs_pynumdiff_savgoldiff_polydiff", "savgoldiff / polydiff (the issue's)"),
                          ("offline_vs_pynumdiff_best", "savgoldiff / polydiff / rtsdiff")):
            c = crit[key]
            lines.append(f"- `--mode offline` against pynumdiff's best of {what} by the truth "
                         f"(limit {limit}× at {rec['noise']:g} rad, rates): " +
                         ", ".join(f"{LABELS[k]} {c[k]['ratio']:.2f}× ({c[k]['peer_label'].replace('pynumdiff ', '')})"
                                   + (f" {'pass' if c[k]['ratio'] <= limit else 'FAIL'}" if k.endswith("_d") else "")
                                   for k in DERIVATIVES))
        lines += ["", "pynumdiff parameters (optimized on a segment, tvgamma heuristic):", ""]
        for name, by_channel in res["pynumdiff"].items():
            for ch, inf in by_channel.items():
                lines.append(f"- {name} {ch}: f_c {inf['cutoff_hz']:.2f} Hz, tvgamma {inf['tvgamma']:.3g}, "
                             f"{json.dumps(inf['params'])}, optimize {inf['optimize_s']:.0f} s")
        lines.append("")
    with open(os.path.join(out_dir, "peers.md"), "w") as f:
        f.write("\n".join(lines))
    with open(os.path.join(out_dir, "peers.json"), "w") as f:
        json.dump(dict(meta=meta, results=results), f, indent=1, default=str)


def git_head(path):
    try:
        return subprocess.run(["git", "-C", path, "rev-parse", "HEAD"], capture_output=True,
                              text=True).stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--hosmid", default="build/bin/hosmid")
    parser.add_argument("--out", default="results/peers")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--work", default=None, help="records and differentiated CSVs (default OUT/work)")
    args = parser.parse_args()
    import pynumdiff  # fail early with the import error if the peer is not on PYTHONPATH
    work = args.work or os.path.join(args.out, "work")
    os.makedirs(work, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(work, "other.json"), "w") as f:
        json.dump(OTHER_GYROSCOPE, f)
    pynumdiff_dir = os.path.dirname(os.path.dirname(os.path.abspath(pynumdiff.__file__)))
    meta = dict(pynumdiff_commit=git_head(pynumdiff_dir), hosmid=os.path.abspath(args.hosmid),
                hosmid_repo_commit=git_head(os.path.dirname(os.path.abspath(__file__))),
                quick=args.quick, numpy=np.__version__, scipy=scipy.__version__)
    results = []
    for spec in records(args.quick):
        t_start = time.time()
        path = os.path.join(work, f"{spec['name']}.csv")
        params = os.path.join(work, "other.json") if spec["params"] == "other.json" else "paper"
        cmd = [args.hosmid, "simulate", "--output", path, "--params", params,
               "--duration", str(spec["duration"]), "--rate", str(spec["rate"]),
               "--noise", str(spec["noise"]), "--seed", str(spec["seed"]), "--with-states"]
        if spec["x0"]:
            cmd += ["--initial-state", spec["x0"]]
        run(cmd)
        spec = dict(spec, command=" ".join(os.path.basename(c) if c == path else c for c in cmd))
        rec = read_csv(path)
        t = rec["t"]
        window = (t >= t[0] + 1.0) & (t <= t[-1] - 0.5)
        smooth, right = truth(rec, spec["gyro"])
        print(f"record {spec['name']}: {spec['what']}", flush=True)
        rows = []
        default_choice = order_auto_choice = best_choice = offline_choice = None
        for label, kind, flags in hosmid_settings():
            out = os.path.join(work, f"{spec['name']}_d.csv")
            run([args.hosmid, "differentiate", "--input", path, "--output", out] + flags)
            d = read_csv(out)
            with open(out + ".json") as f:
                metadata = json.load(f)
            if kind == "default":
                if "theta_setting" in metadata and "psi_setting" in metadata:
                    default_choice = metadata["theta_setting"] + " / " + metadata["psi_setting"]
                else:  # a binary without per-channel settings in the metadata
                    default_choice = metadata.get("differentiator", metadata.get("name", "unknown"))
            if kind == "causal-auto":
                order_auto_choice = f"levant order {metadata.get('order', '?')}" + \
                    (" (chosen automatically)" if metadata.get("order_chosen_automatically") else "")
            if kind == "best":
                best_choice = metadata.get("best_chosen", metadata.get("name", "unknown"))
                if "theta_setting" in metadata and "psi_setting" in metadata:
                    best_choice += ": " + metadata["theta_setting"] + " / " + metadata["psi_setting"]
            if label == "--mode offline":
                offline_choice = metadata["differentiator"]
            s, r = score({k: d[k] for k in DERIVATIVES}, smooth, right, window)
            rows.append(dict(label=label, kind=kind, flags=" ".join(flags), scores=s,
                             scores_right_limit=r, differentiator=metadata["differentiator"]))
        print(f"  hosmid done ({time.time() - t_start:.0f} s)", flush=True)
        dt = float(np.median(np.diff(t)))
        estimates, info = pynumdiff_peers({"theta": rec["theta"], "psi": rec["psi"]}, dt,
                                          spec["rate"], args.quick, t)
        for name, est in estimates.items():
            s, r = score(est, smooth, right, window)
            kind = "causal" if name == "causal Kalman" else "offline"
            rows.append(dict(label=f"pynumdiff {name}", kind=f"peer {kind}", flags="",
                             scores=s, scores_right_limit=r, differentiator=json.dumps(info[name])))
        for row in rows:  # peers count in the causal / offline groups
            row["group"] = ("causal" if row["kind"] in ("default", "causal-auto", "best", "causal",
                                                        "peer causal")
                            else "offline")
        crit, best = analyse([dict(r, kind=r["kind"].replace("peer ", "")) for r in rows])
        results.append(dict(record={k: v for k, v in spec.items() if k != "gyro"}, rows=rows,
                            default_choice=default_choice, order_auto_choice=order_auto_choice,
                            best_choice=best_choice, offline_choice=offline_choice,
                            criteria=crit, best=best, pynumdiff=info,
                            seconds=time.time() - t_start))
        print(f"  record {spec['name']} done ({time.time() - t_start:.0f} s)", flush=True)
        write_report(args.out, results, meta)
    print(f"wrote {os.path.join(args.out, 'peers.md')} and peers.json")


if __name__ == "__main__":
    main()
