// Conversions between Python objects and the library's inputs (python/bindings.h).

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/differentiator_gains.h"
#include "core/levant_differentiator.h"
#include "python/bindings.h"

namespace hosmid::python {
namespace {

// The keywords ApplyDifferentiatorKeywords accepts, in the CLI's flag order.
constexpr std::array<std::string_view, 15> kDifferentiatorKeywords = {
    "differentiator",  "order",           "discretization",    "lipschitz",
    "lipschitz_safety", "refine_lipschitz", "lipschitz_profile", "mode",
    "filtering_order", "gains",           "user_gains",        "sg_window",
    "sg_order",        "process_noise_factor", "skip"};

// `value` as a T, else std::invalid_argument naming the keyword and the type wanted.
template <typename T>
T As(py::handle value, std::string_view keyword, const char* wanted) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(fmt::format("{} must be {}, got {}", keyword, wanted,
                                            py::str(py::repr(value)).cast<std::string>()));
  }
}

}  // namespace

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

void ApplyDifferentiatorKeywords(const py::dict& keywords, DifferentiatorOptions* o) {
  for (const auto& [key, value] : keywords) {
    const std::string k = py::str(key).cast<std::string>();
    if (k == "differentiator") {
      o->name = As<std::string>(value, k, "a differentiator name");
    } else if (k == "order") {
      // The CLI's --order auto|best|N.
      if (py::isinstance<py::str>(value)) {
        const std::string text = value.cast<std::string>();
        if (text != "auto" && text != "best") {
          throw std::invalid_argument(
              fmt::format("order: expected an integer, 'auto' or 'best', got '{}'", text));
        }
        o->order = text == "auto" ? kAutomaticOrder : kBestOrder;
      } else {
        o->order = As<int>(value, k, "an integer, 'auto' or 'best'");
      }
    } else if (k == "discretization") {
      o->discretization = DiscretizationFromString(As<std::string>(value, k, "a string"));
    } else if (k == "lipschitz") {
      o->lipschitz = value.is_none() ? std::numeric_limits<double>::quiet_NaN()
                                     : As<double>(value, k, "a number or None");
    } else if (k == "lipschitz_safety") {
      o->lipschitz_safety_factor = As<double>(value, k, "a number");
    } else if (k == "refine_lipschitz") {
      o->refine_lipschitz = As<bool>(value, k, "True or False");
    } else if (k == "lipschitz_profile") {
      o->lipschitz_profile = LipschitzProfileUseFromString(As<std::string>(value, k, "a string"));
    } else if (k == "mode") {
      o->mode = DifferentiationModeFromString(As<std::string>(value, k, "a string"));
    } else if (k == "filtering_order") {
      o->filtering_order = As<int>(value, k, "an integer");
    } else if (k == "gains") {
      o->gain_set = GainSetFromString(As<std::string>(value, k, "a string"));
    } else if (k == "user_gains") {
      o->user_gains = VectorFromPython(value, k);
    } else if (k == "sg_window") {
      o->savitzky_golay_window = As<int>(value, k, "an integer");
    } else if (k == "sg_order") {
      o->savitzky_golay_polynomial_order = As<int>(value, k, "an integer");
    } else if (k == "process_noise_factor") {
      o->process_noise_factor = As<double>(value, k, "a number");
    } else if (k == "skip") {
      o->skip_s = As<double>(value, k, "a number (s)");
    } else {
      throw std::invalid_argument(fmt::format("unknown option '{}'; differentiator options: {}", k,
                                              fmt::join(kDifferentiatorKeywords, ", ")));
    }
  }
  o->Validate();
}

}  // namespace hosmid::python
