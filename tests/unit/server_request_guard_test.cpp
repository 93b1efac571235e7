// Where a request comes from and who may guess tokens (server/http_console.hpp, issue 18 items 1
// and 3; docs/operations.md "Where requests come from", "Wrong tokens"), and the plausibility
// limits of the own-ship input (core/ship/own_ship.hpp, item 5; docs/scene.md "Plausibility").

#include <gtest/gtest.h>

#include "core/scene/scene.hpp"
#include "core/ship/own_ship.hpp"
#include "server/http_console.hpp"

using namespace echotwin;
using server::RequestOrigin;

TEST(RequestGuard, HostIsAnIpLiteralLocalhostOrAnAllowedName) {
  const server::OriginPolicy p{{"Bridge-PC.local"}, {}};
  for (const char* ok : {"127.0.0.1", "127.0.0.1:8080", "10.0.0.5:80", "[::1]", "[::1]:8080", "localhost",
                         "LOCALHOST:8080", "bridge-pc.local", "bridge-pc.local:8080"})
    EXPECT_TRUE(server::host_allowed(p, ok)) << ok;
  // A name that resolves to us but is not ours is DNS rebinding; malformed literals are names.
  for (const char* bad : {"", "evil.example", "evil.example:8080", "127.0.0.1.evil.example", "[evil]", "::1",
                          "bridge-pc.local.evil.example", "localhost.evil.example", "999.1.1.1"})
    EXPECT_FALSE(server::host_allowed(p, bad)) << bad;
}

TEST(RequestGuard, OriginIsNoneTheConsolesOwnAllowedOrForeign) {
  const server::OriginPolicy p{{}, {"https://ecdis.example:8443"}};
  EXPECT_EQ(server::classify_origin(p, "", "127.0.0.1:8080"), RequestOrigin::none);
  EXPECT_EQ(server::classify_origin(p, "http://127.0.0.1:8080", "127.0.0.1:8080"), RequestOrigin::same);
  EXPECT_EQ(server::classify_origin(p, "HTTP://LOCALHOST:8080", "localhost:8080"), RequestOrigin::same);
  EXPECT_EQ(server::classify_origin(p, "https://ecdis.example:8443", "127.0.0.1:8080"), RequestOrigin::allowed);
  // Another port of the same host is another origin; "null" (sandboxed pages, file:) is foreign.
  EXPECT_EQ(server::classify_origin(p, "http://127.0.0.1:9999", "127.0.0.1:8080"), RequestOrigin::foreign);
  EXPECT_EQ(server::classify_origin(p, "null", "127.0.0.1:8080"), RequestOrigin::foreign);
  EXPECT_EQ(server::classify_origin(p, "http://evil.example", "127.0.0.1:8080"), RequestOrigin::foreign);
  EXPECT_EQ(server::classify_origin(p, "https://ecdis.example", "127.0.0.1:8080"), RequestOrigin::foreign);
  // No Host: nothing is the console's own.
  EXPECT_EQ(server::classify_origin(p, "http://", ""), RequestOrigin::foreign);
}

TEST(RequestGuard, OnlyApplicationJsonIsAJsonBody) {
  for (const char* ok : {"application/json", "Application/JSON", "application/json; charset=utf-8", " application/json "})
    EXPECT_TRUE(server::is_json_content_type(ok)) << ok;
  // What a browser sends cross-site without a preflight ("simple" requests), and near misses.
  for (const char* bad : {"", "text/plain", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x",
                          "text/plain; application/json", "application/jsonp", "application/json-seq"})
    EXPECT_FALSE(server::is_json_content_type(bad)) << bad;
}

TEST(TokenGuard, TwoFreeMistakesThenDoublingLockoutsUpToAMinute) {
  server::TokenGuard g;
  const std::string a = "192.0.2.7";
  double t = 1000.0;
  EXPECT_EQ(g.check(a, "right-token", "typo-1", t), server::TokenGuard::Check::wrong);
  EXPECT_EQ(g.check(a, "right-token", "typo-2", t), server::TokenGuard::Check::wrong);
  EXPECT_EQ(g.locked_for_s(a, t), 0.0);
  EXPECT_EQ(g.check(a, "right-token", "guess", t), server::TokenGuard::Check::wrong);  // the third locks
  EXPECT_DOUBLE_EQ(g.locked_for_s(a, t), 1.0);
  // During the lock-out even the right token is not compared: a guesser learns nothing.
  EXPECT_EQ(g.check(a, "right-token", "right-token", t + 0.5), server::TokenGuard::Check::locked);
  EXPECT_EQ(g.refused_locked, 1u);
  double lock = 1.0;
  for (int i = 0; i < 10; ++i) {
    t += lock + 0.01;
    EXPECT_EQ(g.check(a, "right-token", "guess", t), server::TokenGuard::Check::wrong);
    lock = std::min(60.0, 2.0 * lock);
    EXPECT_NEAR(g.locked_for_s(a, t), lock, 1e-9) << i;
  }
  EXPECT_DOUBLE_EQ(lock, 60.0);
  // Another address is not affected; the right token (after the lock) clears the address.
  EXPECT_EQ(g.check("192.0.2.8", "right-token", "right-token", t), server::TokenGuard::Check::ok);
  t += 60.01;
  EXPECT_EQ(g.check(a, "right-token", "right-token", t), server::TokenGuard::Check::ok);
  EXPECT_EQ(g.check(a, "right-token", "typo", t), server::TokenGuard::Check::wrong);
  EXPECT_EQ(g.locked_for_s(a, t), 0.0);
  EXPECT_EQ(g.failures_total, 14u);
}

TEST(TokenGuard, MemoryIsBoundedWhenAddressesCycle) {
  server::TokenGuard g;
  for (int i = 0; i < 3; ++i) g.failed("10.0.0.0", 0.0);
  EXPECT_GT(g.locked_for_s("10.0.0.0", 0.5), 0.0);
  // A neighbour cycling through more source addresses than the table holds: the address quiet
  // longest is forgotten first, so the table never grows past max_addresses.
  for (std::size_t i = 1; i <= server::TokenGuard::max_addresses; ++i)
    g.failed("10.1." + std::to_string(i / 256) + "." + std::to_string(i % 256), 0.001 * static_cast<double>(i) / 1e4);
  EXPECT_EQ(g.locked_for_s("10.0.0.0", 0.5), 0.0);
}

TEST(Plausibility, EachQuantityBeyondItsLimitIsNamedAndTheRestPasses) {
  const core::OwnShipTracker t;
  const double now = 1797163230.0;
  auto one = [](core::Quantity q, double v) {
    core::SentenceObservations o;
    o.add(q, v);
    return o;
  };
  EXPECT_FALSE(t.implausible(one(core::Quantity::sog, 30.0), now));
  EXPECT_FALSE(t.implausible(one(core::Quantity::roll, -89.0), now));
  const auto sog = t.implausible(one(core::Quantity::sog, 1e6), now);
  ASSERT_TRUE(sog);
  EXPECT_NE(sog->find("sog"), std::string::npos);
  EXPECT_TRUE(t.implausible(one(core::Quantity::stw, 1e6), now));
  EXPECT_TRUE(t.implausible(one(core::Quantity::rot, 721.0), now));
  EXPECT_TRUE(t.implausible(one(core::Quantity::roll, 179.0), now));
  EXPECT_TRUE(t.implausible(one(core::Quantity::roll, 359.0), now));
  EXPECT_TRUE(t.implausible(one(core::Quantity::pitch, 89.0), now));
  EXPECT_TRUE(t.implausible(one(core::Quantity::heave, 16.0), now));
  EXPECT_TRUE(t.implausible(one(core::Quantity::heading, std::nan("")), now));
  core::SentenceObservations pos;
  pos.add_position({91.0, 0.0});
  EXPECT_TRUE(t.implausible(pos, now));
  // A time far ahead of the receive clock (a TAG c: of the year 33658, ZDA 9999).
  core::SentenceObservations future = one(core::Quantity::heading, 10.0);
  future.time.epoch_s = 1.0e12;
  EXPECT_TRUE(t.implausible(future, now));
  future.time.epoch_s = now + 3600.0;  // an hour: a mis-set time zone is no reason to refuse
  EXPECT_FALSE(t.implausible(future, now));
  // Limits are the configured ones.
  core::InputsConfig c;
  c.plausibility.max_speed_kn = 40.0;
  EXPECT_TRUE(core::OwnShipTracker(c).implausible(one(core::Quantity::sog, 45.0), now));
}

TEST(Plausibility, DeadReckoningNeverRunsFasterThanTheSpeedLimit) {
  core::InputsConfig c;
  c.plausibility.max_speed_kn = 40.0;
  core::OwnShipTracker t(c);
  t.set_position({0.0, 0.0}, 0.0);
  t.set_sog(1e6, 0.0);  // fed directly (the ingest refuses it): the cap still holds
  t.set_cog(90.0, 0.0);
  const double east_m = t.state_at(2.0).position->value.lon_deg * 111319.49;  // m per degree at the equator
  EXPECT_NEAR(east_m, 2.0 * 40.0 * 1852.0 / 3600.0, 0.01);
}

TEST(Plausibility, ASourceRuleOverridesTheSceneWideLimitsForItsSourceOnly) {
  const core::Scene scene = core::parse_scene(R"({"schema":"echotwin.scene/1","inputs":{
      "sources":[{"tag_source":"GP0001","plausibility":{"max_speed_kn":20}},
                 {"talker":"YX","plausibility":{"max_roll_deg":30}}],
      "plausibility":{"max_speed_kn":50,"max_heave_m":5}}})",
                                              "limits.json", ".");
  const core::OwnShipTracker t(scene.inputs);
  const double now = 1797163230.0;
  core::SentenceObservations sog;
  sog.add(core::Quantity::sog, 25.0);
  const core::SourceInfo gp1{"", "GP0001", "GP", "VTG"}, gp2{"", "GP0002", "GP", "VTG"};
  EXPECT_TRUE(t.implausible(sog, now, gp1));   // its own 20 kn
  EXPECT_FALSE(t.implausible(sog, now, gp2));  // the scene's 50 kn
  EXPECT_EQ(t.limits_for(gp1).max_speed_kn, 20.0);
  // Keys a rule does not give keep the scene-wide values, whatever the key order in the file.
  EXPECT_EQ(t.limits_for(gp1).max_heave_m, 5.0);
  EXPECT_EQ(t.limits_for(core::SourceInfo{"", "", "YX", "XDR"}).max_roll_deg, 30.0);
  EXPECT_EQ(t.limits_for(core::SourceInfo{"", "", "YX", "XDR"}).max_speed_kn, 50.0);
  EXPECT_EQ(t.limits_for(core::SourceInfo{"", "", "AP", "XDR"}).max_roll_deg, 90.0);
}

TEST(Plausibility, ABadKeyInASourceRulesLimitsNamesFileKeyAndReason) {
  auto error = [](const std::string& rule) {
    try {
      core::parse_scene(R"({"schema":"echotwin.scene/1","inputs":{"sources":[)" + rule + "]}}", "limits.json", ".");
    } catch (const core::SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string unknown = error(R"({"talker":"YX","plausibility":{"max_rol_deg":30}})");
  EXPECT_NE(unknown.find("limits.json"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("/inputs/sources/0/plausibility/max_rol_deg"), std::string::npos) << unknown;
  const std::string range = error(R"({"talker":"YX","plausibility":{"max_roll_deg":500}})");
  EXPECT_NE(range.find("/inputs/sources/0/plausibility/max_roll_deg"), std::string::npos) << range;
  EXPECT_NE(range.find("180"), std::string::npos) << range;
  const std::string type = error(R"({"talker":"YX","plausibility":30})");
  EXPECT_NE(type.find("/inputs/sources/0/plausibility"), std::string::npos) << type;
}
