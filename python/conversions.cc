// Conversions between Python objects and the library's inputs (python/bindings.h).

#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "python/bindings.h"
#include "python/keywords.h"

namespace hosmid::python {

py::array View(const double* first, std::size_t n, std::size_t stride_bytes, py::handle owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(stride_bytes)},
                             first, owner);
}

std::vector<double> VectorFromPython(py::handle values, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> array;
  try {
    array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
  } catch (const py::error_already_set&) {
    array = {};
  }
  if (!array) throw std::invalid_argument(fmt::format("{} must be an array of numbers", what));
  if (array.ndim() != 1) {
    throw std::invalid_argument(
        fmt::format("{} must be one-dimensional, got {} dimensions", what, array.ndim()));
  }
  return std::vector<double>(array.data(), array.data() + array.size());
}

ColumnMap ColumnsFromPython(const std::optional<std::string>& columns) {
  try {
    return columns ? ColumnMap::Parse(*columns) : ColumnMap();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("columns: {}", e.what()));
  }
}

Parameters ParametersFromPython(py::handle params) {
  try {
    if (params.is_none()) return Parameters::Paper();
    if (py::isinstance<py::dict>(params)) {
      const std::string text = py::module_::import("json").attr("dumps")(params).cast<std::string>();
      return ParametersFromJson(text);
    }
    if (py::hasattr(params, "to_json")) {
      return ParametersFromJson(params.attr("to_json")().cast<std::string>());
    }
    if (py::isinstance<py::str>(params) || py::hasattr(params, "__fspath__")) {
      const std::string text = py::str(params).cast<std::string>();
      if (text == "paper") return Parameters::Paper();
      if (text.find('{') != std::string::npos) return ParametersFromJson(text);
      return ReadParametersJson(text);
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("params: {}", e.what()));
  }
  throw std::invalid_argument(
      "params: expected 'paper', a dict of parameters, JSON text, a JSON file or an identify "
      "result");
}

DifferentiatorRequest DifferentiatorRequestFromKeywords(const py::dict& keywords,
                                                        const DifferentiatorOptions& defaults) {
  DifferentiatorRequest request{defaults, {}};
  for (const std::string& key : ReadKeywords(
           keywords, [&request](OptionsVisitor& v) { Fields(v, request.options); },
           "differentiator options")) {
    request.given.insert(key);
  }
  return request;
}

}  // namespace hosmid::python
