#ifndef HOSMID_EXPERIMENTS_SUPPORT_MULTISINE_H_
#define HOSMID_EXPERIMENTS_SUPPORT_MULTISINE_H_

// The docs/conventions.md §4 multisine's components, for the experiments' variants of it
// (new phases: exp_validation's held-out records, exp_excitation_design's random-phase and
// one-channel excitations): τ_c(s) = Σ_i a_i sin(2π f_ci s + φ_ci), as in
// core/excitation.cc MultisineExcitation (φ = {0.3, 1.0, 2.0}, {0.5, 1.5, 2.5} there).

namespace hosmid::experiments {

inline constexpr double kMultisineAmplitude[3] = {5e-3, 3e-3, 2e-3};  // a_i, N·m
inline constexpr double kMultisineFrequency[2][3] = {{0.31, 1.13, 2.71},
                                                     {0.23, 1.57, 2.93}};  // f_ci, Hz

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_MULTISINE_H_
