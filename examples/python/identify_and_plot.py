#!/usr/bin/env python3
"""Simulate the paper's gyroscope, identify it back, replay the identified model, plot.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/identify_and_plot.py [--out DIR]

1. simulate a record: the multisine excitation, 1 µrad of noise on the angles;
2. identify it (output-error, the default estimator), as `hosmid identify` would;
3. score the estimate against the truth and the Cramér–Rao bound of this record;
4. replay the identified model under the same torques from its identified x(t0) and
   plot measured against simulated angles and the residuals: DIR/identify_and_plot.png;
5. validate it on a record it was not fitted to (another seed, starting in motion), as
   `hosmid validate` would: fit %, residual tests, verdict.
Run by ctest (python.example.identify_and_plot) when matplotlib is present.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hosmid  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder of the PNG")
    parser.add_argument("--duration", type=float, default=3.0, help="record length, s")
    parser.add_argument("--rate", type=float, default=1000.0, help="sample rate, Hz")
    parser.add_argument("--noise", type=float, default=1e-6, help="angle noise 1σ, rad")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    # 1. The record (the paper's gyroscope, Eq. 35).
    truth = hosmid.paper_parameters()
    record = hosmid.simulate(truth, "multisine", duration=args.duration, rate=args.rate,
                             noise=args.noise, seed=1)

    # 2. Identify: the same call, options and result document as `hosmid identify`.
    result = hosmid.identify(record)
    print(result.report(), end="")

    # 3. Against the truth, in units of the Cramér–Rao bound of this very record.
    bound = hosmid.crlb(truth, record, args.noise)
    print(f"  {'':4} {'truth':>12} {'rel. error':>11} {'error/CRLB':>11}")
    for name in ("h", "Jy", "Jz", "k1", "k2", "k3", "k4"):
        error = result.parameters[name] - truth[name]
        print(f"  {name:4} {truth[name]:12.4e} {error / truth[name]:11.2e} "
              f"{error / bound['standard_deviations'][name]:11.2f}")

    # 4. Replay the identified model (all its parameters, extensions included) under the
    # recorded torques from the identified initial state.
    x0 = result.initial_state
    replay = hosmid.simulate(result, excitation=record,
                             initial_state=[x0["theta"], x0["theta_d"], x0["psi"], x0["psi_d"]])
    residual_theta = record.theta - replay.theta
    residual_psi = record.psi - replay.psi
    rms = np.sqrt(np.mean(np.concatenate([residual_theta, residual_psi]) ** 2))
    print(f"  replay residual RMS {rms:.3e} rad (noise {args.noise:.1e} rad)")

    # 5. Validate on an independent record of the same gyroscope.
    held_out = hosmid.simulate(truth, "multisine", duration=args.duration, rate=args.rate,
                               noise=args.noise, seed=2, initial_state=[1e-3, 0.0, 0.0, 0.0])
    validation = hosmid.validate(result, held_out)
    print(f"  validation on an independent record: {validation['verdict']}, fit "
          f"theta {validation['channels']['theta']['fit_percent']:.3f} %, "
          f"psi {validation['channels']['psi']['fit_percent']:.3f} %; {validation['message']}")

    figure, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for axis, measured, model, name in ((axes[0], record.theta, replay.theta, "θ"),
                                        (axes[1], record.psi, replay.psi, "ψ")):
        axis.plot(record.t, 1e3 * measured, lw=2.5, color="0.75", label=f"measured {name}")
        axis.plot(record.t, 1e3 * model, lw=0.8, color="C0", label=f"identified model {name}")
        axis.set_ylabel(f"{name}, mrad")
        axis.legend(loc="upper left", fontsize=8)
    axes[2].plot(record.t, 1e6 * residual_theta, lw=0.5, label="θ residual")
    axes[2].plot(record.t, 1e6 * residual_psi, lw=0.5, label="ψ residual")
    axes[2].set_ylabel("measured − model, µrad")
    axes[2].set_xlabel("t, s")
    axes[2].legend(loc="upper left", fontsize=8)
    figure.suptitle(f"hosmid.identify ({result.estimator}, {result.status}): "
                    f"{args.duration:g} s at {args.rate:g} Hz, noise {args.noise:g} rad; "
                    f"residual RMS {rms:.2e} rad", fontsize=9)
    figure.tight_layout()
    png = out / "identify_and_plot.png"
    figure.savefig(png, dpi=90)
    print(f"  wrote {png}")
    # The replay must reproduce the record down to its noise.
    if not rms < 3 * args.noise:
        raise SystemExit(f"identify_and_plot: replay residual {rms:.3e} rad exceeds 3× the noise")


if __name__ == "__main__":
    main()
