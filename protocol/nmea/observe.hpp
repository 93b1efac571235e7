#pragma once
// Decoded sentence -> what it says about the own ship (core/ship/observation.hpp): pure mapping,
// with the sign conventions of each sentence turned into ours (roll + starboard down, pitch + bow
// up, heave + up). Per-source sign corrections on top of this are the estimator's (scene
// "inputs").

#include "core/ship/observation.hpp"
#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/tag_block.hpp"

namespace echotwin::protocol {

/// Observations and time of one sentence; a TAG block's c: (if any) gives the full time.
core::SentenceObservations observations_of(const Decoded& d, const TagBlock* tag = nullptr);

}  // namespace echotwin::protocol
