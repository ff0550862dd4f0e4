"""hosmid: identification of gimbaled gyroscopes (Brown & Shtessel, AIAA 2011-6395).

The library of the `hosmid` program from Python (docs/python.md): recordings as numpy
views, simulate, differentiate, identify, the Cramér–Rao bound. Bad input raises
ValueError with the message the CLI prints; an unusable estimate raises
IdentificationError (a ValueError) with the CLI's one line, the result attached.
"""

import json as _json
import os as _os

from ._hosmid import (  # noqa: F401  (the public API)
    Derivatives,
    Recording,
    crlb,
    default_estimator,
    differentiate,
    differentiators,
    estimator_description,
    estimators,
    paper_parameters,
    read_recording,
    simulate,
)
from . import _hosmid

__all__ = [
    "Derivatives", "Identification", "IdentificationError", "Recording", "crlb",
    "default_estimator", "differentiate", "differentiators", "estimator_description",
    "estimators", "identify", "paper_parameters", "read_recording", "simulate", "validate",
]


# h, Jy, Jz, k1..k4, D, then the extensions in group order: the parameter table's order
# (core/parameter_table.h).
_PARAMETER_ORDER = tuple(_hosmid.parameter_names())


def _canonical(values):
    """`values` (the document's, keys sorted) in the parameters' canonical order."""
    rank = {name: i for i, name in enumerate(_PARAMETER_ORDER)}
    return dict(sorted(values.items(), key=lambda item: (rank.get(item[0], len(rank)), item[0])))


class Identification:
    """The result of identify: the estimate and the result document of `hosmid identify`.

    parameters, standard_errors, crlb, initial_state, diagnostics, model and stages are
    the document's entries as dicts and lists (a number that is not finite is None);
    to_json() is the document as the CLI writes it, report() the CLI's printed summary.
    """

    def __init__(self, native):
        self._native = native
        self.document = _json.loads(native.to_json())

    estimator = property(lambda self: self._native.estimator, doc="The registry name used")
    status = property(lambda self: self._native.status, doc="'success', 'not-converged', …")
    message = property(lambda self: self._native.message, doc="One line: why it stopped")
    usable = property(lambda self: self._native.usable, doc="Usable status, valid parameters")
    records = property(lambda self: self._native.records, doc="The records' names")
    parameters = property(lambda self: _canonical(self.document["parameters"]))
    standard_errors = property(lambda self: _canonical(self.document.get("standard_errors", {})))
    crlb = property(lambda self: _canonical(self.document.get("crlb", {})))
    initial_state = property(lambda self: self.document.get("initial_state"))
    diagnostics = property(lambda self: self.document.get("diagnostics", {}))
    model = property(lambda self: self.document.get("model", {}))
    stages = property(lambda self: self.document.get("stages", []))

    def to_json(self):
        """The result document, byte for byte what `hosmid identify --output` writes."""
        return self._native.to_json()

    def report(self):
        """The summary `hosmid identify` prints: status, parameters, model, residual tests."""
        return self._native.report()

    def failure_message(self):
        """'<input>: <estimator> <status>: <message>', the CLI's line for an unusable estimate."""
        return self._native.failure_message()

    def __repr__(self):
        return f"<hosmid.Identification {self.estimator} {self.status} on {', '.join(self.records)}>"


class IdentificationError(ValueError):
    """An estimate that is not usable (the CLI exits 1): str() is the CLI's one line,
    .result the Identification (its status and message say why)."""

    def __init__(self, result):
        super().__init__(result.failure_message())
        self.result = result


def _config_columns(config):
    """The "columns" key of identify's config (a dict, JSON text or a JSON file's path), or None."""
    if config is None:
        return None
    if isinstance(config, dict):
        return config.get("columns")
    text = str(config)
    if "{" not in text:
        with open(text, encoding="utf-8") as f:
            text = f.read()
    try:
        document = _json.loads(text)
    except ValueError:
        return None  # the native reader names the problem
    return document.get("columns") if isinstance(document, dict) else None


def identify(recordings, estimator=None, *, config=None, model=None, segments=None, noise_model=None, fix=None,
             bound=None, names=None, columns=None, rotor_inertia=None, check=True, verbose=False, **differentiator):
    """Identifies the gyroscope as `hosmid identify` does (estimators/identify.h).

    recordings: a Recording, a CSV's path, or a list of them (one gyroscope); paths are
    read with read_recording(path, columns=columns), columns defaulting to the config's
    "columns" (the CLI's --columns over its --config). rotor_inertia (kg·m²): h = J Ω
    fixed from the records' rotor column, their spin-up left out (--rotor-inertia).
    The time axis of each record is arranged as the CLI does (rounded stamps, missed
    samples, gaps: docs/conventions.md §5, "Time stamps"). estimator: a name of
    estimators() (default default_estimator()). config: the --config options as a dict,
    JSON text or a file's path. segments ("auto", "off" or seconds: multiple shooting,
    the CLI's --segments). noise_model ("auto", "output" or "process": the residuals,
    the CLI's --noise-model). model ("auto", "nominal", "offsets,bias,…"), fix
    ({name: value} or "NAME=VALUE") and bound ({name: (lo, hi)} or "NAME=LO:HI") are
    --model, --fix and --bound. Other keywords are differentiator options (see
    differentiate) over identify's default, mode offline (differentiator= or order= without
    mode= selects that differentiator, forward–backward for levant/filtering). names: the
    records' names in messages and the result (default: the CSV's path, else "record i").
    verbose: the solvers' own output on stderr during the call, as `hosmid identify
    --verbose` (Ceres' progress and report, its glog warnings); quiet by default.

    Raises ValueError on bad input; with check=True (the CLI's behaviour) an unusable
    estimate raises IdentificationError, with check=False it is returned (see .usable).
    A record that cannot support the model (status 'insufficient-data') is returned
    either way, unusable, as the CLI writes its result and exits 0.
    """
    single = isinstance(recordings, (Recording, str, _os.PathLike))
    given = [recordings] if single else list(recordings)
    paths = [r for r in given if not isinstance(r, Recording)]
    if columns is not None and not paths:
        raise ValueError("columns applies to records given as paths (read_recording(path, columns=…) reads one)")
    if columns is None and paths:
        columns = _config_columns(config)
    records = [r if isinstance(r, Recording) else read_recording(_os.fspath(r), columns=columns) for r in given]
    if names is None:
        sources = [r.source for r in records]
        names = [s or f"record {i + 1}" for i, s in enumerate(sources)] if any(sources) else []
    native = _hosmid._identify(records, list(names), estimator or "", config, model or "",
                               "" if segments is None else str(segments), noise_model or "", fix, bound, differentiator, bool(verbose),
                               None if rotor_inertia is None else float(rotor_inertia))
    result = Identification(native)
    # insufficient-data is an answer, not an error (the CLI exits 0 and writes the result).
    if check and not result.usable and result.status != "insufficient-data":
        raise IdentificationError(result)
    return result


def validate(params, recording, *, significance=0.01, max_lag=25, horizon=0.0, verbose=False):
    """Validates a model on a record as `hosmid validate` does (estimators/validation.h):
    simulated under the record's torques with only its initial state (and offsets, when
    the model has them) fitted. params: an Identification, a parameters dict, JSON text,
    a file's path or "paper". horizon (s, the CLI's --horizon): windows of that length,
    each simulated from a state fitted to its first quarter (0: the whole record).
    Returns the validation document as a dict (verdict, message, channels, tests, initial_state, …) with "traces": t and the measured and
    simulated theta, psi as numpy arrays. verbose: the solvers' own output on stderr
    during the call, as `hosmid validate --verbose`. Raises ValueError on bad input."""
    text, traces = _hosmid._validate(params, recording, recording.source or "", float(significance),
                                     int(max_lag), float(horizon), bool(verbose))
    document = _json.loads(text)
    del document["params"]
    document["traces"] = traces
    return document


def _recording_to_dataframe(self):
    """The five columns (copies) and the extra ones (text) as a pandas DataFrame."""
    import pandas as pd
    columns = {"t": self.t, "theta": self.theta, "psi": self.psi,
               "tau1": self.tau1, "tau2": self.tau2}
    columns.update(self.extra)
    return pd.DataFrame(columns)


def _derivatives_to_dataframe(self):
    """t, theta, theta_d, theta_dd, psi, psi_d, psi_dd (`hosmid differentiate`'s columns)."""
    import pandas as pd
    return pd.DataFrame({name: getattr(self, name) for name in
                         ("t", "theta", "theta_d", "theta_dd", "psi", "psi_d", "psi_dd")})


Recording.to_dataframe = _recording_to_dataframe
Derivatives.to_dataframe = _derivatives_to_dataframe
