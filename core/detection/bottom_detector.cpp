#include "core/detection/bottom_detector.hpp"

#include <algorithm>
#include <cmath>

namespace echotwin::core {

Detection BottomDetector::detect_in(const Ping& ping, const DetectorSettings& s, double lo_m, double hi_m) {
  Detection d;
  const std::size_t n = ping.samples_db.size();
  if (n == 0 || !(ping.range_step_m > 0.0)) return d;
  const double step = ping.range_step_m;
  auto index_of = [&](double r) { return (r - ping.range_start_m) / step; };
  const double ilo = std::max(0.0, std::ceil(index_of(std::max(lo_m, s.blanking_m))));
  const double ihi = std::min(static_cast<double>(n) - 1.0, std::floor(index_of(hi_m)));
  if (!(ilo <= ihi)) return d;
  const std::size_t k0 = static_cast<std::size_t>(ilo), k1 = static_cast<std::size_t>(ihi);
  std::size_t kp = k0;
  double best = -1e300;
  for (std::size_t k = k0; k <= k1; ++k) {
    const double v = ping.samples_db[k] - ping.gain_db;
    if (v > best) best = v, kp = k;
  }
  if (!(best >= s.min_peak_db)) return d;
  // The first echo, not the strongest: the bottom's multiples lie only 20 log |R_b| (3-9 dB on
  // sand and rock, acoustics.md §1.8) below it on a TVG'd display, and speckle (5.6 dB std) can
  // lift a multiple's peak above the first echo's. The bottom is the shallowest echo that comes
  // within first_echo_db of the strongest; its peak is the maximum over the next two pulse lengths.
  const double pulse_m = ping.settings.sound_speed_setting_mps * ping.settings.pulse_length_s / 2.0;
  {
    std::size_t kf = kp;
    for (std::size_t k = k0; k < kp; ++k)
      if (ping.samples_db[k] - ping.gain_db >= best - s.first_echo_db) {
        kf = k;
        break;
      }
    if (kf < kp) {
      const std::size_t span = static_cast<std::size_t>(std::ceil(2.0 * pulse_m / step)) + 1;
      const std::size_t end = std::min(k1, kf + span);
      kp = kf;
      for (std::size_t k = kf; k <= end; ++k)
        if (ping.samples_db[k] > ping.samples_db[kp]) kp = k;
      best = ping.samples_db[kp] - ping.gain_db;
    }
  }
  const double thr = best - s.backstep_db;
  // Walk back from the peak; speckle nulls inside the echo (shorter than a pulse length, over
  // which speckle is correlated) do not end it: up to `gap` samples below the threshold are
  // bridged ("maximum dropouts", Echoview's line picking).
  const std::size_t gap = static_cast<std::size_t>(std::clamp(std::ceil(pulse_m / step), 1.0, 1000.0));
  std::size_t k = kp, below = 0;
  for (std::size_t j = kp; j > k0 && below <= gap; --j) {
    if (ping.samples_db[j - 1] - ping.gain_db >= thr) {
      k = j - 1;
      below = 0;
    } else {
      ++below;
    }
  }
  double edge = ping.range_start_m + static_cast<double>(k) * step;
  if (k > 0) {
    // Interpolate the crossing in dB between sample k-1 (below) and k (at or above).
    const double below = ping.samples_db[k - 1] - ping.gain_db, above = ping.samples_db[k] - ping.gain_db;
    const double f = above > below ? (above - thr) / (above - below) : 0.0;
    edge -= std::clamp(f, 0.0, 1.0) * step;
  }
  d.depth_below_transducer_m = std::max(0.0, edge);
  d.peak_range_m = ping.range_start_m + static_cast<double>(kp) * step;
  d.peak_db = best;
  d.confidence = std::clamp((best - s.min_peak_db) / 20.0, 0.0, 1.0);
  return d;
}

Detection BottomDetector::detect_once(const Ping& ping, const DetectorSettings& s) {
  return detect_in(ping, s, 0.0, 1e300);
}

double BottomDetector::gate_m(double depth_m) const { return std::max(s_.gate_min_m, s_.gate_fraction * depth_m); }

Detection BottomDetector::update(const Ping& ping) {
  Detection d;
  if (track_m_) {
    const double gate = gate_m(*track_m_);
    d = detect_in(ping, s_, *track_m_ - gate, *track_m_ + gate);
    // The whole ping's first echo, when it lies outside the gate and is clearly stronger than what
    // the gate holds (or the gate holds nothing), is a candidate; seen twice, it is the bottom.
    const Detection wide = detect_in(ping, s_, 0.0, 1e300);
    const bool wide_elsewhere = wide.depth_below_transducer_m &&
                                std::fabs(*wide.depth_below_transducer_m - *track_m_) > gate &&
                                (!d.depth_below_transducer_m || wide.peak_db >= d.peak_db + s_.switch_db);
    if (d.depth_below_transducer_m && !wide_elsewhere) {
      // Agreement with the track raises confidence; a pick at the gate's edge lowers it.
      const double dev = std::fabs(*d.depth_below_transducer_m - *track_m_) / gate;
      d.confidence *= std::clamp(1.0 - 0.5 * dev, 0.3, 1.0);
      candidate_m_.reset();
    } else {
      const bool confirmed = wide_elsewhere && candidate_m_ &&
                             std::fabs(*wide.depth_below_transducer_m - *candidate_m_) <= gate_m(*candidate_m_);
      if (confirmed) {
        d = wide;
        d.confidence *= 0.7;  // a re-acquisition, like a fresh acquisition
        candidate_m_.reset();
      } else {
        // Until confirmed, the gate's echo (if any) stays the sounding.
        candidate_m_ = wide_elsewhere ? wide.depth_below_transducer_m : std::nullopt;
      }
    }
  } else {
    d = detect_in(ping, s_, 0.0, 1e300);
    d.confidence *= 0.7;  // a fresh acquisition
  }
  if (d.depth_below_transducer_m) {
    track_m_ = d.depth_below_transducer_m;
    misses_ = 0;
  } else if (track_m_ && ++misses_ >= s_.lost_after_pings) {
    track_m_.reset();
    candidate_m_.reset();
    misses_ = 0;
  }
  d.tracking = track_m_.has_value();
  d.pings_without_bottom = misses_;
  return d;
}

}  // namespace echotwin::core
