#include "estimators/equation_error_details.h"

#include <fmt/format.h>

namespace hosmid {

void EquationErrorDetails::VisitFigures(const FigureVisitor& figure) const {
  auto optional = [&](const char* key, const auto& value) {
    if (value) figure(key, static_cast<double>(*value));
  };
  optional("law_of_gyroscope_samples", law_of_gyroscope_samples);
  optional("law_of_gyroscope_h", law_of_gyroscope_h);
  optional("law_of_gyroscope_ratio_spread", law_of_gyroscope_ratio_spread);
  optional("newton_iterations_Jy", newton_iterations_Jy);
  optional("newton_iterations_Jz", newton_iterations_Jz);
  optional("newton_initial_Jy", newton_initial_Jy);
  optional("newton_initial_Jz", newton_initial_Jz);
  optional("newton_residual_Jy", newton_residual_Jy);
  optional("newton_residual_Jz", newton_residual_Jz);
  optional("condition_number_newton_raphson", condition_number_newton_raphson);
  optional("condition_number_joint", condition_number_joint);
  optional("residual_rms_pitch_Nm", residual_rms_pitch_Nm);
  optional("residual_rms_yaw_Nm", residual_rms_yaw_Nm);
  if (paper_stages_failed) figure("paper_stages_failed", 1.0);
  optional("condition_number_eq9", condition_number_eq9);
  optional("condition_number_eq9_unscaled", condition_number_eq9_unscaled);
  for (std::size_t i = 0; i < eq9_samples.size(); ++i) {
    if (eq9_samples[i]) figure(fmt::format("eq9_sample_{}", i), *eq9_samples[i]);
  }
  optional("condition_number_eq11", condition_number_eq11);
  optional("condition_number_eq11_unscaled", condition_number_eq11_unscaled);
  optional("condition_number_separated_pitch", condition_number_separated_pitch);
  optional("condition_number_separated_yaw", condition_number_separated_yaw);
}

EquationErrorDetails& EquationErrorDetailsOf(Summary* s) {
  if (s->details.Get<EquationErrorDetails>() == nullptr) s->details.Set(EquationErrorDetails{});
  return *s->details.GetMutable<EquationErrorDetails>();
}

}  // namespace hosmid
