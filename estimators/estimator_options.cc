#include "estimators/estimator_options.h"

#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace hosmid {
namespace {

using nlohmann::json;

template <typename E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

// Reads the fields of one JSON object into a struct; Finish() rejects the keys no field
// claimed.
class Reader {
 public:
  Reader(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) {
      throw std::invalid_argument(fmt::format("{} must be a JSON object", Name()));
    }
  }

  void Number(const char* key, double& value) {
    if (const json* v = Claim(key)) {
      if (!v->is_number()) throw TypeError(key, "a number");
      value = v->get<double>();
    }
  }
  void Integer(const char* key, int& value) {
    if (const json* v = Claim(key)) {
      if (!v->is_number_integer()) throw TypeError(key, "an integer");
      value = v->get<int>();
    }
  }
  void Boolean(const char* key, bool& value) {
    if (const json* v = Claim(key)) {
      if (!v->is_boolean()) throw TypeError(key, "true or false");
      value = v->get<bool>();
    }
  }
  void String(const char* key, std::string& value) {
    if (const json* v = Claim(key)) {
      if (!v->is_string()) throw TypeError(key, "a string");
      value = v->get<std::string>();
    }
  }
  template <typename E>
  void Enum(const char* key, E& value, EnumNames<E> names) {
    if (const json* v = Claim(key)) {
      std::string known;
      for (const auto& [name, e] : names) {
        if (v->is_string() && v->get<std::string>() == name) {
          value = e;
          return;
        }
        known += known.empty() ? name : std::string(", ") + name;
      }
      throw std::invalid_argument(fmt::format("{}: '{}' must be one of {} (got {})", Name(), key,
                                              known, v->dump()));
    }
  }
  template <typename T>
  void Object(const char* key, T& value);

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
class Writer {
 public:
  void Number(const char* key, double& value) { object_[key] = value; }
  void Integer(const char* key, int& value) { object_[key] = value; }
  void Boolean(const char* key, bool& value) { object_[key] = value; }
  void String(const char* key, std::string& value) { object_[key] = value; }
  template <typename E>
  void Enum(const char* key, E& value, EnumNames<E> names) {
    for (const auto& [name, e] : names) {
      if (e == value) object_[key] = name;
    }
  }
  template <typename T>
  void Object(const char* key, T& value);
  json& object() { return object_; }

 private:
  json object_ = json::object();
};

// ---- The field lists: one Fields() per Options struct. ----------------------------

template <typename V>
void Fields(V& v, LawOfGyroscope::Options& o) {
  using Form = LawOfGyroscope::Form;
  using Channels = LawOfGyroscope::Channels;
  v.Enum("form", o.form,
         EnumNames<Form>{{"per-sample-average", Form::kPerSampleAverage},
                         {"least-squares", Form::kLeastSquares}});
  v.Enum("channels", o.channels,
         EnumNames<Channels>{{"both", Channels::kBoth}, {"pitch", Channels::kPitch},
                             {"yaw", Channels::kYaw}});
  v.Number("min_rate_fraction", o.min_rate_fraction);
  v.Number("min_torque_fraction", o.min_torque_fraction);
}

template <typename V>
void Fields(V& v, InertiaNewtonRaphson::Options& o) {
  v.Integer("max_iterations", o.max_iterations);
  v.Number("relative_tolerance", o.relative_tolerance);
  v.Number("initial_Jy_kg_m2", o.initial_Jy_kg_m2);
  v.Number("initial_Jz_kg_m2", o.initial_Jz_kg_m2);
  v.Number("max_condition_number", o.max_condition_number);
}

template <typename V>
void Fields(V& v, JointRegression::Options& o) {
  using R = JointRegression::Regressors;
  TorqueAlignmentField(v, o.torque_alignment);
  v.Enum("regressors", o.regressors, EnumNames<R>{{"exact", R::kExact}, {"linear", R::kLinear}});
  v.Boolean("reweight_channels", o.reweight_channels);
  v.Boolean("estimate_D", o.estimate_D);
  v.Number("prefilter_cutoff_hz", o.prefilter_cutoff_hz);
  v.Number("max_condition_number", o.max_condition_number);
}

template <typename V>
void LargeParameterSourceField(V& v, LargeParameterSource& source) {
  using L = LargeParameterSource;
  v.Enum("large_parameters", source, EnumNames<L>{{"joint", L::kJoint}, {"paper", L::kPaper}});
}

template <typename V>
void TorqueAlignmentField(V& v, TorqueAlignment& alignment) {
  using T = TorqueAlignment;
  v.Enum("torque_alignment", alignment,
         EnumNames<T>{{"automatic", T::kAutomatic}, {"midpoint", T::kMidpoint}, {"held", T::kHeld}});
}

template <typename V>
void Fields(V& v, Eq9ExactSolve::Options& o) {
  TorqueAlignmentField(v, o.torque_alignment);
  LargeParameterSourceField(v, o.large_parameters);
  v.Object("law_of_gyroscope", o.law_of_gyroscope);
  v.Object("newton_raphson", o.newton_raphson);
  v.Object("joint", o.joint);
  v.Number("max_condition_number", o.max_condition_number);
}

template <typename V>
void Fields(V& v, Eq11PseudoInverse::Options& o) {
  TorqueAlignmentField(v, o.torque_alignment);
  LargeParameterSourceField(v, o.large_parameters);
  v.Object("law_of_gyroscope", o.law_of_gyroscope);
  v.Object("newton_raphson", o.newton_raphson);
  v.Object("joint", o.joint);
  v.Number("max_condition_number", o.max_condition_number);
}

template <typename V>
void Fields(V& v, SeparatedRegression::Options& o) {
  using R = SeparatedRegression::Regressors;
  TorqueAlignmentField(v, o.torque_alignment);
  v.Enum("regressors", o.regressors, EnumNames<R>{{"exact", R::kExact}, {"linear", R::kLinear}});
  LargeParameterSourceField(v, o.large_parameters);
  v.Object("law_of_gyroscope", o.law_of_gyroscope);
  v.Object("newton_raphson", o.newton_raphson);
  v.Object("joint", o.joint);
  v.Number("prefilter_cutoff_hz", o.prefilter_cutoff_hz);
  v.Number("max_condition_number", o.max_condition_number);
}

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
}

// The top level: one entry per EstimatorOptions field (add a strategy's line here).
template <typename V>
void Fields(V& v, EstimatorOptions& o) {
  v.Object("eq9", o.eq9);
  v.Object("eq11", o.eq11);
  v.Object("separated", o.separated);
  v.Object("joint", o.joint);
  v.Object("output_error", o.output_error);
}

template <typename T>
void Reader::Object(const char* key, T& value) {
  if (const json* v = Claim(key)) {
    Reader nested(*v, Path(key));
    Fields(nested, value);
    nested.Finish();
  }
}

template <typename T>
void Writer::Object(const char* key, T& value) {
  Writer nested;
  Fields(nested, value);
  object_[key] = nested.object();
}

}  // namespace

bool EstimatorOptions::IsValid(std::string* why) const {
  return eq9.IsValid(why) && eq11.IsValid(why) && separated.IsValid(why) && joint.IsValid(why) &&
         output_error.IsValid(why);
}

EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text) {
  json document;
  try {
    document = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(fmt::format("estimator options are not valid JSON: {}", e.what()));
  }
  EstimatorOptions options;
  Reader reader(document, "");
  Fields(reader, options);
  reader.Finish();
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("invalid estimator options: " + why);
  return options;
}

EstimatorOptions ReadEstimatorOptionsJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("cannot open options file '{}'", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  try {
    return EstimatorOptionsFromJson(text.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

std::string EstimatorOptionsToJson(const EstimatorOptions& options) {
  EstimatorOptions copy = options;
  Writer writer;
  Fields(writer, copy);
  return writer.object().dump(2);
}

}  // namespace hosmid
