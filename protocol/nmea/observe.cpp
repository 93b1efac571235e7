#include "protocol/nmea/observe.hpp"

namespace echotwin::protocol {

using core::Quantity;
using core::SentenceObservations;

namespace {

void opt_add(SentenceObservations& o, Quantity q, const std::optional<double>& v) {
  if (v) o.add(q, *v);
}

}  // namespace

void observe(const Gga& g, SentenceObservations& o) {
  o.time.time_of_day_s = g.utc_time_of_day_s;
  if (g.position) o.add_position(*g.position);  // quality 0 already dropped the position
}
void observe(const Rmc& r, SentenceObservations& o) {
  o.time.time_of_day_s = r.utc_time_of_day_s;
  // A date without its time (a damaged time field) would pair with another sentence's time of day.
  if (r.date && !r.time_unusable) o.time.date_epoch_s = utc_epoch_s(*r.date, 0.0);
  if (!r.valid) return;
  if (r.position) o.add_position(*r.position);
  opt_add(o, Quantity::sog, r.sog_kn);
  opt_add(o, Quantity::cog, r.cog_deg);
}
void observe(const Gll& g, SentenceObservations& o) {
  o.time.time_of_day_s = g.utc_time_of_day_s;
  if (g.valid && g.position) o.add_position(*g.position);
}
void observe(const Gns& g, SentenceObservations& o) {
  o.time.time_of_day_s = g.utc_time_of_day_s;
  if (g.valid() && g.position) o.add_position(*g.position);
}
void observe(const Hdt& h, SentenceObservations& o) { opt_add(o, Quantity::heading, h.heading_deg); }
void observe(const Hdg& h, SentenceObservations& o) { opt_add(o, Quantity::heading, h.true_heading_deg()); }
void observe(const Ths& t, SentenceObservations& o) {
  if (t.valid()) opt_add(o, Quantity::heading, t.heading_deg);
}
void observe(const Vtg& v, SentenceObservations& o) {
  if (!v.valid()) return;
  opt_add(o, Quantity::cog, v.cog_true_deg);
  opt_add(o, Quantity::sog, v.speed_kn());
}
void observe(const Vhw& v, SentenceObservations& o) {
  opt_add(o, Quantity::heading, v.heading_true_deg);
  if (v.stw_kn) o.add(Quantity::stw, *v.stw_kn);
  else if (v.stw_kmh) o.add(Quantity::stw, *v.stw_kmh / 1.852);
}
void observe(const Rot& r, SentenceObservations& o) {
  if (r.valid) opt_add(o, Quantity::rot, r.rate_deg_per_min);
}
void observe(const Zda& z, SentenceObservations& o) {
  o.time.epoch_s = z.utc_epoch_s();
  if (z.date) o.time.date_epoch_s = utc_epoch_s(*z.date, 0.0);
  if (!o.time.epoch_s) o.time.time_of_day_s = z.utc_time_of_day_s;
}
void observe(const Xdr& x, SentenceObservations& o) {
  // The first roll-like and the first pitch-like angle win: Zeus² sends HEEL and TRIM, pypilot
  // ROLL and PTCH, never both names for one angle in our captures.
  bool roll = false, pitch = false;
  for (std::size_t i = 0; i < x.count; ++i) {
    const auto& m = x.measurements[i];
    if (!m.value) continue;
    const auto a = xdr_attitude(m);
    if (a == XdrAttitude::roll && !roll) {
      o.add(Quantity::roll, *m.value);
      roll = true;
    } else if (a == XdrAttitude::pitch && !pitch) {
      o.add(Quantity::pitch, *m.value);
      pitch = true;
    }
  }
}
void observe(const Psxn23& p, SentenceObservations& o) {
  // Seapath roll is "+ port side up", i.e. starboard down: our sign. The research note says
  // Seapath and OpenCPN disagree; the per-source roll_sign in the scene settles it per site.
  opt_add(o, Quantity::heading, p.heading_deg);
  opt_add(o, Quantity::roll, p.roll_deg);
  opt_add(o, Quantity::pitch, p.pitch_deg);
  if (p.heave_down_m) o.add(Quantity::heave, -*p.heave_down_m);  // Seapath heave is + down
}
void observe(const Pashr& p, SentenceObservations& o) {
  o.time.time_of_day_s = p.utc_time_of_day_s;
  opt_add(o, Quantity::heading, p.heading_deg);
  opt_add(o, Quantity::roll, p.roll_deg);
  opt_add(o, Quantity::pitch, p.pitch_deg);
  opt_add(o, Quantity::heave, p.heave_m);
}
void observe(const PfecGpatt& p, SentenceObservations& o) {
  opt_add(o, Quantity::heading, p.heading_deg);
  opt_add(o, Quantity::pitch, p.pitch_deg);
  opt_add(o, Quantity::roll, p.roll_deg);
}
void observe(const Hrm& h, SentenceObservations& o) {
  if (h.valid) opt_add(o, Quantity::roll, h.heel_deg);  // heel + starboard down: our sign
}
// Depth, alarm and heartbeat sentences are our own outputs; they say nothing about the ship.
void observe(const Dpt&, SentenceObservations&) {}
void observe(const DepthUnits&, SentenceObservations&) {}
void observe(const Alr&, SentenceObservations&) {}
void observe(const Hbt&, SentenceObservations&) {}
// The datum is the ingest's to watch (server/ingest.hpp): it qualifies positions, it is not one.
void observe(const Dtm&, SentenceObservations&) {}
void observe(const Ignored&, SentenceObservations&) {}


core::SentenceObservations observations_of(const Decoded& d, const TagBlock* tag) {
  SentenceObservations o;
  std::visit([&o](const auto& v) { observe(v, o); }, d);
  if (tag && tag->unix_time_s) o.time.epoch_s = tag->unix_time_s;
  return o;
}

}  // namespace echotwin::protocol
