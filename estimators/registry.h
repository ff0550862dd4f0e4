#ifndef HOSMID_ESTIMATORS_REGISTRY_H_
#define HOSMID_ESTIMATORS_REGISTRY_H_

// The estimators by name, from one explicit table of rows (no static self-registration):
// the production table is ProductionEstimatorRows() in registry.cc. A row carries
// everything the library knows of an estimator: its name, its line for `hosmid list`,
// where its options live in EstimatorOptions (hence its JSON key, its field list and
// its IsValid) and how to make it. Adding an estimator = its file pair + one row
// (docs/estimators.md, "How to add an estimator"); the conformance tests then cover it,
// once their table has its expected accuracy.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class EstimatorRegistry {
 public:
  /// Makes a row's estimator from the options; `registry` is the one asked, for
  /// estimators that make others (output-error's start estimator).
  using Factory = std::function<std::unique_ptr<Estimator>(const EstimatorOptions& options,
                                                           const EstimatorRegistry& registry)>;

  /// Where a row's options live in EstimatorOptions: their field list and their check
  /// (both empty for a strategy without options).
  struct OptionsSlot {
    std::function<void(OptionsVisitor&, EstimatorOptions&)> fields;
    std::function<bool(const EstimatorOptions&, std::string*)> is_valid;
  };

  struct Row {
    // Registry name, e.g. "output-error"; its options' JSON key is OptionsKey(name).
    std::string name;
    std::string description;  // one line for `hosmid list`
    OptionsSlot options;
    Factory make;
  };

  /// Throws std::invalid_argument if `rows` is empty or two rows share a name or an
  /// options key.
  explicit EstimatorRegistry(std::vector<Row> rows);

  /// The estimator of row `name`, configured by its part of `options`. Throws
  /// std::invalid_argument on an unknown name (listing the known ones) or invalid options.
  std::unique_ptr<Estimator> Make(std::string_view name, const EstimatorOptions& options = {}) const;
  /// The row names, in table order.
  std::vector<std::string> Names() const;
  /// The row's line for `hosmid list`; throws on an unknown name.
  std::string_view Description(std::string_view name) const;
  /// What the row's strategy does with its input (Estimator::traits() of the estimator
  /// made with default options); throws on an unknown name. Callers that adapt to a
  /// strategy ask this, never its name.
  EstimatorTraits Traits(std::string_view name) const;
  /// The most accurate pipeline: the first of "output-error", "separated" that is a row,
  /// else the first row.
  std::string DefaultName() const;

  /// Visits each row's options as the nested object OptionsKey(name): the top level of
  /// the JSON options (estimator_options.h).
  void VisitOptions(OptionsVisitor& v, EstimatorOptions& options) const;
  /// Every row's options valid; `why` names the first bad field.
  bool OptionsAreValid(const EstimatorOptions& options, std::string* why) const;

  const std::vector<Row>& rows() const { return rows_; }

 private:
  const Row& Find(std::string_view name) const;
  std::vector<Row> rows_;
};

/// The JSON key of a row's options: its name with '-' as '_' ("output-error" →
/// "output_error").
std::string OptionsKey(std::string_view name);

/// The options slot of a strategy whose Options are the EstimatorOptions field `field`
/// (&EstimatorOptions::output_error), for a row with a factory of its own.
template <typename Options>
EstimatorRegistry::OptionsSlot FieldOptions(Options EstimatorOptions::*field);

/// The row of `Strategy`, made as Strategy(its options) from its field of EstimatorOptions.
template <typename Strategy>
EstimatorRegistry::Row EstimatorRow(std::string name, std::string description,
                                    typename Strategy::Options EstimatorOptions::*field);
/// The row of `Strategy`, made as Strategy(its options) from EstimatorOptions::extra:
/// adding it touches nothing but the table. Strategy::Options needs IsValid and a
/// Fields(OptionsVisitor&, Strategy::Options&) (strategy_options.h).
template <typename Strategy>
EstimatorRegistry::Row EstimatorRow(std::string name, std::string description);

/// The production table (registry.cc), e.g. to build a registry with rows of one's own.
std::vector<EstimatorRegistry::Row> ProductionEstimatorRows();
/// The registry of ProductionEstimatorRows(), built once.
const EstimatorRegistry& ProductionRegistry();

// The production registry's, unchanged for the callers of the table before it became a
// class:
/// ProductionRegistry().Make(name, options).
std::unique_ptr<Estimator> MakeEstimator(std::string_view name,
                                         const EstimatorOptions& options = {});
/// Registered names, in table order.
std::vector<std::string> KnownEstimatorNames();
/// One line describing the estimator (for `hosmid list`); throws on an unknown name.
std::string_view EstimatorDescription(std::string_view name);
/// ProductionRegistry().Traits(name).
EstimatorTraits EstimatorTraitsOf(std::string_view name);
/// ProductionRegistry().DefaultName(): "output-error".
std::string DefaultEstimatorName();

// ---- Implementation -----------------------------------------------------------------

namespace internal {

// The slot of the options that find(o) returns from an EstimatorOptions `o` (a reference
// into a non-const o; a reference or a copy from a const one).
template <typename Find>
EstimatorRegistry::OptionsSlot OptionsSlotOf(Find find) {
  return {[find](OptionsVisitor& v, EstimatorOptions& o) { Fields(v, find(o)); },
          [find](const EstimatorOptions& o, std::string* why) { return find(o).IsValid(why); }};
}

// The row of Strategy(find(o)).
template <typename Strategy, typename Find>
EstimatorRegistry::Row RowOf(std::string name, std::string description, Find find) {
  return {std::move(name), std::move(description), OptionsSlotOf(find),
          [find](const EstimatorOptions& o, const EstimatorRegistry&) -> std::unique_ptr<Estimator> {
            return std::make_unique<Strategy>(find(o));
          }};
}

template <typename Options>
auto FieldOf(Options EstimatorOptions::*field) {
  return [field](auto& o) -> decltype(auto) { return (o.*field); };
}

template <typename Options>
auto ExtraOf(std::string name) {
  return [name = std::move(name)](auto& o) -> decltype(auto) {
    return o.template Extra<Options>(name);
  };
}

}  // namespace internal

template <typename Options>
EstimatorRegistry::OptionsSlot FieldOptions(Options EstimatorOptions::*field) {
  return internal::OptionsSlotOf(internal::FieldOf(field));
}

template <typename Strategy>
EstimatorRegistry::Row EstimatorRow(std::string name, std::string description,
                                    typename Strategy::Options EstimatorOptions::*field) {
  return internal::RowOf<Strategy>(std::move(name), std::move(description),
                                   internal::FieldOf(field));
}

template <typename Strategy>
EstimatorRegistry::Row EstimatorRow(std::string name, std::string description) {
  auto find = internal::ExtraOf<typename Strategy::Options>(name);
  return internal::RowOf<Strategy>(std::move(name), std::move(description), std::move(find));
}

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_REGISTRY_H_
