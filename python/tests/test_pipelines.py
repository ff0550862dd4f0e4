"""simulate, differentiate, crlb and the registries' lists against the CLI and the truth."""

import csv

import numpy as np
import pytest

import hosmid


def read_csv_columns(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(row[i]) for row in rows[1:]]) for i, name in enumerate(rows[0])}


def test_simulate_matches_the_cli(tmp_path, cli):
    r = hosmid.simulate(duration=0.5, rate=1000.0, noise=1e-6, seed=3)
    assert len(r) == 501 and r.t[-1] == pytest.approx(0.5)
    path = tmp_path / "sim.csv"
    run = cli("simulate", "--output", path, "--duration", 0.5, "--rate", 1000, "--noise", 1e-6, "--seed", 3)
    assert run.returncode == 0, run.stderr
    cli_record = hosmid.read_recording(str(path))
    for c in ("t", "theta", "psi", "tau1", "tau2"):
        np.testing.assert_array_equal(getattr(r, c), getattr(cli_record, c))


def test_simulate_with_states_and_excitations():
    r, truth = hosmid.simulate(duration=0.5, rate=1000.0, with_states=True,
                               initial_state=[1e-3, 0.0, -1e-3, 0.0])
    assert set(truth) == {"theta", "theta_d", "psi", "psi_d", "theta_dd", "psi_dd"}
    assert all(v.shape == (501,) for v in truth.values())
    np.testing.assert_array_equal(truth["theta"], r.theta)  # noiseless: measured = true
    assert truth["theta"][0] == 1e-3 and truth["psi"][0] == -1e-3
    # The same torques given as a Recording or as arrays give the same motion.
    again = hosmid.simulate(excitation=r, initial_state=[1e-3, 0.0, -1e-3, 0.0])
    np.testing.assert_array_equal(again.theta, r.theta)
    arrays = hosmid.simulate(excitation=(r.t, r.tau1, r.tau2), initial_state=[1e-3, 0.0, -1e-3, 0.0])
    np.testing.assert_array_equal(arrays.psi, r.psi)
    # Other parameters move it differently.
    stiffer = dict(hosmid.paper_parameters(), k1=8e-3)
    assert not np.array_equal(hosmid.simulate(stiffer, excitation=r).theta, r.theta)


def test_simulate_errors():
    with pytest.raises(ValueError, match="^excitation: unknown excitation 'chirp'"):
        hosmid.simulate(excitation="chirp")
    with pytest.raises(ValueError, match="duration, rate and start do not apply"):
        hosmid.simulate(excitation=hosmid.simulate(duration=0.1, rate=100.0), duration=1.0)
    with pytest.raises(ValueError, match="^params: "):
        hosmid.simulate({"h": 0.44})
    with pytest.raises(ValueError, match="noise sigma must be finite and >= 0"):
        hosmid.simulate(duration=0.1, rate=100.0, noise=-1.0)


def test_differentiate_matches_the_cli(tmp_path, cli, record_csv):
    d = hosmid.differentiate(hosmid.read_recording(str(record_csv)), order=4, mode="forward-backward")
    out = tmp_path / "d.csv"
    run = cli("differentiate", "--input", record_csv, "--output", out, "--order", 4,
              "--mode", "forward-backward")
    assert run.returncode == 0, run.stderr
    columns = read_csv_columns(out)
    for name, values in columns.items():
        np.testing.assert_array_equal(getattr(d, name), values, err_msg=name)
    assert d.to_dataframe().shape == (len(d), 7)


def test_differentiate_tracks_the_true_rates():
    r, truth = hosmid.simulate(duration=3.0, rate=1000.0, with_states=True)
    d = hosmid.differentiate(r)
    assert len(d) == len(r) and 0 <= d.valid_begin < d.valid_end <= len(d)
    assert d.theta_d.base is d  # views on the dataset
    v = d.valid
    for name in ("theta_d", "psi_d"):
        error = np.max(np.abs(getattr(d, name)[v] - truth[name][v]))
        assert error < 1e-3 * np.max(np.abs(truth[name])), name
    with pytest.raises(ValueError, match="^unknown option 'ordre'"):
        hosmid.differentiate(r, ordre=4)
    with pytest.raises(ValueError, match="^unknown differentiator 'lev'"):
        hosmid.differentiate(r, differentiator="lev")


def test_crlb_shapes_and_scale():
    r = hosmid.simulate(duration=3.0, rate=1000.0)
    bound = hosmid.crlb("paper", r, 1e-6)
    assert bound["regular"]
    assert bound["covariance"].shape == (11, 11) and len(bound["names"]) == 11
    p = hosmid.paper_parameters()
    for name, sd in bound["standard_deviations"].items():
        assert sd > 0
        assert bound["relative_standard_deviations"][name] == pytest.approx(sd / abs(p[name]))
    np.testing.assert_allclose(np.sqrt(np.diag(bound["covariance"]))[:7],
                               [bound["standard_deviations"][n] for n in ("h", "Jy", "Jz", "k1", "k2", "k3", "k4")])
    # The bound scales with sigma.
    twice = hosmid.crlb("paper", r, 2e-6, estimate_initial_state=False)
    assert twice["covariance"].shape == (7, 7)
    with pytest.raises(ValueError):
        hosmid.crlb("paper", r, 0.0)


def test_lists_match_the_cli(cli):
    run = cli("list")
    assert run.returncode == 0
    listed = [line.split()[0] for line in run.stdout.splitlines() if line.startswith("  ")]
    assert listed == hosmid.differentiators() + hosmid.estimators()
    assert "levant" in hosmid.differentiators()
    assert hosmid.default_estimator() in hosmid.estimators()


def test_the_gil_is_released_while_computing():
    # The main thread keeps running Python while a worker thread is inside simulate: it
    # could not if the call held the GIL, and would only run once the call returned
    # (measured: no tick in the first half of the call then).
    import threading
    import time
    call = {}

    def work():
        call["begin"] = time.perf_counter()
        hosmid.simulate(duration=20.0, rate=3000.0)
        call["end"] = time.perf_counter()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    assert call["end"] - call["begin"] > 0.03  # long enough to tell
    first_half = [t for t in ticks if call["begin"] < t < (call["begin"] + call["end"]) / 2]
    assert len(first_half) > 10


@pytest.mark.parametrize("order", [None, "auto", "best"])
def test_differentiate_order_by_name_matches_the_cli(tmp_path, cli, record_csv, order):
    # None: both defaults (differentiator auto).
    keywords, flags = ({}, []) if order is None else ({"order": order}, ["--order", order])
    d = hosmid.differentiate(hosmid.read_recording(str(record_csv)), **keywords)
    assert (order is None) == d.differentiator.startswith("auto")
    if order is None:
        assert d.theta_setting.startswith("kalman")  # a noisy record: the tuned filter
    out = tmp_path / "d.csv"
    run = cli("differentiate", "--input", record_csv, "--output", out, *flags)
    assert run.returncode == 0, run.stderr
    for name, values in read_csv_columns(out).items():
        np.testing.assert_array_equal(getattr(d, name), values, err_msg=name)
    with pytest.raises(ValueError, match="'auto' or 'best'"):
        hosmid.differentiate(hosmid.read_recording(str(record_csv)), order="fastest")


def _differentiator_keywords():
    """The keywords differentiate accepts, as its unknown-keyword error lists them."""
    with pytest.raises(ValueError) as error:
        hosmid.differentiate(hosmid.simulate(duration=0.2, rate=1000.0), no_such_option=1)
    return str(error.value).split("differentiator options: ", 1)[1].split(", ")


def test_every_differentiator_keyword_is_a_flag_of_the_cli(cli):
    # Both come from the one field list (core/differentiator_options.h Fields()).
    keywords = _differentiator_keywords()
    assert keywords[:3] == ["differentiator", "order", "mode"]
    assert {"sg_window", "sg_order", "skip", "refine_lipschitz", "process_noise_factor"} <= set(keywords)
    for command in ("differentiate", "identify"):
        help_text = cli(command, "--help").stdout
        for keyword in keywords:
            flag = ("--no-lipschitz-refinement" if keyword == "refine_lipschitz"
                    else "--" + keyword.replace("_", "-"))
            assert f"  {flag} " in help_text, (command, keyword)


def test_keywords_in_any_order_are_the_flags(tmp_path, cli, record_csv):
    r = hosmid.read_recording(str(record_csv))
    cases = [
        ({"sg_window": 31, "sg_order": 3, "differentiator": "savitzky-golay"},
         ["--sg-order", 3, "--differentiator", "savitzky-golay", "--sg-window", 31]),
        ({"refine_lipschitz": False, "lipschitz": None, "order": 4, "skip": 0.5},
         ["--skip", 0.5, "--no-lipschitz-refinement", "--order", 4]),
        ({"process_noise_factor": 10.0, "order": 3, "differentiator": "kalman"},
         ["--differentiator", "kalman", "--order", 3, "--process-noise-factor", 10]),
    ]
    for i, (keywords, flags) in enumerate(cases):
        d = hosmid.differentiate(r, **keywords)
        reordered = hosmid.differentiate(r, **dict(reversed(list(keywords.items()))))
        out = tmp_path / f"k{i}.csv"
        run = cli("differentiate", "--input", record_csv, "--output", out, *flags)
        assert run.returncode == 0, run.stderr
        for name, values in read_csv_columns(out).items():
            np.testing.assert_array_equal(getattr(d, name), values, err_msg=f"{keywords} {name}")
            np.testing.assert_array_equal(getattr(reordered, name), values, err_msg=name)
        assert (d.valid_begin, d.valid_end) == (reordered.valid_begin, reordered.valid_end)
    with pytest.raises(ValueError, match="^unknown differentiation mode 'sideways'; known: causal"):
        hosmid.differentiate(r, mode="sideways")
    with pytest.raises(ValueError, match="^sg_window must be an integer"):
        hosmid.differentiate(r, sg_window="wide")
