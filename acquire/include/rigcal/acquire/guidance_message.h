#pragma once
// The live estimate (live_estimate.h) as the protocol's G (docs/protocol.md, "The live guidance
// G"): what LiveGuidance publishes, apart from its threads so that every state, the rejected one
// above all, can be checked without a solve.
//
// A rejected estimate (the quality gate failed) publishes its figures for diagnosis only: every
// `met` false, `enough` false, no `limiting`; LiveGuidance computes no suggestion for it.

#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/guidance/live_estimate.h"

namespace rigcal {

// G without update, history and suggestions (LiveGuidance adds them).
protocol::Guidance guidance_message(const LiveUncertainty& u, const RigConfig& rig);

// The worst camera's figures (the master's pose sigmas are 0 by definition) and n's sigma (null
// when fixed): a point of the history.
protocol::SigmaFigures worst_figures(const LiveUncertainty& u);

protocol::Suggestion suggestion_message(const PoseSuggestion& s, const RigConfig& rig);

}  // namespace rigcal
