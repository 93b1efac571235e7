// Golden test against gpsd: every line of every log in tests/data/nmea/gpsd-logs decodes or is
// refused for a stated reason, and where gpsd 3.22's .chk reports a value right after a sentence
// (TPV lat/lon, track, speed, depth; ATT heading, pitch, roll) ours agrees. The .chk files
// interleave each input sentence with the JSON gpsd emitted for it.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "protocol/nmea/decode.hpp"

using namespace echotwin::protocol;
namespace fs = std::filesystem;

namespace {

const fs::path logs_dir = fs::path(ECHOTWIN_TEST_DATA) / "nmea" / "gpsd-logs";

struct Compared {
  int position = 0, depth = 0, heading = 0, attitude = 0, course = 0;
};

std::optional<echotwin::core::GeoPoint> position_of(const Decoded& d) {
  if (auto* g = std::get_if<Gga>(&d)) return g->position;
  if (auto* r = std::get_if<Rmc>(&d)) return r->valid ? r->position : std::nullopt;
  if (auto* g = std::get_if<Gll>(&d)) return g->valid ? g->position : std::nullopt;
  if (auto* g = std::get_if<Gns>(&d)) return g->valid() ? g->position : std::nullopt;
  return std::nullopt;
}

void compare(const std::string& file, const std::string& line, const Decoded& d, const nlohmann::json& j, Compared& c) {
  const std::string cls = j.value("class", "");
  const std::string where = file + ": " + line;
  if (cls == "TPV") {
    if (auto p = position_of(d); p && j.contains("lat") && j.contains("lon")) {
      EXPECT_NEAR(p->lat_deg, j["lat"].get<double>(), 1e-8) << where;
      EXPECT_NEAR(p->lon_deg, j["lon"].get<double>(), 1e-8) << where;
      ++c.position;
    }
    if (auto* u = std::get_if<DepthUnits>(&d); u && u->depth_m && j.contains("depth")) {
      EXPECT_NEAR(*u->depth_m, j["depth"].get<double>(), 1e-3) << where;
      ++c.depth;
    }
    std::optional<double> cog, sog;
    if (auto* r = std::get_if<Rmc>(&d); r && r->valid) {
      cog = r->cog_deg;
      sog = r->sog_kn;
    }
    if (auto* v = std::get_if<Vtg>(&d); v && v->valid()) {
      cog = v->cog_true_deg;
      sog = v->speed_kn();
    }
    if (cog && j.contains("track")) {
      EXPECT_NEAR(*cog, j["track"].get<double>(), 1e-3) << where;
      ++c.course;
    }
    if (sog && j.contains("speed")) {
      EXPECT_NEAR(*sog * 1852.0 / 3600.0, j["speed"].get<double>(), 1e-3) << where;
    }
  } else if (cls == "ATT") {
    if (auto* h = std::get_if<Hdt>(&d); h && h->heading_deg && j.contains("heading")) {
      EXPECT_NEAR(*h->heading_deg, j["heading"].get<double>(), 1e-3) << where;
      ++c.heading;
    }
    if (auto* x = std::get_if<Xdr>(&d)) {
      for (std::size_t i = 0; i < x->count; ++i) {
        const auto a = xdr_attitude(x->measurements[i]);
        const char* key = a == XdrAttitude::roll ? "roll" : a == XdrAttitude::pitch ? "pitch" : nullptr;
        if (!key || !j.contains(key) || !x->measurements[i].value) continue;
        EXPECT_NEAR(*x->measurements[i].value, j[key].get<double>(), 1e-3) << where;
        ++c.attitude;
      }
    }
  }
}

}  // namespace

TEST(GpsdGolden, EveryLogAgreesWithGpsd) {
  Compared c;
  int logs = 0;
  std::map<std::string, int> refused;
  for (const auto& entry : fs::directory_iterator(logs_dir)) {
    if (entry.path().extension() != ".chk") continue;
    ++logs;
    std::ifstream in(entry.path());
    ASSERT_TRUE(in) << entry.path();
    const std::string file = entry.path().filename().string();
    std::string line;
    std::optional<Decoded> last;
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      if (line[0] == '{') {
        if (!last) continue;
        auto j = nlohmann::json::parse(line, nullptr, false);
        ASSERT_FALSE(j.is_discarded()) << file << ": " << line;
        compare(file, line, *last, j, c);
        continue;
      }
      last.reset();
      auto s = parse_sentence(line);
      if (!s) {
        // The only framing refusals in these real logs: Skytraq's over-long GGA/PSTI lines.
        EXPECT_EQ(s.error(), ParseError::too_long) << file << ": " << line;
        ++refused[std::string(parse_error_name(s.error()))];
        continue;
      }
      auto d = decode_sentence(*s);
      if (!d) {
        // Everything we decode is decoded cleanly; only sentence kinds we do not handle remain.
        EXPECT_EQ(d.error(), ParseError::unknown_sentence) << file << ": " << line;
        ++refused[std::string(parse_error_name(d.error()))];
        continue;
      }
      last = *d;
    }
  }
  EXPECT_EQ(logs, 9);
  // Enough agreement that a regression in any of these readers shows.
  EXPECT_GT(c.position, 300);
  // (gpsd reports only some sentences on their own, e.g. depth only with a fix, so these counts are
  // what the logs give: 71 depths, 21 headings, 47 courses when this was written.)
  EXPECT_GE(c.depth, 70);
  EXPECT_GE(c.heading, 20);
  EXPECT_GE(c.course, 40);
  EXPECT_GT(c.attitude, 10);
  EXPECT_GT(refused["too_long"], 0);
  EXPECT_GT(refused["unknown_sentence"], 0);
}
