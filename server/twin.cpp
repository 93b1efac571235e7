#include "server/twin.hpp"

#include <cmath>
#include <iterator>

namespace echotwin::server {

namespace {
// Bounds on what is kept: 128 twin soundings is a minute of pings at the fastest rate; 64 real
// depths waiting for the twin's ping of their time is a minute of a 1 Hz sounder.
constexpr std::size_t max_twin = 128;
constexpr std::size_t max_real = 64;
}  // namespace

TwinMonitor::TwinMonitor(TwinConfig config, double scene_transducer_draft_m, double scene_keel_draft_m)
    : config_(config),
      real_draft_m_(config.real_transducer_draft_m.value_or(scene_transducer_draft_m)),
      real_keel_m_(config.real_keel_draft_m.value_or(scene_keel_draft_m)) {}

double TwinMonitor::real_below_surface_m(const RealDepthReading& r) const {
  if (r.kind == "DBS") return r.depth_m;
  if (r.kind == "DBK") return r.depth_m + real_keel_m_;
  // DPT field 2 (IEC 61162-1): + transducer to waterline, - transducer to keel, 0 or empty = the
  // depth is below the transducer. Only the waterline form tells the real draft.
  if (r.kind == "DPT" && config_.use_dpt_offset && r.dpt_offset_m && *r.dpt_offset_m > 0.0)
    return r.depth_m + *r.dpt_offset_m;
  return r.depth_m + real_draft_m_;  // DPT (keel form or no offset), DBT: below the transducer
}

void TwinMonitor::on_real(const RealDepthReading& r) {
  if (!std::isfinite(r.t_s) || !std::isfinite(r.depth_m)) return;
  if (!config_.enabled) {
    ++counters_.not_real;
    return;
  }
  if (!config_.real_sources.empty()) {
    bool real = false;
    for (const auto& s : config_.real_sources) real = real || s == r.talker || (!r.tag_source.empty() && s == r.tag_source);
    if (!real) {
      ++counters_.not_real;
      return;
    }
  }
  ++counters_.real_depths;
  const double d = real_below_surface_m(r);
  if (!last_real_ || r.t_s >= last_real_->t_s) {
    TwinPair p;
    p.t_s = r.t_s;
    p.real_depth_below_surface_m = d;
    last_real_ = p;
  }
  if (last_ && r.t_s <= last_->t_s) {
    // Older than the newest pair (a late or repeated sentence): the alarm never steps back in time.
    ++counters_.unpaired;
    return;
  }
  auto it = real_.end();
  while (it != real_.begin() && std::prev(it)->t_s > r.t_s) --it;
  if (it != real_.begin() && std::abs(std::prev(it)->t_s - r.t_s) < 1e-6) {
    ++counters_.unpaired;  // a duplicate of a depth already waiting
    return;
  }
  real_.insert(it, RealSample{r.t_s, d});
  while (real_.size() > max_real) {
    real_.pop_front();
    ++counters_.unpaired;
  }
  pair_pending();
}

void TwinMonitor::on_twin(double t_s, std::optional<double> depth_below_surface_m) {
  if (!std::isfinite(t_s)) return;
  if (!twin_.empty() && t_s < twin_.back().t_s - config_.max_pair_gap_s) {
    // The input clock went back (a new log): what was kept belongs to another time line.
    twin_.clear();
    counters_.unpaired += real_.size();
    real_.clear();
    last_.reset();
    last_real_.reset();
    beyond_since_t_s_.reset();
    within_since_t_s_.reset();
  }
  if (!twin_.empty() && t_s <= twin_.back().t_s) return;
  twin_.push_back(TwinSample{t_s, depth_below_surface_m});
  while (twin_.size() > max_twin) twin_.pop_front();
  pair_pending();
}

void TwinMonitor::pair_pending() {
  while (!real_.empty() && !twin_.empty()) {
    const RealSample r = real_.front();
    if (r.t_s < twin_.front().t_s) {
      real_.pop_front();
      ++counters_.unpaired;
      continue;
    }
    std::size_t b = 0;
    while (b < twin_.size() && twin_[b].t_s < r.t_s) ++b;
    if (b == twin_.size()) return;  // the twin's ping of this time has not run yet
    const TwinSample& hi = twin_[b];
    const TwinSample& lo = hi.t_s == r.t_s || b == 0 ? hi : twin_[b - 1];
    real_.pop_front();
    if (hi.t_s - lo.t_s > config_.max_pair_gap_s || !lo.depth_m || !hi.depth_m) {
      ++counters_.unpaired;
      continue;
    }
    const double f = hi.t_s > lo.t_s ? (r.t_s - lo.t_s) / (hi.t_s - lo.t_s) : 0.0;
    TwinPair p;
    p.t_s = r.t_s;
    p.real_depth_below_surface_m = r.depth_m;
    p.twin_depth_below_surface_m = *lo.depth_m + (*hi.depth_m - *lo.depth_m) * f;
    p.residual_m = p.real_depth_below_surface_m - p.twin_depth_below_surface_m;
    ++counters_.pairs;
    step_alarm(p);
    last_ = p;
  }
}

void TwinMonitor::step_alarm(const TwinPair& p) {
  if (last_ && p.t_s - last_->t_s > config_.max_pair_gap_s) {
    // No comparison for a while: a run towards raising or clearing starts again.
    beyond_since_t_s_.reset();
    within_since_t_s_.reset();
  }
  const double a = std::abs(p.residual_m);
  if (a > config_.threshold_m) {
    if (!beyond_since_t_s_) beyond_since_t_s_ = p.t_s;
    within_since_t_s_.reset();
  } else if (a < config_.clear_below_m) {
    if (!within_since_t_s_) within_since_t_s_ = p.t_s;
    beyond_since_t_s_.reset();
  } else {
    beyond_since_t_s_.reset();
    within_since_t_s_.reset();
  }
  if (!alarm_ && beyond_since_t_s_ && p.t_s - *beyond_since_t_s_ >= config_.raise_after_s - 1e-9) {
    alarm_ = true;
    ++counters_.alarms_raised;
  } else if (alarm_ && within_since_t_s_ && p.t_s - *within_since_t_s_ >= config_.clear_after_s - 1e-9) {
    alarm_ = false;
  }
}

}  // namespace echotwin::server
