#include "core/ship/own_ship.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/geo/local_frame.hpp"

namespace echotwin::core {

namespace {

constexpr double seconds_per_day = 86400.0;
// Untimed sentences take receive time + a filtered clock offset; the filter can move their times
// back by a few tens of milliseconds. Less than this behind the track's last sample is "the same
// time", not "backwards".
constexpr double backwards_tolerance_s = 0.2;
// The input clock follows sentence times smoothly, but steps at once on a larger change (a new
// log, a simulator restart).
constexpr double clock_step_s = 2.0;
constexpr double clock_gain = 0.1;

bool is_angle(Quantity q) { return q == Quantity::heading || q == Quantity::cog; }

double lerp_angle_deg(double a, double b, double f) {
  double d = std::fmod(b - a + 540.0, 360.0) - 180.0;  // shorter arc, in (-180, 180]
  return wrap_360_deg(a + d * f);
}

bool matches(const std::string& rule, std::string_view v) { return rule.empty() || rule == v; }

}  // namespace

void OwnShipTracker::Track::push(const Sample& s) {
  if (count < depth) {
    ring[(head + count) % depth] = s;
    ++count;
  } else {
    ring[head] = s;
    head = (head + 1) % depth;
  }
}

bool OwnShipTracker::Track::insert(const Sample& s, bool& duplicate) {
  duplicate = false;
  // Older than all it holds: still its place while the track has room (it has kept everything
  // since it started), else too late.
  if (count == 0 || (count == depth && s.t_s < at(0).t_s - 1e-6)) return false;
  std::array<Sample, depth + 1> all{};
  std::size_t k = 0;
  bool placed = false;
  for (std::size_t i = 0; i < count; ++i) {
    const Sample& x = at(i);
    if (std::abs(x.t_s - s.t_s) <= 1e-6) {
      duplicate = true;
      return true;
    }
    if (!placed && s.t_s < x.t_s) {
      all[k++] = s;
      placed = true;
    }
    all[k++] = x;
  }
  if (!placed) all[k++] = s;
  // Full: the oldest goes (the new sample is not older than it, checked above).
  const std::size_t first = k > depth ? k - depth : 0;
  for (std::size_t i = first; i < k; ++i) ring[i - first] = all[i];
  head = 0;
  count = k - first;
  return true;
}

OwnShipTracker::OwnShipTracker(InputsConfig config) : config_(std::move(config)) {
  max_speed_kn_ = config_.plausibility.max_speed_kn;
  for (const auto& r : config_.sources)
    if (r.plausibility) max_speed_kn_ = std::max(max_speed_kn_, r.plausibility->max_speed_kn);
}

const PlausibilityLimits& OwnShipTracker::limits_for(const SourceInfo& src) const {
  const SourceRule* r = rule_for(src);
  return r && r->plausibility ? *r->plausibility : config_.plausibility;
}

const SourceRule* OwnShipTracker::rule_for(const SourceInfo& src) const {
  for (const auto& r : config_.sources)
    if (matches(r.sender, src.sender) && matches(r.tag_source, src.tag_source) && matches(r.talker, src.talker) &&
        matches(r.sentence, src.sentence))
      return &r;
  return nullptr;
}

double OwnShipTracker::assign_time(const SentenceTime& st, double receive_t_s) {
  if (st.date_epoch_s) date_epoch_s_ = st.date_epoch_s;
  std::optional<double> t;
  if (st.epoch_s) {
    t = st.epoch_s;
  } else if (st.time_of_day_s) {
    if (date_epoch_s_) {
      t = *date_epoch_s_ + *st.time_of_day_s;
      // Past midnight before the next dated sentence: the time of day wrapped, the date did not.
      if (last_timed_t_s_ && *t < *last_timed_t_s_ - seconds_per_day / 2 && !st.date_epoch_s) *t += seconds_per_day;
    } else {
      // No date yet: the day that puts the time nearest to where the input clock is.
      const double base = input_time_of(receive_t_s);
      const double day = std::floor(base / seconds_per_day) * seconds_per_day;
      double c = day + *st.time_of_day_s;
      if (c - base > seconds_per_day / 2) c -= seconds_per_day;
      else if (base - c > seconds_per_day / 2) c += seconds_per_day;
      t = c;
    }
  }
  if (!t) return input_time_of(receive_t_s);
  if (last_timed_t_s_ && *t < *last_timed_t_s_ && *last_timed_t_s_ - *t <= config_.max_time_jump_s) {
    // Late (delayed, reordered, replayed after a gap): its samples go in their place, but the input
    // clock keeps following the newest ship time, so pings stay on time.
    ++counters_.late_sentences;
    return *t;
  }
  last_timed_t_s_ = *t;
  const double offset = *t - receive_t_s;
  // Forward at once: a sentence newer than the clock says means the clock is behind the ship (the
  // freshest path of a jittery link; the end of a burst after a gap). Backward slowly (a drifting
  // ship clock), or at once past clock_step_s (a new log, a simulator restart).
  if (!clock_offset_s_ || offset > *clock_offset_s_ || *clock_offset_s_ - offset > clock_step_s) clock_offset_s_ = offset;
  else *clock_offset_s_ += clock_gain * (offset - *clock_offset_s_);
  return *t;
}

std::optional<std::string> OwnShipTracker::implausible(const SentenceObservations& obs, double receive_t_s,
                                                       const SourceInfo& src) const {
  const auto& l = limits_for(src);
  auto over = [](Quantity q, double v, double limit, const char* unit) {
    // Appended piece by piece: g++ 12 warns falsely (-Wrestrict) on chains of operator+.
    std::string why(quantity_name(q));
    why.append(" ").append(std::to_string(v)).append(" ").append(unit).append(" beyond +-").append(std::to_string(limit));
    return why;
  };
  for (std::size_t i = 0; i < obs.count; ++i) {
    const auto& o = obs.items[i];
    if (o.quantity == Quantity::position) {
      if (!std::isfinite(o.position.lat_deg) || !std::isfinite(o.position.lon_deg) || std::abs(o.position.lat_deg) > 90.0 ||
          std::abs(o.position.lon_deg) > 180.0)
        return std::string("position outside the globe");
      continue;
    }
    const double v = o.value;
    if (!std::isfinite(v)) return std::string(quantity_name(o.quantity)).append(" not a finite number");
    switch (o.quantity) {
      case Quantity::sog:
      case Quantity::stw:
        if (std::abs(v) > l.max_speed_kn) return over(o.quantity, v, l.max_speed_kn, "kn");
        break;
      case Quantity::rot:
        if (std::abs(v) > l.max_rot_deg_per_min) return over(o.quantity, v, l.max_rot_deg_per_min, "deg/min");
        break;
      case Quantity::roll:
        if (std::abs(v) > l.max_roll_deg) return over(o.quantity, v, l.max_roll_deg, "deg");
        break;
      case Quantity::pitch:
        if (std::abs(v) > l.max_pitch_deg) return over(o.quantity, v, l.max_pitch_deg, "deg");
        break;
      case Quantity::heave:
        if (std::abs(v) > l.max_heave_m) return over(o.quantity, v, l.max_heave_m, "m");
        break;
      default:
        break;
    }
  }
  // The sentence's own time against the receive clock: its full time, or the midnight of its date
  // (a time of day on it is at most a day later).
  auto check_time = [&](double t, double slack_s) -> std::optional<std::string> {
    if (!std::isfinite(t)) return std::string("time not a finite number");
    std::string why("time ");
    if (t - receive_t_s > l.max_future_s + slack_s)
      return why.append(std::to_string(static_cast<long long>(t - receive_t_s))).append(" s ahead of the receive clock");
    if (l.max_past_s > 0.0 && receive_t_s - t > l.max_past_s + slack_s)
      return why.append(std::to_string(static_cast<long long>(receive_t_s - t))).append(" s behind the receive clock");
    return std::nullopt;
  };
  if (obs.time.epoch_s)
    if (auto why = check_time(*obs.time.epoch_s, 0.0)) return why;
  if (obs.time.date_epoch_s)
    if (auto why = check_time(*obs.time.date_epoch_s, seconds_per_day)) return why;
  return std::nullopt;
}

double OwnShipTracker::observe(const SentenceObservations& obs, const SourceInfo& src, double receive_t_s) {
  ++counters_.sentences;
  if (!last_receive_t_s_ || receive_t_s > *last_receive_t_s_) last_receive_t_s_ = receive_t_s;
  const double t = assign_time(obs.time, receive_t_s);
  const bool timed = obs.time.epoch_s || obs.time.time_of_day_s;
  if (obs.count == 0) return t;
  const SourceRule* rule = rule_for(src);
  key_.clear();
  key_.append(src.sender).append("|").append(src.tag_source).append("|").append(src.talker).append("|").append(src.sentence);
  for (std::size_t i = 0; i < obs.count; ++i) {
    const auto& o = obs.items[i];
    Sample s{t, o.value, o.position};
    if (rule) {
      if (o.quantity == Quantity::roll) s.value *= rule->roll_sign;
      if (o.quantity == Quantity::pitch) s.value *= rule->pitch_sign;
      if (o.quantity == Quantity::heave) s.value *= rule->heave_sign;
    }
    feed(o.quantity, s, key_, rule ? rule->priority : 0, timed);
  }
  return t;
}

void OwnShipTracker::feed(Quantity q, const Sample& s, std::string_view key, int priority, bool timed) {
  Track& tr = tracks_[static_cast<std::size_t>(q)];
  if (tr.count > 0 && tr.holder != key) {
    const double silent_s = s.t_s - tr.newest().t_s;
    const bool holder_fresh = silent_s <= config_.stale_after_s && silent_s >= -config_.max_time_jump_s;
    if (holder_fresh && priority <= tr.priority) {
      ++counters_.superseded;
      return;
    }
    tr.count = 0;  // a new holder: never interpolate across two sources
  }
  if (tr.count > 0) {
    const double dt = s.t_s - tr.newest().t_s;
    if (std::abs(dt) > config_.max_time_jump_s) {
      ++counters_.time_jumps;
      tr.count = 0;
    } else if (dt < (timed ? -1e-6 : -backwards_tolerance_s)) {
      bool duplicate = false;
      if (!tr.insert(s, duplicate)) {
        ++counters_.time_backwards;
      } else if (duplicate) {
        ++counters_.duplicates;
      } else {
        ++counters_.reordered;
        ++counters_.observations;
        ++counters_.per_quantity[static_cast<std::size_t>(q)];
      }
      return;
    } else if (dt <= 0.0) {
      if (std::abs(dt) <= 1e-6) ++counters_.duplicates;
      // Same time (or within the clock jitter): the newer sentence replaces the value.
      Sample& last = tr.ring[(tr.head + tr.count - 1) % Track::depth];
      last.value = s.value;
      last.position = s.position;
      ++counters_.observations;
      ++counters_.per_quantity[static_cast<std::size_t>(q)];
      return;
    }
  }
  tr.push(s);
  if (tr.holder != key) tr.holder = std::string(key);
  tr.priority = priority;
  ++counters_.observations;
  ++counters_.per_quantity[static_cast<std::size_t>(q)];
}

void OwnShipTracker::set_position(GeoPoint p, double t_s) { feed(Quantity::position, Sample{t_s, 0.0, p}, "", 0); }
void OwnShipTracker::set_heading(double v, double t_s) { feed(Quantity::heading, Sample{t_s, v, {}}, "", 0); }
void OwnShipTracker::set_sog(double v, double t_s) { feed(Quantity::sog, Sample{t_s, v, {}}, "", 0); }
void OwnShipTracker::set_cog(double v, double t_s) { feed(Quantity::cog, Sample{t_s, v, {}}, "", 0); }

std::optional<double> OwnShipTracker::last_t_s() const {
  std::optional<double> t;
  for (const auto& tr : tracks_)
    if (tr.count > 0 && (!t || tr.newest().t_s > *t)) t = tr.newest().t_s;
  return t;
}

OwnShipState OwnShipTracker::state() const {
  OwnShipState st;
  auto latest = [&](Quantity q) -> std::optional<Timed<double>> {
    const Track& tr = tracks_[static_cast<std::size_t>(q)];
    if (tr.count == 0) return std::nullopt;
    return Timed<double>{tr.newest().value, tr.newest().t_s, false};
  };
  const Track& p = tracks_[static_cast<std::size_t>(Quantity::position)];
  if (p.count > 0) st.position = Timed<GeoPoint>{p.newest().position, p.newest().t_s, false};
  st.heading_deg = latest(Quantity::heading);
  st.sog_kn = latest(Quantity::sog);
  st.cog_deg = latest(Quantity::cog);
  st.rot_deg_per_min = latest(Quantity::rot);
  st.stw_kn = latest(Quantity::stw);
  st.roll_deg = latest(Quantity::roll);
  st.pitch_deg = latest(Quantity::pitch);
  st.heave_m = latest(Quantity::heave);
  return st;
}

std::optional<double> OwnShipTracker::value_at(Quantity q, double t) const {
  const Track& tr = tracks_[static_cast<std::size_t>(q)];
  if (tr.count == 0) return std::nullopt;
  if (t <= tr.at(0).t_s) return tr.at(0).value;
  const Sample& last = tr.newest();
  if (t >= last.t_s) {
    const double dt = std::min(t - last.t_s, config_.max_extrapolation_s);
    if (q == Quantity::heading && dt > 0.0) {
      // Dead reckoning of heading by the rate of turn, when it is known and fresh.
      const Track& r = tracks_[static_cast<std::size_t>(Quantity::rot)];
      if (r.count > 0 && std::abs(r.newest().t_s - last.t_s) <= config_.stale_after_s)
        return wrap_360_deg(last.value + r.newest().value / 60.0 * dt);
    }
    return last.value;
  }
  for (std::size_t i = 1; i < tr.count; ++i) {
    const Sample& b = tr.at(i);
    if (b.t_s < t) continue;
    const Sample& a = tr.at(i - 1);
    const double f = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 1.0;
    return is_angle(q) ? lerp_angle_deg(a.value, b.value, f) : a.value + (b.value - a.value) * f;
  }
  return last.value;
}

OwnShipState OwnShipTracker::state_at(double t) const {
  OwnShipState st;
  auto timed = [&](Quantity q) -> std::optional<Timed<double>> {
    const Track& tr = tracks_[static_cast<std::size_t>(q)];
    auto v = value_at(q, t);
    if (!v) return std::nullopt;
    const double t_last = tr.newest().t_s;
    return Timed<double>{*v, t_last, t - t_last > config_.stale_after_s};
  };
  st.heading_deg = timed(Quantity::heading);
  st.sog_kn = timed(Quantity::sog);
  st.cog_deg = timed(Quantity::cog);
  st.rot_deg_per_min = timed(Quantity::rot);
  st.stw_kn = timed(Quantity::stw);
  // Attitude ages out sooner than the rest, and then reads level: a held roll of 40 deg (or a
  // heave of 4 m) from a sensor that fell silent would bias every ping after it.
  auto attitude = [&](Quantity q) -> std::optional<Timed<double>> {
    auto v = timed(q);
    if (v && t - v->t_s > config_.attitude_stale_after_s) {
      v->value = 0.0;
      v->stale = true;
    }
    return v;
  };
  st.roll_deg = attitude(Quantity::roll);
  st.pitch_deg = attitude(Quantity::pitch);
  st.heave_m = attitude(Quantity::heave);

  const Track& p = tracks_[static_cast<std::size_t>(Quantity::position)];
  if (p.count > 0) {
    const Sample& last = p.newest();
    GeoPoint pos = last.position;
    if (t <= p.at(0).t_s) {
      pos = p.at(0).position;
    } else if (t < last.t_s) {
      for (std::size_t i = 1; i < p.count; ++i) {
        const Sample& b = p.at(i);
        if (b.t_s < t) continue;
        const Sample& a = p.at(i - 1);
        const double f = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 1.0;
        // Along the geodesic between the fixes: a blend of the degrees would cross the globe
        // between 179.9 E and 179.9 W, and cut the corner near a pole.
        pos = geodesic_between(a.position, b.position, f);
        break;
      }
    } else {
      // Dead reckoning from the last fix along COG at SOG, for at most max_extrapolation_s.
      const double dt = std::min(t - last.t_s, config_.max_extrapolation_s);
      if (dt > 0.0 && st.sog_kn && st.cog_deg && !st.sog_kn->stale && !st.cog_deg->stale) {
        // Never faster than anything afloat (the input limits already refuse such a SOG; the
        // highest of the scene's and its sources' limits, as any of them may hold SOG).
        const double sog_kn = std::clamp(st.sog_kn->value, 0.0, max_speed_kn_);
        const double d_m = knots_to_mps(sog_kn) * dt;
        // On the geodesic (GeographicLib): across a pole the latitude turns back below 90 and the
        // longitude jumps by 180; across the antimeridian it wraps (issue 18: a flat-earth step
        // gave latitudes over 90, NaN ping positions and longitudes beyond 180).
        pos = geodesic_direct(pos, st.cog_deg->value, d_m).point;
      }
    }
    pos = normalised(pos);
    st.position = Timed<GeoPoint>{pos, last.t_s, t - last.t_s > config_.stale_after_s};
  }
  return st;
}

}  // namespace echotwin::core
