#include "estimators/estimator_options.h"

#include <cstdint>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/column_map.h"
#include "core/file_checks.h"
#include "estimators/registry.h"

namespace hosmid {
namespace {

using nlohmann::json;

// Reads the fields of one JSON object into a struct; Finish() rejects the keys no field
// claimed.
class Reader final : public OptionsVisitor {
 public:
  Reader(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) {
      throw std::invalid_argument(fmt::format("{} must be a JSON object", Name()));
    }
  }

  void Number(const char* key, double& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_number()) throw TypeError(key, "a number");
      value = v->get<double>();
    }
  }
  void Integer(const char* key, int& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_number_integer()) throw TypeError(key, "an integer");
      // Beyond int, get<int>() would wrap silently (4294967297 would read as 1).
      constexpr std::int64_t kLow = std::numeric_limits<int>::min();
      constexpr std::int64_t kHigh = std::numeric_limits<int>::max();
      const bool fits = v->is_number_unsigned()
                            ? v->get<std::uint64_t>() <= static_cast<std::uint64_t>(kHigh)
                            : v->get<std::int64_t>() >= kLow && v->get<std::int64_t>() <= kHigh;
      if (!fits) throw TypeError(key, "an integer within the range of int");
      value = v->get<int>();
    }
  }
  void Boolean(const char* key, bool& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_boolean()) throw TypeError(key, "true or false");
      value = v->get<bool>();
    }
  }
  void String(const char* key, std::string& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_string()) throw TypeError(key, "a string");
      value = v->get<std::string>();
    }
  }
  void Nested(const char* key, const std::function<void(OptionsVisitor&)>& fields) override {
    if (const json* v = Claim(key)) {
      Reader nested(*v, Path(key));
      fields(nested);
      nested.Finish();
    }
  }

  void Finish() const {
    for (const auto& [key, unused] : object_.items()) {
      if (!claimed_.count(key)) {
        std::string known;
        for (const std::string& k : declared_) known += (known.empty() ? "" : ", ") + k;
        throw std::invalid_argument(fmt::format("{}: unknown key '{}' (known keys: {})", Name(),
                                                Path(key), known));
      }
    }
  }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    if (const json* v = Claim(key)) {
      std::string known;
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (v->is_string() && v->get<std::string>() == names[i]) {
          index = i;
          return;
        }
        known += known.empty() ? names[i] : std::string(", ") + names[i];
      }
      throw std::invalid_argument(fmt::format("{}: '{}' must be one of {} (got {})", Name(), key,
                                              known, v->dump()));
    }
  }

 private:
  const json* Claim(const char* key) {
    declared_.emplace_back(key);
    const auto it = object_.find(key);
    if (it == object_.end()) return nullptr;
    claimed_.insert(key);
    return &*it;
  }
  std::string Name() const { return path_.empty() ? "estimator options" : "estimator options '" + path_ + "'"; }
  std::string Path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::invalid_argument TypeError(const char* key, const char* expected) const {
    return std::invalid_argument(fmt::format("{}: '{}' must be {}", Name(), Path(key), expected));
  }

  const json& object_;
  std::string path_;
  std::set<std::string> claimed_;
  std::vector<std::string> declared_;
};

// Writes the fields of a struct into a JSON object (the same field lists as Reader).
class Writer final : public OptionsVisitor {
 public:
  void Number(const char* key, double& value) override { object_[key] = value; }
  void Integer(const char* key, int& value) override { object_[key] = value; }
  void Boolean(const char* key, bool& value) override { object_[key] = value; }
  void String(const char* key, std::string& value) override { object_[key] = value; }
  void Nested(const char* key, const std::function<void(OptionsVisitor&)>& fields) override {
    Writer nested;
    fields(nested);
    object_[key] = nested.object();
  }
  json& object() { return object_; }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    if (index < names.size()) object_[key] = names[index];
  }

 private:
  json object_ = json::object();
};

}  // namespace

// ---- The output-error field list (the other strategies' live beside their Options). --

// A box of the seven parameters (D is not part of it), SI units.
template <typename V>
void Fields(V& v, Parameters& p) {
  v.Number("h", p.h);
  v.Number("Jy", p.Jy);
  v.Number("Jz", p.Jz);
  v.Number("k1", p.k1);
  v.Number("k2", p.k2);
  v.Number("k3", p.k3);
  v.Number("k4", p.k4);
}

template <typename V>
void Fields(V& v, OutputErrorFitOptions& o) {
  v.Integer("substeps", o.substeps);
  v.Integer("jacobian_substeps", o.jacobian_substeps);
  v.Boolean("estimate_D", o.estimate_inertia_difference);
  v.Integer("max_iterations", o.max_iterations);
  v.Number("function_tolerance", o.function_tolerance);
  v.Number("parameter_tolerance", o.parameter_tolerance);
  v.Number("initial_horizon_s", o.initial_horizon_s);
  v.Number("horizon_growth", o.horizon_growth);
  v.Boolean("compute_uncertainty", o.compute_uncertainty);
}

template <typename V>
void Fields(V& v, GlobalSearchOptions& o) {
  v.Integer("starts", o.starts);
  v.Integer("evaluations_per_start", o.evaluations_per_start);
  v.Number("relative_x_tolerance", o.relative_x_tolerance);
  v.Integer("seed", o.seed);
  v.Number("non_finite_value", o.non_finite_value);
}

template <typename V>
void Fields(V& v, OutputErrorEstimator::Options& o) {
  v.Object("fit", o.fit);
  v.Object("global", o.global);
  v.Integer("direct_fit_max_iterations", o.direct_fit_max_iterations);
  v.Boolean("inertia_restarts", o.inertia_restarts);
  v.Number("inertia_restart_horizon_s", o.inertia_restart_horizon_s);
  v.Number("max_start_residual_ratio", o.max_start_residual_ratio);
  v.Number("max_relative_standard_error", o.max_relative_standard_error);
  v.Number("max_residual_to_noise_ratio", o.max_residual_to_noise_ratio);
  v.Boolean("force_global_search", o.force_global_search);
  v.Object("global_lower", o.global_lower);
  v.Object("global_upper", o.global_upper);
  v.Number("global_search_duration_s", o.global_search_duration_s);
  v.Integer("global_search_substeps", o.global_search_substeps);
  v.String("start_estimator", o.start_estimator);
  v.String("model", o.model);
  v.Number("nominal_residual_ratio", o.nominal_residual_ratio);
  v.Number("min_bic_decrease", o.min_bic_decrease);
  v.Number("outlier_threshold", o.outlier_threshold);
  // The same syntax as identify's --fix and --bound, comma-separated:
  // "fixed": "Jz=9e-4,k1=4e-3", "bounds": "k1=0:1e-2".
  std::string fixed = FormatFixedParameters(o.fixed);
  v.String("fixed", fixed);
  o.fixed = ParseFixedParameters(fixed);
  std::string bounds = FormatParameterBounds(o.fit.bounds);
  v.String("bounds", bounds);
  o.fit.bounds = ParseParameterBounds(bounds);
}

void Fields(OptionsVisitor& v, OutputErrorEstimator::Options& o) { Fields<OptionsVisitor>(v, o); }

bool EstimatorOptions::IsValid(std::string* why) const {
  return ProductionRegistry().OptionsAreValid(*this, why);
}

EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text) {
  return EstimatorOptionsFromJson(json_text, ProductionRegistry());
}

EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text,
                                          const EstimatorRegistry& registry) {
  json document;
  try {
    document = json::parse(json_text);
  } catch (const json::exception& e) {  // parse_error; out_of_range: a number beyond a double
    throw std::invalid_argument(fmt::format("estimator options are not valid JSON: {}", e.what()));
  }
  EstimatorOptions options;
  Reader reader(document, "");
  registry.VisitOptions(reader, options);
  reader.String("columns", options.columns);
  reader.Finish();
  try {
    ColumnMap::Parse(options.columns);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("estimator options: 'columns': {}", e.what()));
  }
  std::string why;
  if (!registry.OptionsAreValid(options, &why)) {
    throw std::invalid_argument("invalid estimator options: " + why);
  }
  return options;
}

EstimatorOptions ReadEstimatorOptionsJson(const std::filesystem::path& path) {
  const std::string text = ReadSmallTextFile(path, "options file");
  try {
    return EstimatorOptionsFromJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

std::string EstimatorOptionsToJson(const EstimatorOptions& options) {
  return EstimatorOptionsToJson(options, ProductionRegistry());
}

std::string EstimatorOptionsToJson(const EstimatorOptions& options,
                                   const EstimatorRegistry& registry) {
  EstimatorOptions copy = options;
  Writer writer;
  registry.VisitOptions(writer, copy);
  if (!copy.columns.empty()) writer.String("columns", copy.columns);
  return writer.object().dump(2);
}

}  // namespace hosmid
