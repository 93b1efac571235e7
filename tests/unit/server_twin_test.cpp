// Real versus twin (server/twin.hpp): offsets reconciled, pairing by ship time, the alarm's
// persistence and hysteresis.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/scene/scene.hpp"
#include "protocol/nmea/sentence.hpp"
#include "protocol/nmea/tag_block.hpp"
#include "server/daemon.hpp"
#include "server/hub.hpp"
#include "server/logbook.hpp"
#include "server/pipeline.hpp"
#include "server/twin.hpp"

using namespace echotwin::server;

namespace {
constexpr double draft = 2.5, keel = 3.2;

RealDepthReading dpt(double t, double d, std::optional<double> offset) { return {t, "DPT", d, offset, "", ""}; }
RealDepthReading dbt(double t, double d) { return {t, "DBT", d, std::nullopt, "", ""}; }
/// A twin configuration (config "ships"[i]."twin" present): without one nothing is compared.
TwinConfig twin_on() {
  TwinConfig c;
  c.enabled = true;
  return c;
}
}  // namespace

TEST(ServerTwin, OffsetsAreReconciledToDepthBelowTheSurface) {
  TwinConfig c = twin_on();
  c.real_transducer_draft_m = 4.0;
  c.real_keel_draft_m = 5.0;
  TwinMonitor m(c, draft, keel);
  EXPECT_DOUBLE_EQ(m.real_below_surface_m(dpt(0, 10.0, 1.5)), 11.5);   // + : transducer to waterline
  EXPECT_DOUBLE_EQ(m.real_below_surface_m(dpt(0, 10.0, -0.7)), 14.0);  // - : keel form, configured draft
  EXPECT_DOUBLE_EQ(m.real_below_surface_m(dpt(0, 10.0, std::nullopt)), 14.0);
  EXPECT_DOUBLE_EQ(m.real_below_surface_m(dbt(0, 10.0)), 14.0);
  EXPECT_DOUBLE_EQ(m.real_below_surface_m({0, "DBS", 10.0, std::nullopt, "", ""}), 10.0);
  EXPECT_DOUBLE_EQ(m.real_below_surface_m({0, "DBK", 10.0, std::nullopt, "", ""}), 15.0);
  // Defaults: the scene's drafts; the DPT offset ignored when told so.
  c = twin_on();
  c.use_dpt_offset = false;
  TwinMonitor d(c, draft, keel);
  EXPECT_DOUBLE_EQ(d.real_below_surface_m(dpt(0, 10.0, 1.5)), 12.5);
  EXPECT_DOUBLE_EQ(d.real_below_surface_m({0, "DBK", 10.0, std::nullopt, "", ""}), 13.2);
}

TEST(ServerTwin, OnlyTheConfiguredRealSourcesCount) {
  TwinConfig c = twin_on();
  c.real_sources = {"SD0002", "VD"};
  TwinMonitor m(c, draft, keel);
  m.on_twin(10.0, 20.0);
  m.on_twin(11.0, 20.0);
  RealDepthReading own{10.2, "DPT", 5.0, -0.7, "SD", "SD0001"};  // the twin's own output, looped back
  m.on_real(own);
  EXPECT_EQ(m.counters().not_real, 1u);
  EXPECT_FALSE(m.last_real());
  RealDepthReading by_tag{10.4, "DPT", 17.5, -0.7, "SD", "SD0002"};
  m.on_real(by_tag);
  RealDepthReading by_talker{10.6, "DBT", 17.5, std::nullopt, "VD", ""};
  m.on_real(by_talker);
  EXPECT_EQ(m.counters().pairs, 2u);
  EXPECT_DOUBLE_EQ(m.last_pair()->residual_m, 0.0);
}

TEST(ServerTwin, PairsByShipTimeWhicheverArrivesFirst) {
  TwinMonitor m(twin_on(), draft, keel);
  m.on_twin(100.0, 20.0);
  m.on_real(dbt(100.75, 18.0));  // no twin sounding after it yet: waits
  EXPECT_FALSE(m.last_pair());
  m.on_twin(101.0, 21.0);        // brackets it: twin 20.75 at 100.75
  ASSERT_TRUE(m.last_pair());
  EXPECT_DOUBLE_EQ(m.last_pair()->twin_depth_below_surface_m, 20.75);
  EXPECT_DOUBLE_EQ(m.last_pair()->real_depth_below_surface_m, 20.5);
  EXPECT_DOUBLE_EQ(m.last_pair()->residual_m, -0.25);
  // A real depth older than the newest pair, and one older than every twin sounding, are dropped.
  m.on_real(dbt(100.5, 0.0));
  EXPECT_DOUBLE_EQ(m.last_pair()->t_s, 100.75);
  EXPECT_EQ(m.counters().pairs, 1u);
  EXPECT_EQ(m.counters().unpaired, 1u);
  // No pair across a twin gap, or with a twin that had no depth.
  m.on_twin(110.0, 25.0);
  m.on_real(dbt(105.0, 22.5));
  EXPECT_EQ(m.counters().unpaired, 2u);
  m.on_twin(110.5, std::nullopt);
  m.on_real(dbt(110.25, 22.5));
  EXPECT_EQ(m.counters().unpaired, 3u);
  EXPECT_EQ(m.counters().pairs, 1u);
}

TEST(ServerTwin, AlarmRisesAfterThePersistenceAndClearsWithHysteresis) {
  TwinConfig c = twin_on();
  c.threshold_m = 1.0;
  c.raise_after_s = 10.0;
  c.clear_below_m = 0.5;
  c.clear_after_s = 5.0;
  TwinMonitor m(c, draft, keel);
  double t = 0.0;
  auto step = [&](double residual) {
    m.on_twin(t, 30.0);
    m.on_real(dbt(t, 30.0 - draft + residual));
    t += 1.0;
    return m.discrepancy();
  };
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(step(0.1));
  // Beyond the threshold for 10 s: the 11th sample (t - first = 10 s) raises it.
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(step(-3.0)) << i;
  EXPECT_TRUE(step(-3.0));
  EXPECT_EQ(m.counters().alarms_raised, 1u);
  // Between clear_below and threshold: held, and the run towards clearing has not begun.
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(step(0.8));
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(step(0.2)) << i;
  EXPECT_FALSE(step(0.2));
  // A short excursion does not raise it again.
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(step(2.0));
  EXPECT_FALSE(step(0.0));
  EXPECT_EQ(m.counters().alarms_raised, 1u);
}

TEST(ServerTwin, AGapInTheComparisonRestartsTheRun) {
  TwinConfig c = twin_on();
  c.raise_after_s = 10.0;
  c.max_pair_gap_s = 3.0;
  TwinMonitor m(c, draft, keel);
  auto at = [&](double t, double residual) {
    m.on_twin(t - 0.5, 30.0);
    m.on_twin(t + 0.5, 30.0);
    m.on_real(dbt(t, 30.0 - draft + residual));
    return m.discrepancy();
  };
  EXPECT_FALSE(at(0.0, 3.0));
  EXPECT_FALSE(at(1.0, 3.0));
  // 20 s after the first, but nothing was compared in between: the 10 s run starts again at 20.
  for (int t = 20; t < 30; ++t) EXPECT_FALSE(at(t, 3.0)) << t;
  EXPECT_TRUE(at(30.0, 3.0));
}

TEST(ServerTwin, WithoutATwinConfigurationDepthSentencesAreNotTheRealSounder) {
  // A bridge simulator sends its own model depth (Bridge Command: $SDDPT,<d>,,): a plain
  // simulator node compares nothing and never raises ALR 003.
  TwinMonitor m(TwinConfig{}, draft, keel);
  m.on_twin(10.0, 20.0);
  m.on_twin(11.0, 20.0);
  m.on_real(dbt(10.5, 5.0));
  EXPECT_EQ(m.counters().not_real, 1u);
  EXPECT_EQ(m.counters().real_depths, 0u);
  EXPECT_FALSE(m.last_real());
  // The config file's "twin" object, even empty, switches the comparison on.
  DaemonOptions o;
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","ships":[{}, {"twin":{}}]})", "fleet.json", ".");
  EXPECT_FALSE(o.ships().at(0).twin.enabled);
  EXPECT_TRUE(o.ships().at(1).twin.enabled);
}

TEST(ServerTwin, ConfigKeysAndTheirErrors) {
  DaemonOptions o;
  apply_config_text(o,
                    R"({"schema":"echotwin.daemon/1","ships":[{"twin":{"real_transducer_draft_m":1.8,
                        "threshold_m":2,"raise_after_s":4,"clear_after_s":3,"use_dpt_offset":false}}]})",
                    "fleet.json", ".");
  const auto t = o.ships().front().twin;
  EXPECT_EQ(t.real_transducer_draft_m, 1.8);
  EXPECT_FALSE(t.real_keel_draft_m);
  EXPECT_EQ(t.threshold_m, 2.0);
  EXPECT_EQ(t.raise_after_s, 4.0);
  EXPECT_EQ(t.clear_below_m, 0.5);
  EXPECT_EQ(t.clear_after_s, 3.0);
  EXPECT_FALSE(t.use_dpt_offset);
  auto error_of = [](const std::string& text) -> std::string {
    DaemonOptions d;
    try {
      apply_config_text(d, text, "fleet.json", ".");
    } catch (const ConfigError& e) {
      EXPECT_EQ(d.ship0_twin, TwinConfig{});  // nothing taken from a refused file's twin
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","ships":[{"twin":{"treshold_m":2}}]})"),
            "fleet.json: /ships/0/twin/treshold_m: unknown key");
  EXPECT_NE(error_of(R"({"schema":"echotwin.daemon/1","ships":[{"twin":{"threshold_m":1,"clear_below_m":1.5}}]})")
                .find("fleet.json: /ships/0/twin/clear_below_m: 1.5"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"schema":"echotwin.daemon/1","ships":[{"twin":{"raise_after_s":-1}}]})")
                .find("/ships/0/twin/raise_after_s: -1"),
            std::string::npos);
}

namespace {
// A point of the embedded world about 40 m deep, flat, far from the shoal (as server_control_test).
constexpr double deep_lat = 50.08, deep_lon = -10.05;

std::string tagged(double t_s, const std::string& body) {
  echotwin::protocol::TagBlock tb;
  tb.unix_time_s = t_s;
  return echotwin::protocol::format_tag_block(tb) + echotwin::protocol::frame_sentence(body);
}
std::string gga() {
  char b[96];
  const double lat_min = (deep_lat - 50.0) * 60.0, lon_min = (10.05 - 10.0) * 60.0;
  std::snprintf(b, sizeof b, "GPGGA,120000.00,50%08.5f,N,010%08.5f,W,1,10,0.9,0.0,M,50.0,M,,", lat_min, lon_min);
  return b;
}
std::string dpt_body(double below_transducer_m) {
  char b[64];
  std::snprintf(b, sizeof b, "SDDPT,%.2f,-0.70,50", below_transducer_m);
  return b;
}
bool has_alr(const NmeaBatch& b, const char* what) {
  for (const auto& s : b.sentences)
    if (s.find(what) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST(ServerTwin, ThroughTheHubOnAVirtualClock) {
  // The daemon's pipeline without sockets: datagrams into the ingest, pings, NMEA output and
  // logbook rows on a virtual clock. Real depth = the twin's, then 3 m shallower, then equal again;
  // then the input stops: a gap.
  Hub hub(echotwin::core::embedded_default_scene());
  TwinConfig c = twin_on();
  c.raise_after_s = 5.0;
  c.clear_after_s = 3.0;
  hub.set_twin_config(c);
  hub.started_t_s = 1000.0;
  NmeaOutputConfig out;
  out.hbt_interval_s = 0;
  std::optional<double> twin_below_transducer;
  int raised_at = -1, cleared_at = -1;
  std::vector<LogbookRow> rows;
  for (int i = 0; i < 110; ++i) {
    const double t = 1000.0 + 0.5 * i;
    const bool feeding = t < 1040.0;
    if (feeding && std::fmod(t, 1.0) == 0.0) {
      std::string d = tagged(t, gga()) + tagged(t, "HEHDT,0.0,T");
      if (twin_below_transducer) {
        const double shoal = t >= 1010.0 && t < 1025.0 ? 3.0 : 0.0;
        d += tagged(t, dpt_body(*twin_below_transducer - shoal));
      }
      hub.ingest.on_datagram(d, t);
    }
    ping_now(hub, t);
    if (!twin_below_transducer && hub.last_sounding.depth_below_transducer_m)
      twin_below_transducer = hub.last_sounding.depth_below_transducer_m;
    if (std::fmod(t, 1.0) == 0.0) {
      const auto b = nmea_output(hub, out, t);
      if (has_alr(b, ",003,A,V,CHART DISCREPANCY") && raised_at < 0) raised_at = i;
      if (has_alr(b, ",003,V,V,CHART DISCREPANCY") && raised_at >= 0 && cleared_at < 0) cleared_at = i;
      rows.push_back(logbook_row(hub, t + 0.5));
    }
  }
  ASSERT_TRUE(twin_below_transducer);
  // The keel-form DPT with the scene's draft: residual 0, then -3 m, then 0.
  EXPECT_GT(hub.twin.counters().pairs, 20u);
  // Raised 5 s (ship time) into the shoal at the first output after it; cleared 3 s after it.
  EXPECT_EQ(1000.0 + 0.5 * raised_at, 1015.0);
  EXPECT_EQ(1000.0 + 0.5 * cleared_at, 1028.0);
  auto row_at = [&](double t) {
    for (const auto& r : rows)
      if (r.t_s == t) return r;
    ADD_FAILURE() << "no row at " << t;
    return LogbookRow{};
  };
  EXPECT_NEAR(*row_at(1008).twin_residual_m, 0.0, 0.006);
  EXPECT_NEAR(*row_at(1020).twin_residual_m, -3.0, 0.006);
  EXPECT_NEAR(*row_at(1020).real_depth_below_surface_m, *twin_below_transducer + 2.5 - 3.0, 0.006);
  EXPECT_TRUE(row_at(1020).chart_alarm);
  EXPECT_FALSE(row_at(1030).chart_alarm);
  EXPECT_FALSE(row_at(1035).input_gap);
  // The gap: nothing after 1039 s; over 10 s (the scene's gap_after_s) later the pings are blank
  // and flagged, the rows marked, and the residual no longer published.
  EXPECT_TRUE(hub.last_sounding.input_gap);
  EXPECT_FALSE(hub.last_sounding.depth_below_transducer_m);
  EXPECT_EQ(hub.gaps, 1u);
  EXPECT_GT(hub.gap_pings, 0u);
  EXPECT_TRUE(row_at(1050).input_gap);
  EXPECT_NEAR(*row_at(1050).input_age_s, 11.5, 1e-9);
  EXPECT_FALSE(row_at(1050).twin_residual_m);
  EXPECT_FALSE(row_at(1050).depth_below_transducer_m);
  EXPECT_FALSE(row_at(1048).input_gap);  // 9.5 s: not yet
}
