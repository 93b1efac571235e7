#include "core/detection/bottom_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace echotwin::core {

std::size_t noise_block_samples(std::size_t samples) {
  // 64 samples: the mean intensity of 64 exponential samples scatters by 1/sqrt(64) = 12.5 %
  // (+-0.5 dB); fewer on short pings so that the windows fit.
  return std::clamp<std::size_t>(samples / 16, 8, 64);
}

std::vector<float> noise_profile(const Ping& ping) { return noise_profile(ping.samples_db, ping, 0); }

std::vector<float> noise_profile(const std::vector<float>& x, const Ping& ping, std::size_t first) {
  const std::size_t n = x.size();
  std::vector<float> out(n);
  if (n == 0) return out;
  first = std::min(first, n - 1);
  const std::size_t w = noise_block_samples(n);
  // Mean intensity (linear, then dB) of the window of up to w samples ending before sample e (and
  // starting at first or later), for every e; NaN where fewer than 4 samples make it. Summed
  // directly, not by prefix differences, which lose a -150 dB noise floor behind a +20 dB
  // near-field echo.
  std::vector<double> lin(n);
  for (std::size_t k = 0; k < n; ++k) lin[k] = std::pow(10.0, x[k] / 10.0);
  auto start_of = [&](std::size_t e) { return std::max(first, e > w ? e - w : 0); };
  std::vector<double> mean_db(n + 1, std::nan(""));
  for (std::size_t e = first + 4; e <= n; ++e) {
    const std::size_t a = start_of(e);
    double sum = 0.0;
    for (std::size_t j = a; j < e; ++j) sum += lin[j];
    mean_db[e] = 10.0 * std::log10(std::max(sum / static_cast<double>(e - a), 1e-300));
  }
  auto centre_of = [&](std::size_t e) { return 0.5 * (static_cast<double>(start_of(e)) + static_cast<double>(e) - 1.0); };
  // The guard keeps an echo's own rise (one pulse length plus the transducer's and receiver's
  // smoothing, acoustics.md §1.5) out of the window its noise is estimated from.
  const double step = ping.range_step_m > 0.0 ? ping.range_step_m : 1.0;
  const double pulse_m = ping.settings.sound_speed_setting_mps * ping.settings.pulse_length_s / 2.0;
  const std::size_t guard = static_cast<std::size_t>(std::clamp(std::ceil(1.5 * pulse_m / step), 1.0, static_cast<double>(n)));
  for (std::size_t k = 0; k < n; ++k) {
    if (k < first + guard + 4) {
      // Nothing (or almost nothing) before it past the blanking: the window a guard after it.
      // After TVG noise rises with range, so this overstates the noise of the first few samples,
      // never understates it.
      const std::size_t e = std::min(n, std::max(k, first) + guard + w);
      out[k] = static_cast<float>(std::isnan(mean_db[e]) ? x[k] : mean_db[e]);
      continue;
    }
    const std::size_t eb = k - guard;  // window B ends a guard before k
    double est = mean_db[eb];
    const double cb = centre_of(eb);
    // The rise along the range (20 log R + 2 alpha R after TVG): from window A two widths before
    // B (when A is a whole window past the blanking), or from B's own two halves near the start
    // of the ping; never falling.
    double slope = 0.0;
    if (eb >= first + 3 * w + 4) {
      slope = (est - mean_db[eb - 2 * w]) / (cb - centre_of(eb - 2 * w));
    } else if (eb >= first + 8) {
      const std::size_t a = start_of(eb), h = (eb - a) / 2;
      double s1 = 0.0, s2 = 0.0;
      for (std::size_t j = a; j < a + h; ++j) s1 += lin[j];
      for (std::size_t j = a + h; j < eb; ++j) s2 += lin[j];
      const double n1 = static_cast<double>(h), n2 = static_cast<double>(eb - a - h);
      slope = 10.0 * std::log10(std::max(s2 / n2, 1e-300) / std::max(s1 / n1, 1e-300)) / (0.5 * (n1 + n2));
    }
    est += std::max(0.0, slope) * (static_cast<double>(k) - cb);
    out[k] = static_cast<float>(est);
  }
  return out;
}

ZeroLineEnd zero_line_end(const std::vector<float>& x, const Ping& ping) {
  ZeroLineEnd z;
  const std::size_t n = x.size();
  z.first_sample = n;
  if (n == 0 || !(ping.range_step_m > 0.0)) return z;
  const double step = ping.range_step_m;
  // The pulse lasts c tau / 2 of device range (a time: the device's sound-speed setting); nothing
  // is received before its end (the transmitter drives the transducer).
  const double pulse_m = ping.settings.sound_speed_setting_mps * ping.settings.pulse_length_s / 2.0;
  const double from = std::ceil((pulse_m - ping.range_start_m) / step);
  std::size_t k = static_cast<std::size_t>(std::clamp(from, 0.0, static_cast<double>(n - 1)));
  const std::size_t k_pulse = k;
  // The ring-down falls monotonically (an exponential, unspeckled: the transducer's own decay,
  // 121 dB/m at 50 kHz with Q = 15, acoustics.md §1.5), and the ceiling holds it flat while it is
  // above it; it stops falling where noise or an echo takes over.
  // Equal samples continue the walk only on that flat top (the ping's strongest level, before any
  // fall): a flat run anywhere else is a floor (a noise-free image, L0's -120 dB), not a ring-down,
  // and walking over it would blank everything down to the first echo.
  const float top = *std::max_element(x.begin(), x.end());
  bool fell = false;
  while (k + 1 < n) {
    if (x[k + 1] < x[k]) {
      fell = true;
    } else if (!(x[k + 1] == x[k] && !fell && x[k] >= top)) {
      break;
    }
    ++k;
  }
  z.first_sample = k;
  z.level_db = x[k];
  // Its fall per sample over the last few samples before (up to a pulse length, at least 2): the
  // extrapolation a later echo must stand out of. Near the noise the fall flattens, so the slope
  // is if anything too shallow: the extrapolated ring-down too strong, never too weak.
  const std::size_t span = static_cast<std::size_t>(std::max(2.0, std::ceil(pulse_m / step)));
  const std::size_t j = k > k_pulse + span ? k - span : k_pulse;
  if (k >= j + 2 && x[j] > x[k]) z.ring_slope_db = (static_cast<double>(x[k]) - x[j]) / static_cast<double>(k - j);
  return z;
}

BottomDetector::Prepared BottomDetector::prepare(const Ping& ping, std::vector<float> x) {
  Prepared pp;
  pp.zero = zero_line_end(x, ping);
  pp.noise = noise_profile(x, ping, pp.zero.first_sample);
  pp.x = std::move(x);
  return pp;
}

Detection BottomDetector::detect_in(const Ping& ping, const DetectorSettings& s, double lo_m, double hi_m) {
  return detect_in(ping, prepare(ping, ping.samples_db), s, lo_m, hi_m);
}

Detection BottomDetector::detect_in(const Ping& ping, const Prepared& pp, const DetectorSettings& s, double lo_m,
                                    double hi_m) {
  Detection d;
  const std::vector<float>& noise = pp.noise;
  const auto& x = pp.x;
  const std::size_t n = x.size();
  if (n == 0 || !(ping.range_step_m > 0.0) || noise.size() != n) return d;
  const double step = ping.range_step_m;
  auto index_of = [&](double r) { return (r - ping.range_start_m) / step; };
  // The blanking: the zero line's end (the pulse and its ring-down), and at least the floor.
  const double ilo = std::max({0.0, std::ceil(index_of(std::max(lo_m, s.blanking_m))), static_cast<double>(pp.zero.first_sample)});
  const double ihi = std::min(static_cast<double>(n) - 1.0, std::floor(index_of(hi_m)));
  if (!(ilo <= ihi)) return d;
  const std::size_t k0 = static_cast<std::size_t>(ilo), k1 = static_cast<std::size_t>(ihi);
  const double pulse_m = ping.settings.sound_speed_setting_mps * ping.settings.pulse_length_s / 2.0;
  // Past the blanking the ring-down's tail still falls at its measured rate: an echo there must
  // stand min_snr_db out of it as out of the noise (the ring-down is not an echo; a bottom at
  // 0.6 m on the 50 kHz 10 m scale rises some 60 dB out of it, acoustics.md §1.5).
  auto background = [&](std::size_t k) {
    double b = noise[k];
    if (pp.zero.ring_slope_db < 0.0 && k >= pp.zero.first_sample)
      b = std::max(b, pp.zero.level_db + pp.zero.ring_slope_db * static_cast<double>(k - pp.zero.first_sample));
    return b;
  };
  // Echo shape: half a pulse length of samples (at least one) above noise + min_snr - shape_db.
  const std::size_t shape_n = static_cast<std::size_t>(std::max(1.0, std::floor(0.5 * pulse_m / step)));
  auto candidate = [&](std::size_t k) {
    if (!(x[k] >= s.min_peak_db) || !(x[k] - background(k) >= s.min_snr_db)) return false;
    if (shape_n <= 1) return true;
    const double floor_db = s.min_snr_db - s.shape_db;
    std::size_t a = k, b = k;
    while (a > k0 && b - a + 1 < shape_n && x[a - 1] - background(a - 1) >= floor_db) --a;
    while (b + 1 < n && b - a + 1 < shape_n && x[b + 1] - background(b + 1) >= floor_db) ++b;
    return b - a + 1 >= shape_n;
  };
  std::size_t kp = k0;
  double best = -1e300;
  for (std::size_t k = k0; k <= k1; ++k)
    if (x[k] > best && candidate(k)) best = x[k], kp = k;
  if (best == -1e300) return d;
  if (std::isfinite(pp.near_m)) {
    // Tracking: the candidate nearest the track (its leading edge), its peak the maximum of the
    // candidates over the next two pulse lengths. Within the gate (15 % of the depth) there is no
    // multiple of the bottom, but there can be another sounder's pulse that passed rejection.
    std::size_t kn = kp;
    double dist = 1e300;
    for (std::size_t k = k0; k <= k1; ++k) {
      const double dk = std::fabs(ping.range_start_m + static_cast<double>(k) * step - pp.near_m);
      if (dk < dist && candidate(k)) dist = dk, kn = k;
    }
    const std::size_t span = static_cast<std::size_t>(std::ceil(2.0 * pulse_m / step)) + 1;
    const std::size_t end = std::min(k1, kn + span);
    kp = kn;
    for (std::size_t k = kn; k <= end; ++k)
      if (x[k] > x[kp] && candidate(k)) kp = k;
    best = x[kp];
  } else
  // The first echo, not the strongest: the bottom's multiples lie only 20 log |R_b| (3-9 dB on
  // sand and rock, acoustics.md §1.8) below it on a TVG'd display, and speckle (5.6 dB std) can
  // lift a multiple's peak above the first echo's. The bottom is the shallowest candidate that
  // comes within first_echo_db of the strongest; its peak is the maximum over the next two pulse
  // lengths.
  {
    std::size_t kf = kp;
    for (std::size_t k = k0; k < kp; ++k)
      if (x[k] >= best - s.first_echo_db && candidate(k)) {
        kf = k;
        break;
      }
    if (kf < kp) {
      const std::size_t span = static_cast<std::size_t>(std::ceil(2.0 * pulse_m / step)) + 1;
      const std::size_t end = std::min(k1, kf + span);
      kp = kf;
      for (std::size_t k = kf; k <= end; ++k)
        if (x[k] > x[kp]) kp = k;
      best = x[kp];
    }
  }
  const double thr = best - s.backstep_db;
  // Walk back from the peak; speckle nulls inside the echo (shorter than a pulse length, over
  // which speckle is correlated) do not end it: up to `gap` samples below the threshold are
  // bridged ("maximum dropouts", Echoview's line picking).
  const std::size_t gap = static_cast<std::size_t>(std::clamp(std::ceil(pulse_m / step), 1.0, 1000.0));
  std::size_t k = kp, below = 0;
  for (std::size_t j = kp; j > k0 && below <= gap; --j) {
    if (x[j - 1] >= thr) {
      k = j - 1;
      below = 0;
    } else {
      ++below;
    }
  }
  double edge = ping.range_start_m + static_cast<double>(k) * step;
  if (k > 0) {
    // Interpolate the crossing in dB between sample k-1 (below) and k (at or above).
    const double lo = x[k - 1], hi = x[k];
    const double f = hi > lo ? (hi - thr) / (hi - lo) : 0.0;
    edge -= std::clamp(f, 0.0, 1.0) * step;
  }
  // A first echo hidden in the ring-down (a bottom under about 0.4 m at 50 kHz on the shortest
  // pulse, where it rises less than min_snr_db out of the ring-down) stops the ring-down's fall
  // well above the background after it (the noise estimate a guard after the blanking's end, which
  // holds any volume scatter there), where a ring-down that meets the noise or the water's scatter
  // stops at its level (the noise's own fluctuation stops it within some 13 dB, acoustics.md
  // §1.11, under min_snr_db). If the pick then lies past that point, it may be the hidden echo's
  // multiple (at 2 R1 + d): no depth, not a wrong one. A pick at the blanking's end is the echo
  // that rose there.
  {
    const std::size_t f = pp.zero.first_sample;
    const double tol_m = std::max(pulse_m, 2.0 * step);
    const double blank_end_m = ping.range_start_m + static_cast<double>(f) * step;
    if (f < n && x[f] - noise[f] >= s.min_snr_db && edge > blank_end_m + tol_m) return Detection{};
  }
  d.depth_below_transducer_m = std::max(0.0, edge);
  d.peak_range_m = ping.range_start_m + static_cast<double>(kp) * step;
  d.peak_db = best - ping.gain_db;
  // The SNR against the noise before the echo (the leading edge's estimate ends a guard before
  // the echo; the peak's would hold the echo's own rise).
  d.snr_db = best - noise[k];
  d.confidence = std::clamp((d.snr_db - s.min_snr_db) / s.confident_over_db, s.min_confidence, 1.0);
  return d;
}

Detection BottomDetector::detect_once(const Ping& ping, const DetectorSettings& s) {
  return detect_in(ping, s, 0.0, 1e300);
}

double BottomDetector::gate_m(double depth_m) const { return std::max(s_.gate_min_m, s_.gate_fraction * depth_m); }

double BottomDetector::same_range_m(double range_m) const {
  return std::max(s_.gate_min_m, s_.same_range_fraction * range_m);
}

bool BottomDetector::staggered(const Ping& ping) const {
  return s_.reject_second_trace && ping.settings.ping_interval_s > 0.0 && ping.settings.ping_stagger_s > 0.0;
}

std::vector<float> BottomDetector::reject_interference(const Ping& ping, bool& applied) const {
  std::vector<float> x = ping.samples_db;
  applied = false;
  const std::size_t n = x.size();
  if (!s_.reject_interference || n == 0 || !(ping.range_step_m > 0.0)) return x;
  const double step = ping.range_step_m;
  const double half = std::max(s_.interference_window_m, 2.0 * step);
  // The strongest level (gain removed) either reference had within +-half of each sample's range;
  // -inf where neither covers it.
  std::vector<float> ref(n, -std::numeric_limits<float>::infinity());
  bool any = false;
  // Staggered transmissions: the previous ping only. The one before it followed an interval of the
  // same length as this ping's, so a second-trace echo stands where it stood there, while it
  // jumps by c s (>= 0.2 x the range scale) from the previous one.
  const std::size_t refs = staggered(ping) ? std::min<std::size_t>(1, previous_.size()) : previous_.size();
  for (std::size_t i = 0; i < refs; ++i) {
    const Reference& r = previous_[i];
    if (r.frequency_hz != ping.settings.frequency_hz || r.tvg != ping.settings.tvg || !(r.range_step_m > 0.0)) continue;
    if (!(ping.t_s >= r.t_s && ping.t_s - r.t_s <= s_.interference_max_age_s)) continue;
    const long m = static_cast<long>(r.samples_db.size());
    for (std::size_t k = 0; k < n; ++k) {
      const double range = ping.range_start_m + static_cast<double>(k) * step;
      const long a = std::max(0L, static_cast<long>(std::ceil((range - half - r.range_start_m) / r.range_step_m)));
      const long b = std::min(m - 1, static_cast<long>(std::floor((range + half - r.range_start_m) / r.range_step_m)));
      for (long j = a; j <= b; ++j) ref[k] = std::max(ref[k], r.samples_db[static_cast<std::size_t>(j)]);
      if (a <= b) any = true;
    }
  }
  if (!any) return x;
  applied = true;
  const float gain = static_cast<float>(ping.gain_db);
  for (std::size_t k = 0; k < n; ++k)
    if (std::isfinite(ref[k])) x[k] = std::min(x[k], ref[k] + gain);
  return x;
}

void BottomDetector::keep_reference(const Ping& ping) {
  if (!s_.reject_interference) return;
  Reference r;
  r.t_s = ping.t_s;
  r.frequency_hz = ping.settings.frequency_hz;
  r.range_start_m = ping.range_start_m;
  r.range_step_m = ping.range_step_m;
  r.tvg = ping.settings.tvg;
  r.samples_db = ping.samples_db;
  for (float& v : r.samples_db) v -= static_cast<float>(ping.gain_db);
  // Two pings: a bottom lost in one ping (a bubble drop-out) is back at once in the next (not
  // under a stagger, where only the previous ping is a reference).
  if (previous_.size() >= 2) previous_.pop_back();
  previous_.insert(previous_.begin(), std::move(r));
}

Detection BottomDetector::update(const Ping& ping) {
  Detection d;
  bool persistent = false;
  Prepared pp = prepare(ping, reject_interference(ping, persistent));
  pp.persistent = persistent;
  keep_reference(ping);
  const bool stagger = staggered(ping);
  std::optional<double> wide_pick;  // this ping's whole-range pick, for the next ping's comparison
  if (track_m_) {
    const double gate = gate_m(*track_m_);
    pp.near_m = *track_m_;
    d = detect_in(ping, pp, s_, *track_m_ - gate, *track_m_ + gate);
    pp.near_m = std::numeric_limits<double>::quiet_NaN();
    // The whole ping's first echo, when it lies outside the gate and is clearly stronger than what
    // the gate holds (or the gate holds nothing), is a candidate; seen twice, it is the bottom.
    const Detection wide = detect_in(ping, pp, s_, 0.0, 1e300);
    wide_pick = wide.depth_below_transducer_m;
    const bool wide_elsewhere = wide.depth_below_transducer_m &&
                                std::fabs(*wide.depth_below_transducer_m - *track_m_) > gate &&
                                (!d.depth_below_transducer_m || wide.peak_db >= d.peak_db + s_.switch_db);
    if (d.depth_below_transducer_m && !wide_elsewhere) {
      // Agreement with the track raises confidence; a pick at the gate's edge lowers it.
      const double dev = std::fabs(*d.depth_below_transducer_m - *track_m_) / gate;
      d.confidence *= std::clamp(1.0 - 0.5 * dev, 0.3, 1.0);
      candidate_m_.reset();
    } else {
      // Seen again in the next ping (both after interference rejection, so one pulse that passed it
      // by landing where the ping before had one does not move the track): within same_range_m
      // when staggered, not the gate (a second-trace echo's jump can be smaller than the gate on a
      // deep scale), else within the gate.
      const double agree_m = candidate_m_ ? (stagger ? same_range_m(*candidate_m_) : gate_m(*candidate_m_)) : 0.0;
      const bool confirmed = wide_elsewhere && candidate_m_ &&
                             std::fabs(*wide.depth_below_transducer_m - *candidate_m_) <= agree_m;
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
    d = detect_in(ping, pp, s_, 0.0, 1e300);
    wide_pick = d.depth_below_transducer_m;
    // Staggered: a fresh bottom counts once the previous ping (the other interval) put it in the
    // same place (interference rejection has checked that sample by sample, within
    // interference_window_m); a second-trace echo has jumped by c s in between.
    if (stagger && !pp.persistent && d.depth_below_transducer_m &&
        !(last_pick_m_ && std::fabs(*d.depth_below_transducer_m - *last_pick_m_) <= same_range_m(*d.depth_below_transducer_m)))
      d = Detection{};
    d.confidence *= 0.7;  // a fresh acquisition
  }
  last_pick_m_ = wide_pick;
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
