// hosmid.Recording, read_recording, Derivatives and differentiate (docs/python.md).

#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <pybind11/stl.h>

#include "core/differentiate_recording.h"
#include "core/differentiated_dataset.h"
#include "python/bindings.h"

namespace hosmid::python {
namespace {

// The required columns, in the CSV's order (core/recording.h).
struct RecordingColumn {
  const char* name;
  std::vector<double> Recording::*values;
  const char* doc;
};
constexpr std::array<RecordingColumn, 5> kColumns = {{
    {"t", &Recording::t, "Sample times, s (a view)"},
    {"theta", &Recording::theta, "Pitch angle, rad (a view)"},
    {"psi", &Recording::psi, "Yaw angle, rad (a view)"},
    {"tau1", &Recording::tau1, "Pitch torque, N·m, held from each sample (a view)"},
    {"tau2", &Recording::tau2, "Yaw torque, N·m, held from each sample (a view)"},
}};

std::vector<double>& Column(Recording& r, std::size_t c) { return r.*kColumns[c].values; }

PyRecording FromArrays(py::handle t, py::handle theta, py::handle psi, py::handle tau1,
                       py::handle tau2) {
  const py::handle given[5] = {t, theta, psi, tau1, tau2};
  PyRecording out;
  for (std::size_t c = 0; c < kColumns.size(); ++c) {
    Column(out.recording, c) = VectorFromPython(given[c], fmt::format("column '{}'", kColumns[c].name));
  }
  out.recording.Validate();
  return out;
}

// From a pandas DataFrame or a mapping of columns: the five required ones (the CSV
// reader's "missing column 'psi'" otherwise) and any others kept as text, like the CSV.
PyRecording FromFrame(py::handle frame) {
  const py::object names = py::hasattr(frame, "columns") ? frame.attr("columns")
                                                         : py::reinterpret_borrow<py::object>(frame);
  if (!py::hasattr(frame, "__getitem__")) {
    throw std::invalid_argument("Recording: expected a DataFrame, a mapping of columns or five arrays");
  }
  PyRecording out;
  for (std::size_t c = 0; c < kColumns.size(); ++c) {
    const char* name = kColumns[c].name;
    if (!names.contains(name)) throw std::invalid_argument(fmt::format("missing column '{}'", name));
    py::object values = frame[name];
    if (py::hasattr(values, "to_numpy")) values = values.attr("to_numpy")();
    Column(out.recording, c) = VectorFromPython(values, fmt::format("column '{}'", name));
  }
  for (const py::handle name : names) {
    const std::string text = py::str(name).cast<std::string>();
    if (std::any_of(kColumns.begin(), kColumns.end(), [&](const RecordingColumn& c) { return text == c.name; })) {
      continue;
    }
    ExtraColumn column{text, {}};
    for (const py::handle cell : py::iter(frame[name])) column.cells.push_back(py::str(cell).cast<std::string>());
    out.recording.extra.push_back(std::move(column));
  }
  out.recording.Validate();
  return out;
}

// The per-sample series of a DifferentiatedDataset that Derivatives shows: a vector of
// doubles, or component `index` of a vector of fixed-size Eigen vectors (θ̇ = x[k][1]).
struct DatasetColumn {
  const char* name;
  std::vector<double> DifferentiatedDataset::*values;     // or nullptr
  std::vector<State4d> DifferentiatedDataset::*states;    // or nullptr
  std::vector<Eigen::Vector2d> DifferentiatedDataset::*pairs;  // or nullptr
  int index;
  const char* doc;
};
using D = DifferentiatedDataset;
constexpr std::array<DatasetColumn, 11> kDatasetColumns = {{
    {"t", &D::t, nullptr, nullptr, 0, "Sample times, s"},
    {"theta", nullptr, &D::x, nullptr, 0, "Estimated θ, rad"},
    {"theta_d", nullptr, &D::x, nullptr, 1, "Estimated θ̇, rad/s"},
    {"psi", nullptr, &D::x, nullptr, 2, "Estimated ψ, rad"},
    {"psi_d", nullptr, &D::x, nullptr, 3, "Estimated ψ̇, rad/s"},
    {"theta_dd", nullptr, nullptr, &D::acceleration, 0, "Estimated θ̈, rad/s²"},
    {"psi_dd", nullptr, nullptr, &D::acceleration, 1, "Estimated ψ̈, rad/s²"},
    {"tau1", nullptr, nullptr, &D::torque, 0, "τ1 held from each sample, N·m"},
    {"tau2", nullptr, nullptr, &D::torque, 1, "τ2 held from each sample, N·m"},
    {"theta_measured", &D::theta_measured, nullptr, nullptr, 0, "The recorded θ, rad"},
    {"psi_measured", &D::psi_measured, nullptr, nullptr, 0, "The recorded ψ, rad"},
}};

// Component i of each fixed-size Eigen vector of `v`, a view owned by `owner`.
template <typename Vector>
py::array ComponentView(const std::vector<Vector>& v, int i, py::handle owner) {
  static_assert(sizeof(Vector) == Vector::SizeAtCompileTime * sizeof(double),
                "Eigen vectors stored without padding");
  return View(v.empty() ? nullptr : v.front().data() + i, v.size(), sizeof(Vector), owner);
}

py::array DatasetView(const DatasetColumn& c, py::object self) {
  const DifferentiatedDataset& d = self.cast<const DifferentiatedDataset&>();
  if (c.states != nullptr) return ComponentView(d.*c.states, c.index, self);
  if (c.pairs != nullptr) return ComponentView(d.*c.pairs, c.index, self);
  return View((d.*c.values).data(), d.size(), sizeof(double), self);
}

}  // namespace

void BindRecording(py::module_& m) {
  py::class_<PyRecording> recording_class(m, "Recording", R"doc(
A record: t (s, as logged), theta, psi (rad), tau1, tau2 (N·m; torque k held over
[t_k, t_k+1)). Recording(t, theta, psi, tau1, tau2) copies five arrays;
Recording(frame) takes a pandas DataFrame (or a dict) with those columns, other columns
kept as text. The columns are numpy views on the record's memory: edit them in place
(r.theta[:] += noise); their length is fixed. Checked like a CSV (ValueError naming the
problem and the row).)doc");
  for (const RecordingColumn& c : kColumns) {
    recording_class.def_property_readonly(c.name, [&c](py::object self) {
      Recording& r = self.cast<PyRecording&>().recording;
      return View((r.*c.values).data(), r.size(), sizeof(double), self);
    }, c.doc);
  }
  recording_class
      .def(py::init(&FromArrays), py::arg("t"), py::arg("theta"), py::arg("psi"), py::arg("tau1"),
           py::arg("tau2"))
      .def(py::init(&FromFrame), py::arg("frame"))
      .def_property_readonly("rotor_speed_rad_s", [](py::object self) {
        Recording& r = self.cast<PyRecording&>().recording;
        if (r.rotor_speed_rad_s.empty()) return py::array(py::array_t<double>(0));
        return View(r.rotor_speed_rad_s.data(), r.rotor_speed_rad_s.size(), sizeof(double), self);
      }, "The rotor's speed, rad/s, when the column map names a rotor column; empty otherwise (a view)")
      .def_property_readonly("extra", [](const PyRecording& r) {
        py::dict out;
        for (const ExtraColumn& c : r.recording.extra) out[py::str(c.name)] = c.cells;
        return out;
      }, "Columns hosmid does not use, {name: [text, …]} (a copy)")
      .def_readwrite("source", &PyRecording::source,
                     "The CSV's path when read from a file, else ''; identify's record name")
      .def_property_readonly("sample_time_s", [](const PyRecording& r) { return r.recording.sample_time_s(); },
                             "(t_last − t_first) / (N − 1), s")
      .def("__len__", [](const PyRecording& r) { return r.recording.size(); })
      .def("validate", [](const PyRecording& r) { r.recording.Validate(); },
           "Checks the record again (after editing it in place); ValueError naming the row")
      .def("write", [](const PyRecording& r, const std::string& path) { WriteRecordingCsv(path, r.recording); },
           py::arg("path"), "Writes the CSV (round-trip precision, extra columns kept), atomically")
      .def("__repr__", [](const PyRecording& r) {
        const Recording& x = r.recording;
        return fmt::format("<hosmid.Recording {} samples, t {:g}..{:g} s{}>", x.size(), x.t.front(),
                           x.t.back(), r.source.empty() ? "" : ", from " + r.source);
      });

  m.def("read_recording", [](const std::string& path, const std::optional<std::string>& columns) {
    PyRecording out{ReadRecordingCsv(path, ColumnsFromPython(columns)), path};
    return out;
  }, py::arg("path"), py::arg("columns") = py::none(), R"doc(
Reads a recording CSV (columns t, theta, psi, tau1, tau2 in any order; others kept), as
`hosmid identify --input` does. columns: a column map, the CLI's --columns (core/column_map.h),
e.g. "t=11:us,theta=4:deg,psi=-2:deg,tau1=10:V*0.030272,tau2=-9:V*0.045408": the columns
by header name or 0-based index, their units, signs and scales; the separator (comma,
tab, semicolon, spaces) and a header row are detected. The stamps are kept as logged
(identify arranges the time axis: docs/conventions.md §5, "Time stamps").
ValueError with the CLI's message, e.g. "x.csv: missing column 'psi'".)doc");

  py::class_<DifferentiatedDataset> derivatives(m, "Derivatives", R"doc(
The differentiated record (core/differentiated_dataset.h): the estimates at each sample
as numpy views — theta, theta_d, theta_dd, psi, psi_d, psi_dd — and the measured angles
and torques. Only samples in valid (valid_begin..valid_end) have converged.)doc");
  for (const DatasetColumn& c : kDatasetColumns) {
    derivatives.def_property_readonly(c.name, [&c](py::object self) { return DatasetView(c, self); }, c.doc);
  }
  derivatives
      .def_readonly("valid_begin", &DifferentiatedDataset::valid_begin)
      .def_readonly("valid_end", &DifferentiatedDataset::valid_end)
      .def_property_readonly("valid", [](const DifferentiatedDataset& d) {
        return py::slice(static_cast<py::ssize_t>(d.valid_begin),
                         static_cast<py::ssize_t>(std::max(d.valid_begin, d.valid_end)), 1);
      }, "slice(valid_begin, valid_end): the converged samples")
      .def_readonly("differentiator", &DifferentiatedDataset::differentiator,
                    "How the derivatives were made (Describe() and the L used)")
      .def_readonly("theta_setting", &DifferentiatedDataset::theta_setting,
                    "What a self-tuning differentiator (auto, kalman or rts-smoother at the "
                    "automatic order) chose for theta; empty otherwise")
      .def_readonly("psi_setting", &DifferentiatedDataset::psi_setting, "The same for psi")
      .def("__len__", &DifferentiatedDataset::size)
      .def("__repr__", [](const DifferentiatedDataset& d) {
        return fmt::format("<hosmid.Derivatives {} samples, valid {}..{}, {}>", d.size(), d.valid_begin,
                           d.valid_end, d.differentiator);
      });

  m.def("differentiate", [](const PyRecording& recording, py::kwargs keywords) {
    // The CLI's defaults and rule: auto at the automatic order, giving way to levant for an
    // order or a HOSM setting without a differentiator (DifferentiateOptionsFor).
    const DifferentiatorOptions options = DifferentiateOptionsFor(
        DifferentiatorRequestFromKeywords(keywords, DefaultDifferentiateDifferentiatorOptions()));
    py::gil_scoped_release release;
    return DifferentiateRecording(recording.recording, options);
  }, py::arg("recording"), R"doc(
Differentiates theta and psi (`hosmid differentiate`, the same defaults): keywords
differentiator="auto" (per channel the tuned Kalman filter under noise, levant at the
automatic order at the sampling floor; an order or a HOSM keyword without a differentiator
selects levant; hosmid.differentiators()), order="auto" (or "best", or N: the CLI's --order),
mode="causal" | "forward-backward" | "offline", discretization="taylor",
lipschitz=None (automatic), lipschitz_safety=3, refine_lipschitz=True,
lipschitz_profile="auto", gains="levant-yu2018", user_gains, filtering_order=2,
sg_window=0, sg_order=4, process_noise_factor=1, skip=0 (s): the fields of
core/differentiator_options.h. Returns Derivatives.)doc");
}

}  // namespace hosmid::python
