#include "experiments/hosmid/differentiator_flags.h"

namespace hosmid::cli {

DifferentiatorFlags::DifferentiatorFlags(CLI::App* command, const DifferentiatorOptions& defaults)
    : defaults_(defaults) {
  DifferentiatorOptions shown = defaults_;
  flags_ = std::make_unique<OptionFlags>(command,
                                         [&shown](OptionsVisitor& v) { Fields(v, shown); });
}

void DifferentiatorFlags::ApplyTo(DifferentiatorRequest* request) const {
  flags_->Apply([request](OptionsVisitor& v) { Fields(v, request->options); });
  request->given.merge(flags_->Given());
}

DifferentiatorRequest DifferentiatorFlags::Request() const {
  DifferentiatorRequest request{defaults_, {}};
  ApplyTo(&request);
  return request;
}

}  // namespace hosmid::cli
