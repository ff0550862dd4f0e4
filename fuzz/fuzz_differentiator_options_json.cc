// libFuzzer target: the differentiator options JSON reader (core/differentiator_options.h
// ReadDifferentiatorOptionsJson, what `differentiate --config FILE.json` reads) on
// arbitrary bytes, over differentiate's defaults. Bad input must end in
// std::invalid_argument; whatever is read survives the round trip through
// DifferentiatorOptionsToJson unchanged, and validation says yes or no without throwing.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/check.h"
#include "core/differentiator_options.h"
#include "estimators/differentiator_request.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hosmid::DifferentiatorOptions options = hosmid::DefaultDifferentiateDifferentiatorOptions();
  try {
    hosmid::ReadDifferentiatorOptionsJson(text, &options);
  } catch (const std::invalid_argument&) {
    return 0;  // bad input, reported
  }
  std::string why;
  if (options.IsValid(&why)) {
    hosmid::DifferentiatorRequest request{options, {}};
    hosmid::DifferentiateOptionsFor(request);
  }
  const std::string json = hosmid::DifferentiatorOptionsToJson(options);
  hosmid::DifferentiatorOptions again;
  hosmid::ReadDifferentiatorOptionsJson(json, &again);
  HOSMID_CHECK(again == options);
  HOSMID_CHECK(hosmid::DifferentiatorOptionsToJson(again) == json);
  return 0;
}
