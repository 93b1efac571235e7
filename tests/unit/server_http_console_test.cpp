// The console side of the HTTP server without sockets: the /ws ping frame layout, byte by byte
// against docs/protocol.md "Console WebSocket"; query strings; the control access rule; the
// backscatter curves; the shared display keys.

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "core/seabed/jackson.hpp"
#include "core/seabed/sediment.hpp"
#include "server/http_console.hpp"
#include "server/web_assets.hpp"

namespace echotwin::server {
namespace {

template <class T>
T at(const std::string& b, std::size_t off) {
  T v;
  std::memcpy(&v, b.data() + off, sizeof v);
  return v;
}

core::Ping sample_ping() {
  core::Ping p;
  p.number = 0x0102030405060708ULL;
  p.t_s = 1.7e9 + 0.25;
  p.fidelity = core::Fidelity::l1;
  p.settings.frequency_hz = 200000.0;
  p.settings.range_m = 20.0;
  p.settings.shift_m = 2.0;
  p.settings.gain = 7;
  p.range_start_m = 2.0;
  p.range_step_m = 0.02;
  p.samples_db = {-120.0f, -12.345f, 0.0f, 400.0f, -400.0f, std::nanf("")};
  p.true_depth_below_transducer_m = 12.5;
  p.roll_deg = 3.0;
  p.pitch_deg = -1.5;
  p.heave_m = 0.25;
  return p;
}

TEST(ServerHttpConsole, PingFrameHeaderFieldsAtTheirDocumentedOffsets) {
  core::Sounding s;
  s.depth_below_transducer_m = 12.4;
  s.transducer_draft_m = 2.5;
  s.keel_below_transducer_m = 0.7;
  s.shallow_alarm = true;
  const auto b = encode_console_ping(sample_ping(), s);
  ASSERT_EQ(b.size(), console_ping_header_bytes + 2 * 6);
  EXPECT_EQ(b.substr(0, 4), "ETP1");
  EXPECT_EQ(at<std::uint16_t>(b, 4), 84);
  EXPECT_EQ(at<std::uint16_t>(b, 6), 1);
  EXPECT_EQ(at<std::uint64_t>(b, 8), 0x0102030405060708ULL);
  EXPECT_EQ(static_cast<unsigned char>(b[8]), 0x08);  // little-endian on the wire
  EXPECT_DOUBLE_EQ(at<double>(b, 16), 1.7e9 + 0.25);
  EXPECT_DOUBLE_EQ(at<double>(b, 24), 200000.0);
  EXPECT_FLOAT_EQ(at<float>(b, 32), 2.0f);
  EXPECT_FLOAT_EQ(at<float>(b, 36), 0.02f);
  EXPECT_FLOAT_EQ(at<float>(b, 40), 20.0f);
  EXPECT_FLOAT_EQ(at<float>(b, 44), 2.0f);
  EXPECT_FLOAT_EQ(at<float>(b, 48), 12.4f);
  EXPECT_FLOAT_EQ(at<float>(b, 52), 2.5f);
  EXPECT_FLOAT_EQ(at<float>(b, 56), 0.7f);
  EXPECT_FLOAT_EQ(at<float>(b, 60), 12.5f);
  EXPECT_FLOAT_EQ(at<float>(b, 64), 3.0f);
  EXPECT_FLOAT_EQ(at<float>(b, 68), -1.5f);
  EXPECT_FLOAT_EQ(at<float>(b, 72), 0.25f);
  EXPECT_EQ(at<std::uint8_t>(b, 76), 7);
  EXPECT_EQ(at<std::uint8_t>(b, 77), has_depth | shallow_alarm | has_true_depth);
  EXPECT_EQ(at<std::uint8_t>(b, 78), 1);  // L1
  EXPECT_EQ(at<std::uint32_t>(b, 80), 6u);
}

TEST(ServerHttpConsole, SamplesAreHundredthsOfADbClampedAndNanIsTheFloor) {
  const auto b = encode_console_ping(sample_ping(), core::Sounding{});
  const std::size_t o = console_ping_header_bytes;
  EXPECT_EQ(at<std::int16_t>(b, o + 0), -12000);
  EXPECT_EQ(at<std::int16_t>(b, o + 2), -1235);  // -12.345 dB rounds to -12.35 (float -12.345 is just below)
  EXPECT_EQ(at<std::int16_t>(b, o + 4), 0);
  EXPECT_EQ(at<std::int16_t>(b, o + 6), 32767);
  EXPECT_EQ(at<std::int16_t>(b, o + 8), -32767);
  EXPECT_EQ(at<std::int16_t>(b, o + 10), -32767);
}

TEST(ServerHttpConsole, NoDepthIsNanAndFlagClear) {
  core::Ping p = sample_ping();
  p.true_depth_below_transducer_m.reset();
  const auto b = encode_console_ping(p, core::Sounding{});
  EXPECT_TRUE(std::isnan(at<float>(b, 48)));
  EXPECT_TRUE(std::isnan(at<float>(b, 60)));
  EXPECT_EQ(at<std::uint8_t>(b, 77), 0);
}

TEST(ServerHttpConsole, EmptyPingIsJustTheHeader) {
  core::Ping p;
  const auto b = encode_console_ping(p, core::Sounding{});
  EXPECT_EQ(b.size(), console_ping_header_bytes);
  EXPECT_EQ(at<std::uint32_t>(b, 80), 0u);
}

TEST(ServerHttpConsole, QueryStrings) {
  auto q = parse_query("from=1700000000&to=1700003600.5&format=csv&x=a%20b+c&flag&&");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->at("from"), "1700000000");
  EXPECT_EQ(q->at("to"), "1700003600.5");
  EXPECT_EQ(q->at("format"), "csv");
  EXPECT_EQ(q->at("x"), "a b c");
  EXPECT_EQ(q->at("flag"), "");
  EXPECT_TRUE(parse_query("")->empty());
  EXPECT_FALSE(parse_query("a=%4"));
  EXPECT_FALSE(parse_query("a=%zz"));
  EXPECT_FALSE(parse_query("a=%"));
  EXPECT_EQ(parse_query("t=%41%62")->at("t"), "Ab");
}

TEST(ServerHttpConsole, ControlAccessRule) {
  EXPECT_TRUE(control_allowed({true, ""}, ""));
  EXPECT_TRUE(control_allowed({true, "secret-token"}, "wrong"));
  EXPECT_FALSE(control_allowed({false, ""}, ""));
  EXPECT_FALSE(control_allowed({false, ""}, "anything"));
  EXPECT_TRUE(control_allowed({false, "secret-token"}, "secret-token"));
  EXPECT_FALSE(control_allowed({false, "secret-token"}, "secret-toke"));
  EXPECT_FALSE(control_allowed({false, "secret-token"}, "secret-tokenX"));
  EXPECT_FALSE(control_allowed({false, "secret-token"}, "Secret-token"));
  EXPECT_FALSE(control_allowed({false, "secret-token"}, ""));
}

TEST(ServerHttpConsole, BackscatterCurvesAreTheJacksonModelForTheSeedSediments) {
  const auto j = backscatter_curves_json(50000.0);
  ASSERT_TRUE(j);
  const auto& angles = (*j)["grazing_deg"];
  ASSERT_EQ(angles.size(), 180u);
  EXPECT_DOUBLE_EQ(angles.front().get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(angles.back().get<double>(), 90.0);
  const auto seeds = core::seed_sediments();
  ASSERT_EQ((*j)["sediments"].size(), seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const auto& s = (*j)["sediments"][i];
    EXPECT_EQ(s["name"], seeds[i].name);
    for (std::size_t k : {0u, 59u, 119u, 179u}) {
      const double g = angles[k].get<double>();
      EXPECT_NEAR(s["sb_db"][k].get<double>(), core::jackson_sb_db(seeds[i].params, 50000.0, g), 0.006) << s["name"] << " " << g;
    }
  }
  EXPECT_FALSE(backscatter_curves_json(10.0));
  EXPECT_FALSE(backscatter_curves_json(std::nan("")));
}

TEST(ServerHttpConsole, DisplayKeysAllOrNothing) {
  DisplaySettings d;
  nlohmann::json patch{{"palette", "ek500"}, {"brightness", "night"}, {"gain", 3}};
  EXPECT_FALSE(take_display_keys(patch, d));
  EXPECT_EQ(d.palette, "ek500");
  EXPECT_EQ(d.brightness, "night");
  EXPECT_EQ(patch, (nlohmann::json{{"gain", 3}}));  // the device keys stay for apply_settings
  nlohmann::json bad{{"palette", "fe800"}, {"brightness", "noon"}};
  const auto err = take_display_keys(bad, d);
  ASSERT_TRUE(err);
  EXPECT_NE(err->find("/brightness"), std::string::npos);
  EXPECT_EQ(d.palette, "ek500");  // unchanged: the whole patch was refused
  nlohmann::json wrong_type{{"palette", 3}};
  EXPECT_TRUE(take_display_keys(wrong_type, d));
  nlohmann::json ref{{"depth_reference", "keel"}};
  EXPECT_FALSE(take_display_keys(ref, d));
  EXPECT_EQ(d.depth_reference, "keel");
  nlohmann::json bad_ref{{"palette", "fe800"}, {"depth_reference", "bridge"}};
  EXPECT_EQ(take_display_keys(bad_ref, d), std::optional<std::string>("/depth_reference: must be \"transducer\", \"keel\" or \"surface\""));
  EXPECT_EQ(d.depth_reference, "keel");
  EXPECT_EQ(d.palette, "ek500");
}

TEST(ServerHttpConsole, TheConsoleIsEmbedded) {
  bool index = false;
  for (const auto& a : web_assets()) {
    EXPECT_EQ(a.path.front(), '/');
    if (a.path == "/index.html") {
      index = true;
      EXPECT_EQ(a.content_type, "text/html; charset=utf-8");
      EXPECT_NE(a.body.find("<html"), std::string_view::npos);
    }
  }
  EXPECT_TRUE(index);
}

}  // namespace
}  // namespace echotwin::server

namespace echotwin::server {
namespace {

// The worked example of docs/protocol.md "Console WebSocket", byte for byte.
TEST(ServerHttpConsole, TheDocumentedExampleFrame) {
  core::Ping p;
  p.number = 1;
  p.t_s = 1700000000.5;
  p.settings.frequency_hz = 50000.0;
  p.settings.range_m = 50.0;
  p.settings.shift_m = 0.0;
  p.settings.gain = 5;
  p.fidelity = core::Fidelity::l1;
  p.range_start_m = 0.0;
  p.range_step_m = 0.01;
  p.samples_db = {-60.0f, -12.34f};
  core::Sounding s;
  s.depth_below_transducer_m = 17.5;
  s.transducer_draft_m = 2.5;
  s.keel_below_transducer_m = 0.7;
  const auto b = encode_console_ping(p, s);
  static const char* expected =
      "4554503154000100010000000000000000002040fc54d94100000000006ae840"
      "000000000ad7233c0000484200000000"
      "00008c41000020403333333f0000c07f000000000000000000000000"
      "0501010002000000"
      "90e82efb";
  std::string hex;
  for (unsigned char c : b) {
    static const char* digits = "0123456789abcdef";
    hex += digits[c >> 4];
    hex += digits[c & 15];
  }
  EXPECT_EQ(hex, expected);
}

}  // namespace
}  // namespace echotwin::server
