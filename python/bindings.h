#ifndef HOSMID_PYTHON_BINDINGS_H_
#define HOSMID_PYTHON_BINDINGS_H_

// The Python module hosmid (docs/python.md): pybind11 bindings of the library calls the
// `hosmid` program makes (estimators/identify.h, solvers/simulator.h,
// core/differentiate_recording.h, solvers/cramer_rao_bound.h), with numpy in and out.
//
// Errors: std::invalid_argument (bad input) becomes ValueError with the same message
// the CLI prints after "hosmid: " (pybind11's standard translation); the GIL is
// released while the library computes. Columns are numpy views on the C++ vectors
// (the owning Python object is their base), not copies.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/column_map.h"
#include "core/differentiator_options.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "estimators/differentiator_request.h"

namespace hosmid::python {

namespace py = pybind11;

/// A recording and where it came from: `source` is the CSV's path when read from a file
/// ("" otherwise), the record's name in identify's result ("input") as in the CLI.
struct PyRecording {
  Recording recording;
  std::string source;
};

/// A 1-D numpy view of n doubles from `first`, `stride_bytes` apart, owned by `owner`.
py::array View(const double* first, std::size_t n, std::size_t stride_bytes, py::handle owner);

/// A 1-D array-like (numpy array, list, pandas Series) of numbers as a vector; throws
/// std::invalid_argument naming `what` if it is not one-dimensional.
std::vector<double> VectorFromPython(py::handle values, const std::string& what);

/// Parameters from None or "paper" (Eq. 35), a dict of keys h, Jy, … (core/parameters.h),
/// JSON text, a JSON file's path, or anything with a to_json() (an identify result).
/// Errors are prefixed "params: " (the CLI's "--params: ").
Parameters ParametersFromPython(py::handle params);

/// The differentiator request of `keywords` over `defaults` (the command's): the keywords
/// are the keys of Fields(OptionsVisitor&, DifferentiatorOptions&) — differentiator, order,
/// mode, discretization, lipschitz (None = automatic), lipschitz_safety, refine_lipschitz,
/// lipschitz_profile, gains, user_gains, filtering_order, sg_window, sg_order,
/// process_noise_factor, skip: the CLI's differentiator flags with '_' for '-'
/// (python/keywords.h). Throws std::invalid_argument on an unknown keyword or value,
/// listing the known ones. Not validated: the command's rule decides first
/// (DifferentiateOptionsFor, IdentifyOptionsFor; estimators/differentiator_request.h).
DifferentiatorRequest DifferentiatorRequestFromKeywords(const py::dict& keywords,
                                                        const DifferentiatorOptions& defaults);

/// The column map of a `columns=` keyword (None = none; core/column_map.h); a bad map
/// throws std::invalid_argument "columns: column map entry '…': …".
ColumnMap ColumnsFromPython(const std::optional<std::string>& columns);

void BindRecording(py::module_& m);  // Recording, read_recording, Derivatives, differentiate
void BindPipelines(py::module_& m);  // simulate, _identify (Identification), crlb, the lists

}  // namespace hosmid::python

#endif  // HOSMID_PYTHON_BINDINGS_H_
