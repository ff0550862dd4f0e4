"""hosmid.Recording: numpy views, CSV and pandas round trips, the CLI's messages."""

import numpy as np
import pytest

import hosmid

COLUMNS = ("t", "theta", "psi", "tau1", "tau2")


def small_recording(n=50):
    t = np.arange(n) * 1e-3
    return hosmid.Recording(t, 1e-3 * np.sin(t), 2e-3 * np.cos(t), 1e-3 + 0 * t, -1e-3 + t * 0)


def test_columns_are_views_on_the_record():
    r = small_recording()
    assert len(r) == 50 and r.sample_time_s == pytest.approx(1e-3)
    theta = r.theta
    assert theta.base is r  # the record owns the memory: no copy
    assert np.shares_memory(theta, r.theta)
    theta[3] = 0.25  # an edit in place is an edit of the record
    assert r.theta[3] == 0.25
    del r
    assert theta[3] == 0.25  # the view keeps the record alive


def test_constructor_checks_like_the_csv_reader():
    t = np.arange(10) * 1e-3
    with pytest.raises(ValueError, match="^recording columns t, theta, psi, tau1, tau2 differ in length$"):
        hosmid.Recording(t, t[:9], t, t, t)
    with pytest.raises(ValueError, match="^column 'theta' must be one-dimensional, got 2 dimensions$"):
        hosmid.Recording(t, np.zeros((10, 2)), t, t, t)
    bad = t.copy()
    bad[4] = bad[3]
    with pytest.raises(ValueError, match="row 5"):
        hosmid.Recording(bad, t, t, t, t)


def test_csv_round_trip_is_exact(tmp_path):
    r = small_recording()
    path = tmp_path / "r.csv"
    r.write(str(path))
    back = hosmid.read_recording(str(path))
    assert back.source == str(path)
    for c in COLUMNS:
        np.testing.assert_array_equal(getattr(back, c), getattr(r, c))


def test_extra_columns_are_kept(tmp_path):
    path = tmp_path / "extra.csv"
    path.write_text("t,theta,psi,tau1,tau2,note\n0,0,0,1e-3,0,a\n0.001,0,0,1e-3,0,b\n0.002,0,0,1e-3,0,c\n")
    r = hosmid.read_recording(str(path))
    assert r.extra == {"note": ["a", "b", "c"]}
    r.write(str(tmp_path / "copy.csv"))
    assert hosmid.read_recording(str(tmp_path / "copy.csv")).extra == {"note": ["a", "b", "c"]}


def test_missing_column_message_is_the_clis(tmp_path, cli):
    path = tmp_path / "no_psi.csv"
    path.write_text("t,theta,tau1,tau2\n0,0,1e-3,0\n0.001,0,1e-3,0\n")
    with pytest.raises(ValueError) as error:
        hosmid.read_recording(str(path))
    assert str(error.value) == f"{path}: missing column 'psi' (the header is 't,theta,tau1,tau2')"
    run = cli("identify", "--input", path, "--output", tmp_path / "out.json")
    assert run.returncode == 1
    assert run.stderr == f"hosmid: {error.value}\n"


def test_pandas_round_trip():
    pd = pytest.importorskip("pandas")
    r = small_recording()
    frame = r.to_dataframe()
    assert list(frame.columns) == list(COLUMNS)
    back = hosmid.Recording(frame)
    for c in COLUMNS:
        np.testing.assert_array_equal(getattr(back, c), getattr(r, c))
    frame["note"] = [f"n{i}" for i in range(len(frame))]
    assert hosmid.Recording(frame).extra["note"][:2] == ["n0", "n1"]
    with pytest.raises(ValueError, match="^missing column 'psi'$"):
        hosmid.Recording(frame.drop(columns=["psi"]))
    # A dict of columns works as well.
    back = hosmid.Recording({c: getattr(r, c) for c in COLUMNS})
    np.testing.assert_array_equal(back.tau2, r.tau2)
    assert isinstance(frame, pd.DataFrame)
