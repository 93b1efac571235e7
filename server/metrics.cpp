#include "server/metrics.hpp"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

// Set for this file by cmake/build_info.cmake.
#ifndef ECHOTWIN_BUILD_VERSION
#define ECHOTWIN_BUILD_VERSION "unknown"
#endif
#ifndef ECHOTWIN_BUILD_DDS
#define ECHOTWIN_BUILD_DDS 0
#endif

namespace echotwin::server {

std::string metric_value(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buf[32];
  // Integers up to 2^53 exactly as integers; other values with the fewest digits (15 to 17) that
  // read back as the same double, so 0.0025 stays "0.0025".
  if (v == std::floor(v) && std::fabs(v) < 9007199254740992.0) {
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    return buf;
  }
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

MetricsText::Family* MetricsText::find(std::string_view name) {
  for (auto& f : families_)
    if (f.name == name) return &f;
  return nullptr;
}

void MetricsText::family(std::string_view name, std::string_view type, std::string_view help) {
  if (find(name)) return;
  families_.push_back({std::string(name), std::string(type), std::string(help), {}});
}

void MetricsText::sample(std::string_view family, std::string_view series, std::string_view labels, double value) {
  Family* f = find(family);
  if (!f) {  // a sample of an undeclared family still goes out, once, as untyped
    this->family(family, "untyped", "");
    f = &families_.back();
  }
  f->samples += series;
  if (!labels.empty()) {
    f->samples += '{';
    f->samples += labels;
    f->samples += '}';
  }
  f->samples += ' ';
  f->samples += metric_value(value);
  f->samples += '\n';
}

void MetricsText::histogram(std::string_view family, std::string_view labels, const DurationHistogram& h) {
  const std::string name(family);
  const std::string sep = labels.empty() ? "" : ",";
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < h.upper_bounds_s.size(); ++i) {
    cumulative += h.counts[i];
    sample(family, name + "_bucket", std::string(labels) + sep + "le=\"" + metric_value(h.upper_bounds_s[i]) + "\"",
           static_cast<double>(cumulative));
  }
  sample(family, name + "_bucket", std::string(labels) + sep + "le=\"+Inf\"", static_cast<double>(h.count));
  sample(family, name + "_sum", labels, h.sum_s);
  sample(family, name + "_count", labels, static_cast<double>(h.count));
}

std::string MetricsText::text() const {
  std::string out;
  for (const auto& f : families_) {
    if (f.samples.empty()) continue;  // a family with no sample says nothing
    if (!f.help.empty()) out += "# HELP " + f.name + " " + f.help + "\n";
    out += "# TYPE " + f.name + " " + f.type + "\n";
    out += f.samples;
  }
  return out;
}

namespace {

/// The fields of /proc/self/stat after the command name (proc(5): field 3 onward), or empty.
std::vector<std::string> proc_stat_fields() {
  std::ifstream in("/proc/self/stat");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The command name (field 2) is in parentheses and may hold spaces: split after the last ')'.
  const auto close = all.rfind(')');
  if (close == std::string::npos) return {};
  std::istringstream rest(all.substr(close + 1));
  std::vector<std::string> f;
  for (std::string w; rest >> w;) f.push_back(w);
  return f;
}

/// System boot time (s, UTC epoch): /proc/stat "btime".
double boot_time_s() {
  std::ifstream in("/proc/stat");
  for (std::string key; in >> key;) {
    if (key == "btime") {
      double t = 0;
      in >> t;
      return t;
    }
    in.ignore(1 << 20, '\n');
  }
  return NAN;
}

}  // namespace

double open_fds() {
  // Linux 6.2 and later report the number of open descriptors as the size of /proc/self/fd: one
  // stat(), however many clients are connected. Older kernels report 0 there, and the directory is
  // walked instead (one entry a descriptor: about 2.5 ms of the io thread with 10^4 of them,
  // docs/performance.md "Metrics scrape").
  struct stat st {};
  if (::stat("/proc/self/fd", &st) == 0 && st.st_size > 0) return static_cast<double>(st.st_size);
  std::error_code ec;
  double fds = 0;
  for (std::filesystem::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end; it.increment(ec)) ++fds;
  return ec ? NAN : fds - 1;  // less the directory's own descriptor
}

void write_process_metrics(MetricsText& m) {
  m.family("echotwin_build_info", "gauge", "The running build: version, compiler, DDS bus (1, always).");
  std::string compiler = __VERSION__;
  for (auto& c : compiler)
    if (c == '"' || c == '\\') c = '\'';
  m.sample("echotwin_build_info",
           std::string("version=\"") + ECHOTWIN_BUILD_VERSION + "\",compiler=\"" + compiler + "\",dds=\"" +
               (ECHOTWIN_BUILD_DDS ? "on" : "off") + "\"",
           1);

  // proc(5): after the name, field 14 utime and 15 stime (clock ticks), 22 starttime (ticks after
  // boot), 23 vsize (bytes), 24 rss (pages). Index i here is field i + 3.
  const auto f = proc_stat_fields();
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double page = static_cast<double>(sysconf(_SC_PAGESIZE));
  auto field = [&](int n) { return f.size() > static_cast<std::size_t>(n - 3) ? std::stod(f[n - 3]) : NAN; };
  m.family("process_cpu_seconds_total", "counter", "Total user and system CPU time spent in seconds.");
  m.sample("process_cpu_seconds_total", "", (field(14) + field(15)) / ticks);
  m.family("process_resident_memory_bytes", "gauge", "Resident memory size in bytes.");
  m.sample("process_resident_memory_bytes", "", field(24) * page);
  m.family("process_virtual_memory_bytes", "gauge", "Virtual memory size in bytes.");
  m.sample("process_virtual_memory_bytes", "", field(23));
  m.family("process_start_time_seconds", "gauge", "Start time of the process since unix epoch in seconds.");
  m.sample("process_start_time_seconds", "", boot_time_s() + field(22) / ticks);
  m.family("process_open_fds", "gauge", "Number of open file descriptors.");
  m.sample("process_open_fds", "", open_fds());
  rlimit lim{};
  m.family("process_max_fds", "gauge", "Maximum number of open file descriptors.");
  m.sample("process_max_fds", "", getrlimit(RLIMIT_NOFILE, &lim) == 0 ? static_cast<double>(lim.rlim_cur) : NAN);
}

std::string join_labels(const std::string& a, const std::string& b) {
  return a.empty() ? b : b.empty() ? a : a + "," + b;
}

}  // namespace echotwin::server
