#pragma once
// The Prometheus text exposition (format 0.0.4) of /metrics: families written once each, whatever
// order the samples come in; a duration histogram; the build and the process.
//
// The format's rules this keeps (prometheus.io/docs/instrumenting/exposition_formats): all samples
// of one metric name form one group, with at most one HELP and one TYPE line before it; a
// histogram's _bucket series have cumulative counts, an le="+Inf" bucket equal to _count, and _sum.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace echotwin::server {

/// Ping durations (engine and bottom detection, s). The upper bounds: Prometheus' default client
/// buckets (5 ms .. 10 s), with 1 ms and 2.5 ms below them because a chart-only ping, or a short
/// range, takes well under 5 ms.
struct DurationHistogram {
  static constexpr std::array<double, 13> upper_bounds_s{0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
                                                         0.25,  0.5,    1.0,   2.5,  5.0,   10.0};
  std::array<std::uint64_t, upper_bounds_s.size()> counts{};  ///< per bucket, not cumulative
  std::uint64_t count = 0;
  double sum_s = 0.0;
  void observe(double seconds) {
    for (std::size_t i = 0; i < upper_bounds_s.size(); ++i)
      if (seconds <= upper_bounds_s[i]) {
        ++counts[i];
        break;
      }
    ++count;
    sum_s += seconds;
  }
};

/// Collects samples by family and writes each family once, in the order the families were first
/// declared. Labels are given as the text between the braces (`kind="nmea"`); values are written
/// exactly (integers as integers, NaN and infinities as the format spells them).
class MetricsText {
 public:
  /// Declares a family (type: counter, gauge, histogram, untyped). A second declaration of the
  /// same name is ignored, so a writer can declare inside a loop over ships.
  void family(std::string_view name, std::string_view type, std::string_view help);
  /// One sample of a declared family. For a histogram, `series` is the family name plus _bucket,
  /// _sum or _count.
  void sample(std::string_view family, std::string_view series, std::string_view labels, double value);
  void sample(std::string_view family, std::string_view labels, double value) { sample(family, family, labels, value); }
  /// A histogram's samples under one label set.
  void histogram(std::string_view family, std::string_view labels, const DurationHistogram& h);
  std::string text() const;

 private:
  struct Family {
    std::string name, type, help, samples;
  };
  Family* find(std::string_view name);
  std::vector<Family> families_;
};

/// A sample value as the text format writes it.
std::string metric_value(double v);
/// Two label lists joined with a comma, either possibly empty (`ship="0"` and `kind="nmea"`).
std::string join_labels(const std::string& a, const std::string& b);

/// echotwin_build_info (version, compiler, DDS bus on/off) and the process_* families Prometheus'
/// client libraries export (CPU seconds, resident and virtual memory, open and maximum file
/// descriptors, start time), read from /proc/self. Written once per scrape, whatever the ships.
void write_process_metrics(MetricsText& m);
/// The process's open file descriptors (process_open_fds), NaN when /proc cannot tell.
double open_fds();

}  // namespace echotwin::server
