"""hosmid.identify against `hosmid identify` on the same record: the same estimates (to
1e-12 relative), the same document, the same errors."""

import json

import pytest

import hosmid


def without_wall_times(value):
    """The document without its timings (…_time_s but the sample time: the only entries
    two runs may differ in)."""
    if isinstance(value, dict):
        return {k: without_wall_times(v) for k, v in value.items()
                if not k.endswith("_time_s") or k == "sample_time_s"}
    if isinstance(value, list):
        return [without_wall_times(v) for v in value]
    return value


def assert_close(a, b, rel=1e-12):
    assert a.keys() == b.keys()
    for name in a:
        assert a[name] == pytest.approx(b[name], rel=rel, abs=0), name


def cli_identify(cli, tmp_path, record, *args):
    out = tmp_path / "result.json"
    run = cli("identify", "--input", record, "--output", out, *args)
    assert run.returncode == 0, run.stderr
    return json.loads(out.read_text())


@pytest.mark.parametrize("estimator", [None, "eq11"])
def test_same_estimates_and_document_as_the_cli(cli, tmp_path, record_csv, estimator):
    args = ["--estimator", estimator] if estimator else []
    expected = cli_identify(cli, tmp_path, record_csv, *args)
    result = hosmid.identify(hosmid.read_recording(str(record_csv)), estimator)
    assert result.usable and result.status == expected["status"]
    assert result.estimator == (estimator or hosmid.default_estimator())
    assert_close(result.parameters, expected["parameters"])
    assert_close(result.standard_errors, expected["standard_errors"])
    if "crlb" in expected:
        assert_close(result.crlb, expected["crlb"])
    assert without_wall_times(json.loads(result.to_json())) == without_wall_times(expected)
    assert result.diagnostics["samples"] == 3001
    assert result.report().startswith(f"{result.estimator}: {result.status}")


def test_config_model_fix_and_differentiator_map_to_the_cli_flags(cli, tmp_path, record_csv):
    config = {"separated": {"regressors": "linear"}}
    config_file = tmp_path / "config.json"
    config_file.write_text(json.dumps(config))
    expected = cli_identify(cli, tmp_path, record_csv, "--estimator", "separated", "--config", config_file,
                            "--order", 5, "--mode", "causal")
    record = hosmid.read_recording(str(record_csv))
    for given in (config, json.dumps(config), str(config_file)):
        result = hosmid.identify(record, "separated", config=given, order=5, mode="causal")
        assert_close(result.parameters, expected["parameters"])
        assert result.document["estimator_options"] == expected["estimator_options"]
        assert result.document["differentiator"] == expected["differentiator"]


@pytest.mark.parametrize("flags", [(), ("--order", 4), ("--differentiator", "savitzky-golay"),
                                   ("--differentiator", "rts-smoother", "--mode", "offline")])
def test_default_differentiator_and_explicit_choices_are_the_clis(cli, tmp_path, record_csv, flags):
    """Mode offline by default; a differentiator or an order without a mode selects it."""
    expected = cli_identify(cli, tmp_path, record_csv, "--estimator", "separated", *flags)
    keywords = {flags[i].lstrip("-"): flags[i + 1] for i in range(0, len(flags), 2)}
    result = hosmid.identify(hosmid.read_recording(str(record_csv)), "separated", **keywords)
    assert result.document["differentiator"] == expected["differentiator"]
    assert_close(result.parameters, expected["parameters"])
    offline = "offline: " in expected["differentiator"]
    assert offline == (not flags or "--mode" in flags)
    if flags and flags[0] == "--order":
        assert "levant order 4 taylor forward-backward" in expected["differentiator"]


def test_fix_and_bound_are_the_cli_flags(cli, tmp_path, record_csv):
    expected = cli_identify(cli, tmp_path, record_csv, "--fix", "k1=0.004", "--bound", "h=0.3:0.6")
    result = hosmid.identify(hosmid.read_recording(str(record_csv)), fix={"k1": 0.004}, bound={"h": (0.3, 0.6)})
    assert result.parameters["k1"] == 0.004
    assert_close(result.parameters, expected["parameters"])
    assert result.document["estimator_options"] == expected["estimator_options"]
    # The CLI's own text forms go to the CLI's parser: the same request.
    texts = hosmid.identify(hosmid.read_recording(str(record_csv)), fix="k1=0.004", bound=["h=0.3:0.6"])
    assert texts.parameters == result.parameters
    with pytest.raises(ValueError, match="expected NAME=VALUE"):
        hosmid.identify(hosmid.read_recording(str(record_csv)), fix="k1")
    with pytest.raises(ValueError, match="must be a number"):
        hosmid.identify(hosmid.read_recording(str(record_csv)), fix={"k1": "x"})


def test_a_list_of_one_record_is_the_record(record_csv):
    record = hosmid.read_recording(str(record_csv))
    one = hosmid.identify(record, "eq11")
    listed = hosmid.identify([record], "eq11")
    assert listed.parameters == one.parameters
    assert listed.records == [str(record_csv)]
    named = hosmid.identify(hosmid.Recording(record.to_dataframe()), "eq11")
    assert named.records == ["record 1"] and named.parameters == one.parameters


def test_two_records_are_fitted_together(cli, tmp_path):
    first = hosmid.simulate(duration=3.0, rate=1000.0, noise=1e-6, seed=1)
    second = hosmid.simulate(duration=3.0, rate=1000.0, noise=1e-6, seed=2,
                             initial_state=[1e-3, 0.0, 0.0, 0.0])
    result = hosmid.identify([first, second], names=["a", "b"])
    assert result.usable and result.records == ["a", "b"]
    truth = hosmid.paper_parameters()
    assert result.parameters["h"] == pytest.approx(truth["h"], rel=1e-3)
    # The same joint estimate as the CLI's with two --input.
    first.write(str(tmp_path / "a.csv"))
    second.write(str(tmp_path / "b.csv"))
    run = cli("identify", "--input", tmp_path / "a.csv", "--input", tmp_path / "b.csv", "--output",
              tmp_path / "ab.json")
    assert run.returncode == 0, run.stderr
    document = json.loads((tmp_path / "ab.json").read_text())
    assert [r["input"] for r in document["records"]] == [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    for name, value in document["parameters"].items():
        assert result.parameters[name] == pytest.approx(value, rel=1e-12)


def test_segments_and_noise_model_are_the_cli_flags(cli, tmp_path, record_csv):
    expected = cli_identify(cli, tmp_path, record_csv, "--noise-model", "process", "--segments", "off",
                            "--model", "nominal")
    result = hosmid.identify(hosmid.read_recording(str(record_csv)), noise_model="process", segments="off",
                             model="nominal")
    assert result.document["model"]["noise_model"] == expected["model"]["noise_model"] == "process"
    assert_close(result.parameters, expected["parameters"])
    with pytest.raises(ValueError, match="noise_model"):
        hosmid.identify(hosmid.read_recording(str(record_csv)), noise_model="white")


def test_errors_are_the_clis(cli, tmp_path, record_csv):
    record = hosmid.read_recording(str(record_csv))
    run = cli("identify", "--input", record_csv, "--output", tmp_path / "x.json", "--estimator", "nope")
    assert run.returncode == 1
    with pytest.raises(ValueError) as error:
        hosmid.identify(record, "nope")
    assert run.stderr == f"hosmid: {error.value}\n"

    run = cli("identify", "--input", record_csv, "--output", tmp_path / "x.json", "--config",
              tmp_path / "missing.json")
    with pytest.raises(ValueError) as error:
        hosmid.identify(record, config=str(tmp_path / "missing.json"))
    assert run.stderr == f"hosmid: {error.value}\n"

    with pytest.raises(ValueError, match="unknown key"):
        hosmid.identify(record, config={"separated": {"regresors": "linear"}})
    with pytest.raises(ValueError, match="^unknown option 'ordre'"):
        hosmid.identify(record, ordre=4)
    with pytest.raises(ValueError):
        hosmid.identify(record, fix={"nope": 1.0})


def test_unusable_estimate_raises_with_the_clis_line(cli, tmp_path):
    # Torques on one sample only: the equation-error regressors are singular.
    r = hosmid.simulate(duration=3.0, rate=1000.0)
    tau1, tau2 = r.tau1, r.tau2
    tau1[:] = 0.0
    tau2[:] = 0.0
    tau1[1500] = 1e-3
    path = tmp_path / "impulse.csv"
    r.write(str(path))
    record = hosmid.read_recording(str(path))
    result = hosmid.identify(record, "eq9", check=False)
    assert not result.usable
    run = cli("identify", "--input", path, "--output", tmp_path / "x.json", "--estimator", "eq9")
    assert run.returncode == 1
    assert run.stderr == f"hosmid: {result.failure_message()}\n"
    with pytest.raises(hosmid.IdentificationError) as error:
        hosmid.identify(record, "eq9")
    assert str(error.value) == result.failure_message()
    assert isinstance(error.value, ValueError) and not error.value.result.usable


def test_validate_is_the_clis(cli, tmp_path):
    fitted = hosmid.simulate(duration=3.0, rate=1000.0, noise=1e-6, seed=1)
    held_out = hosmid.simulate(duration=2.0, rate=1000.0, noise=1e-6, seed=2,
                               initial_state=[1e-3, 0.0, 0.0, 0.0])
    result = hosmid.identify(fitted)
    validation = hosmid.validate(result, held_out)
    assert validation["verdict"] == "consistent", validation["message"]
    assert validation["channels"]["theta"]["fit_percent"] > 99.9
    assert validation["traces"]["theta_simulated"].shape == held_out.theta.shape
    # The same document as `hosmid validate` on the same files.
    (tmp_path / "fit.json").write_text(result.to_json())
    held_out.write(str(tmp_path / "held_out.csv"))
    run = cli("validate", "--params", tmp_path / "fit.json", "--input", tmp_path / "held_out.csv",
              "--output", tmp_path / "validation.json")
    assert run.returncode == 0, run.stderr
    document = json.loads((tmp_path / "validation.json").read_text())
    assert document["verdict"] == validation["verdict"]
    for channel in ("theta", "psi"):
        for key in ("fit_percent", "residual_rms_rad", "noise_sigma_rad"):
            assert validation["channels"][channel][key] == pytest.approx(document["channels"][channel][key],
                                                                         rel=1e-12)
    # A wrong model is a mismatch that names the failing test.
    wrong = dict(result.parameters)
    wrong["k4"] *= 1.05
    assert hosmid.validate(wrong, held_out)["verdict"] == "mismatch"
    with pytest.raises(ValueError):
        hosmid.validate({"h": 0.44}, held_out)
