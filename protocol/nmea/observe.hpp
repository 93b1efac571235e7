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

/// What each decoded type says, one overload per type of Decoded (a new sentence declares its own
/// in its header).
void observe(const Gga& g, core::SentenceObservations& o);
void observe(const Rmc& r, core::SentenceObservations& o);
void observe(const Gll& g, core::SentenceObservations& o);
void observe(const Gns& g, core::SentenceObservations& o);
void observe(const Hdt& h, core::SentenceObservations& o);
void observe(const Hdg& h, core::SentenceObservations& o);
void observe(const Ths& t, core::SentenceObservations& o);
void observe(const Vtg& v, core::SentenceObservations& o);
void observe(const Vhw& v, core::SentenceObservations& o);
void observe(const Rot& r, core::SentenceObservations& o);
void observe(const Zda& z, core::SentenceObservations& o);
void observe(const Xdr& x, core::SentenceObservations& o);
void observe(const Psxn23& p, core::SentenceObservations& o);
void observe(const Pashr& p, core::SentenceObservations& o);
void observe(const PfecGpatt& p, core::SentenceObservations& o);
void observe(const Hrm& h, core::SentenceObservations& o);
void observe(const Dpt& d, core::SentenceObservations& o);
void observe(const DepthUnits& d, core::SentenceObservations& o);
void observe(const Alr& a, core::SentenceObservations& o);
void observe(const Hbt& h, core::SentenceObservations& o);
void observe(const Dtm& d, core::SentenceObservations& o);
void observe(const Ignored& i, core::SentenceObservations& o);

}  // namespace echotwin::protocol
