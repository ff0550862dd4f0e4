// hosmid.Recording, read_recording, Derivatives and differentiate (docs/python.md).

#include <algorithm>
#include <array>
#include <cstddef>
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
constexpr std::array<const char*, 5> kColumns = {"t", "theta", "psi", "tau1", "tau2"};

std::vector<double>& Column(Recording& r, std::size_t c) {
  std::vector<double>* columns[5] = {&r.t, &r.theta, &r.psi, &r.tau1, &r.tau2};
  return *columns[c];
}

PyRecording FromArrays(py::handle t, py::handle theta, py::handle psi, py::handle tau1,
                       py::handle tau2) {
  const py::handle given[5] = {t, theta, psi, tau1, tau2};
  PyRecording out;
  for (std::size_t c = 0; c < kColumns.size(); ++c) {
    Column(out.recording, c) = VectorFromPython(given[c], fmt::format("column '{}'", kColumns[c]));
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
    if (!names.contains(kColumns[c])) {
      throw std::invalid_argument(fmt::format("missing column '{}'", kColumns[c]));
    }
    py::object values = frame[kColumns[c]];
    if (py::hasattr(values, "to_numpy")) values = values.attr("to_numpy")();
    Column(out.recording, c) = VectorFromPython(values, fmt::format("column '{}'", kColumns[c]));
  }
  for (const py::handle name : names) {
    const std::string text = py::str(name).cast<std::string>();
    if (std::find(kColumns.begin(), kColumns.end(), text) != kColumns.end()) continue;
    ExtraColumn column{text, {}};
    for (const py::handle cell : py::iter(frame[name])) column.cells.push_back(py::str(cell).cast<std::string>());
    out.recording.extra.push_back(std::move(column));
  }
  out.recording.Validate();
  return out;
}

// A view of the i-th component of each fixed-size Eigen vector in `v` (e.g. θ̇ = x[k][1]).
template <typename Vector>
py::array ComponentView(const std::vector<Vector>& v, int i, py::handle owner) {
  static_assert(sizeof(Vector) == Vector::SizeAtCompileTime * sizeof(double),
                "Eigen vectors stored without padding");
  return View(v.empty() ? nullptr : v.front().data() + i, v.size(), sizeof(Vector), owner);
}

}  // namespace

void BindRecording(py::module_& m) {
  py::class_<PyRecording>(m, "Recording", R"doc(
A uniformly sampled record: t (s), theta, psi (rad), tau1, tau2 (N·m; torque k held over
[t_k, t_k+1)). Recording(t, theta, psi, tau1, tau2) copies five arrays;
Recording(frame) takes a pandas DataFrame (or a dict) with those columns, other columns
kept as text. The columns are numpy views on the record's memory: edit them in place
(r.theta[:] += noise); their length is fixed. Checked like a CSV (ValueError naming the
problem and the row).)doc")
      .def(py::init(&FromArrays), py::arg("t"), py::arg("theta"), py::arg("psi"), py::arg("tau1"),
           py::arg("tau2"))
      .def(py::init(&FromFrame), py::arg("frame"))
      .def_property_readonly("t", [](py::object self) {
        auto& r = self.cast<PyRecording&>().recording;
        return View(r.t.data(), r.size(), sizeof(double), self);
      }, "Sample times, s (a view)")
      .def_property_readonly("theta", [](py::object self) {
        auto& r = self.cast<PyRecording&>().recording;
        return View(r.theta.data(), r.size(), sizeof(double), self);
      }, "Pitch angle, rad (a view)")
      .def_property_readonly("psi", [](py::object self) {
        auto& r = self.cast<PyRecording&>().recording;
        return View(r.psi.data(), r.size(), sizeof(double), self);
      }, "Yaw angle, rad (a view)")
      .def_property_readonly("tau1", [](py::object self) {
        auto& r = self.cast<PyRecording&>().recording;
        return View(r.tau1.data(), r.size(), sizeof(double), self);
      }, "Pitch torque, N·m, held from each sample (a view)")
      .def_property_readonly("tau2", [](py::object self) {
        auto& r = self.cast<PyRecording&>().recording;
        return View(r.tau2.data(), r.size(), sizeof(double), self);
      }, "Yaw torque, N·m, held from each sample (a view)")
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

  m.def("read_recording", [](const std::string& path) {
    PyRecording out{ReadRecordingCsv(path), path};
    return out;
  }, py::arg("path"), R"doc(
Reads a recording CSV (columns t, theta, psi, tau1, tau2 in any order; others kept).
ValueError with the CLI's message, e.g. "x.csv: missing column 'psi'".)doc");

  py::class_<DifferentiatedDataset>(m, "Derivatives", R"doc(
The differentiated record (core/differentiated_dataset.h): the estimates at each sample
as numpy views — theta, theta_d, theta_dd, psi, psi_d, psi_dd — and the measured angles
and torques. Only samples in valid (valid_begin..valid_end) have converged.)doc")
      .def_property_readonly("t", [](py::object self) {
        auto& d = self.cast<DifferentiatedDataset&>();
        return View(d.t.data(), d.size(), sizeof(double), self);
      }, "Sample times, s")
      .def_property_readonly("theta", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().x, 0, self);
      }, "Estimated θ, rad")
      .def_property_readonly("theta_d", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().x, 1, self);
      }, "Estimated θ̇, rad/s")
      .def_property_readonly("psi", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().x, 2, self);
      }, "Estimated ψ, rad")
      .def_property_readonly("psi_d", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().x, 3, self);
      }, "Estimated ψ̇, rad/s")
      .def_property_readonly("theta_dd", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().acceleration, 0, self);
      }, "Estimated θ̈, rad/s²")
      .def_property_readonly("psi_dd", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().acceleration, 1, self);
      }, "Estimated ψ̈, rad/s²")
      .def_property_readonly("tau1", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().torque, 0, self);
      }, "τ1 held from each sample, N·m")
      .def_property_readonly("tau2", [](py::object self) {
        return ComponentView(self.cast<DifferentiatedDataset&>().torque, 1, self);
      }, "τ2 held from each sample, N·m")
      .def_property_readonly("theta_measured", [](py::object self) {
        auto& d = self.cast<DifferentiatedDataset&>();
        return View(d.theta_measured.data(), d.size(), sizeof(double), self);
      }, "The recorded θ, rad")
      .def_property_readonly("psi_measured", [](py::object self) {
        auto& d = self.cast<DifferentiatedDataset&>();
        return View(d.psi_measured.data(), d.size(), sizeof(double), self);
      }, "The recorded ψ, rad")
      .def_readonly("valid_begin", &DifferentiatedDataset::valid_begin)
      .def_readonly("valid_end", &DifferentiatedDataset::valid_end)
      .def_property_readonly("valid", [](const DifferentiatedDataset& d) {
        return py::slice(static_cast<py::ssize_t>(d.valid_begin),
                         static_cast<py::ssize_t>(std::max(d.valid_begin, d.valid_end)), 1);
      }, "slice(valid_begin, valid_end): the converged samples")
      .def_readonly("differentiator", &DifferentiatedDataset::differentiator,
                    "How the derivatives were made (Describe() and the L used)")
      .def("__len__", &DifferentiatedDataset::size)
      .def("__repr__", [](const DifferentiatedDataset& d) {
        return fmt::format("<hosmid.Derivatives {} samples, valid {}..{}, {}>", d.size(), d.valid_begin,
                           d.valid_end, d.differentiator);
      });

  m.def("differentiate", [](const PyRecording& recording, py::kwargs keywords) {
    DifferentiatorOptions options;
    ApplyDifferentiatorKeywords(keywords, &options);
    py::gil_scoped_release release;
    return DifferentiateRecording(recording.recording, options);
  }, py::arg("recording"), R"doc(
Differentiates theta and psi (`hosmid differentiate`): keywords differentiator="levant"
(hosmid.differentiators()), order=5, discretization="taylor", lipschitz=None (automatic),
lipschitz_safety=3, refine_lipschitz=True, lipschitz_profile="auto", mode="causal" |
"forward-backward", filtering_order=2, gains="levant-yu2018", user_gains, sg_window=0,
sg_order=4, skip=0 (s). Returns Derivatives.)doc");
}

}  // namespace hosmid::python
