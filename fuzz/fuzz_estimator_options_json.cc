// libFuzzer target: the estimator options JSON reader (estimators/estimator_options.h
// EstimatorOptionsFromJson, what `identify --config FILE.json` reads) on arbitrary
// bytes. Bad input must end in std::invalid_argument; accepted options must be valid and
// survive the round trip through EstimatorOptionsToJson unchanged.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/check.h"
#include "estimators/estimator_options.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hosmid::EstimatorOptions options;
  try {
    options = hosmid::EstimatorOptionsFromJson(text);
  } catch (const std::invalid_argument&) {
    return 0;  // bad input, reported
  }
  std::string why;
  HOSMID_CHECK(options.IsValid(&why));
  const std::string json = hosmid::EstimatorOptionsToJson(options);
  HOSMID_CHECK(hosmid::EstimatorOptionsToJson(hosmid::EstimatorOptionsFromJson(json)) == json);
  return 0;
}
