#ifndef HOSMID_ESTIMATORS_DIFFERENTIATOR_REQUEST_H_
#define HOSMID_ESTIMATORS_DIFFERENTIATOR_REQUEST_H_

// The differentiator a front end asks for — the `hosmid` commands (experiments/hosmid/)
// and the Python module (python/) — and the defaulting rules that depend on what the user
// gave: a command's defaults, the fields given over them (flags, keywords, a JSON config:
// all read through Fields(), core/differentiator_options.h), then the rule of the command
// (docs/differentiators.md, "Options"). Here, not in core: the rules are the front ends'
// policy, and this is the highest layer both front ends link.

#include <set>
#include <string>
#include <string_view>

#include "core/differentiator_options.h"

namespace hosmid {

/// What the user asked for: the options as read over a command's defaults, and the keys
/// (Fields()) of the fields given — the JSON keys and Python keywords; a command-line flag
/// counts as its field's key.
struct DifferentiatorRequest {
  DifferentiatorOptions options;
  std::set<std::string> given;

  bool Given(std::string_view key) const { return given.count(std::string(key)) > 0; }
};

/// `hosmid differentiate`'s (and hosmid.differentiate's) defaults: differentiator auto
/// (core/auto_differentiator.h), the automatic order, causal.
DifferentiatorOptions DefaultDifferentiateDifferentiatorOptions();

/// The differentiator `hosmid identify` uses unless told otherwise: complete records are
/// differentiated offline (mode offline: ChooseOfflineDifferentiator among forward–backward
/// Levant with the automatic order, Savitzky–Golay and the RTS smoother, by the held-out
/// residual), Taylor, automatic L (docs/estimators.md, docs/differentiators.md).
DifferentiatorOptions DefaultIdentifyDifferentiatorOptions();

/// identify's differentiator from its default and the user's flags (the CLI's and the
/// Python module's keywords, already applied to `options`): naming a differentiator or
/// an order without a mode asks for that differentiator itself, so the default mode
/// offline gives way — to forward–backward for levant and filtering (the setting
/// identify used before offline was its default: `--order 4` reproduces it), to causal
/// for the others (savitzky-golay, central-difference and rts-smoother are non-causal
/// already). An explicit mode, or no name and no order, leaves `options` as it is.
DifferentiatorOptions WithExplicitDifferentiatorChoice(DifferentiatorOptions options,
                                                       bool name_or_order_given, bool mode_given);

/// `hosmid differentiate`'s default (differentiator auto, the automatic order) when the
/// user named no differentiator: an explicit order (a number or best), mode
/// forward-backward, or a HOSM setting (`hosm_setting_given`: discretization, L, gains,
/// filtering order) asks for levant, whose options they are; otherwise `options` as they
/// are (mode offline makes its own choice whatever the name).
DifferentiatorOptions DefaultDifferentiatorGivesWay(DifferentiatorOptions options,
                                                    bool hosm_setting_given);

/// Whether the request names a HOSM setting for DefaultDifferentiatorGivesWay: the order,
/// a field of HosmOptions (Fields(OptionsVisitor&, HosmOptions&)) or the filtering order.
bool NamesHosmSetting(const DifferentiatorRequest& request);

/// What `hosmid differentiate` and hosmid.differentiate run: request.options, where no
/// differentiator was named DefaultDifferentiatorGivesWay applied; validated (throws
/// std::invalid_argument with the reason).
DifferentiatorOptions DifferentiateOptionsFor(const DifferentiatorRequest& request);

/// Whether the request names a differentiator or an order (WithExplicitDifferentiatorChoice's
/// name_or_order_given; IdentifyRequest::differentiator_named, estimators/identify.h).
bool NamesDifferentiatorOrOrder(const DifferentiatorRequest& request);

/// What `hosmid identify` and hosmid.identify run: WithExplicitDifferentiatorChoice of
/// request.options (NamesDifferentiatorOrOrder, a mode given); validated. The Identifier
/// of estimators/identify.h applies the same to its IdentifyRequest.
DifferentiatorOptions IdentifyOptionsFor(const DifferentiatorRequest& request);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_DIFFERENTIATOR_REQUEST_H_
