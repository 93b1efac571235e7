// Fidelity from demand and the degradation policy (server/demand.hpp): the level chosen from the
// shipped table for a budget and the consumers, and what each degradation step takes away.
#include <gtest/gtest.h>

#include "core/scene/scene.hpp"
#include "server/demand.hpp"
#include "server/hub.hpp"

using namespace echotwin;
using server::EchoLevel;

TEST(Demand, TheTableIsCheapestFirstAndL3IsItsReference) {
  const auto& t = server::level_table();
  ASSERT_EQ(t.size(), 5u);
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i - 1].level != EchoLevel::depth_only) {
      EXPECT_GT(t[i - 1].pings_per_s, t[i].pings_per_s) << i;
    }
  }
  EXPECT_EQ(t.back().level, EchoLevel::l3);
  EXPECT_EQ(t.back().depth_error_m, 0.0);
  EXPECT_EQ(t.back().echo_level_error_db, 0.0);
}

TEST(Demand, TheCheapestLevelWithinTheBudgetForTheConsumers) {
  core::AccuracyBudget b;  // 0.1 m, 1 dB
  EXPECT_EQ(server::choose_level(b, false).level, EchoLevel::depth_only);
  EXPECT_EQ(server::choose_level(b, true).level, EchoLevel::l1);  // 0.34 dB <= 1 dB
  b.echo_level_error_db = 0.32;
  EXPECT_EQ(server::choose_level(b, true).level, EchoLevel::l2);  // L1 0.34 dB, L2 0.31 dB
  b.echo_level_error_db = 0.2;
  EXPECT_EQ(server::choose_level(b, true).level, EchoLevel::l3);  // only L3 is within 0.2 dB
  EXPECT_EQ(server::choose_level(b, false).level, EchoLevel::depth_only) << "the echo limit needs a watcher";
  b.depth_error_m = 0.03;  // the chart's depth is 3.7 cm from L3's, L0's 4.7 cm, L1's 2.7 cm
  EXPECT_EQ(server::choose_level(b, false).level, EchoLevel::l1);
  b.depth_error_m = 0.02;  // L2's 1.4 cm
  EXPECT_EQ(server::choose_level(b, false).level, EchoLevel::l2);
  b.depth_error_m = 0.0;
  b.echo_level_error_db = 0.0;
  const auto c = server::choose_level(b, true);
  EXPECT_EQ(c.level, EchoLevel::l3);
  EXPECT_NE(c.reason.find("echogram watched"), std::string::npos) << c.reason;
}

TEST(Demand, DegradationStepsTakeFromTheUnwatchedFirstThenClutterThenLevel) {
  auto scene = core::embedded_default_scene();
  scene.echo.fidelity = core::Fidelity::l3;
  scene.echo.phenomena.layers.push_back({});
  server::Hub hub(scene);
  const auto at = [&](int step, bool watched) {
    hub.demand.degrade_step = step;
    hub.demand.console_clients = watched ? 1 : 0;
    return server::plan_ping(hub);
  };
  EXPECT_EQ(at(0, false).level, EchoLevel::l3);
  EXPECT_FALSE(at(0, false).degraded);
  EXPECT_EQ(at(1, false).level, EchoLevel::depth_only);
  EXPECT_EQ(at(1, true).level, EchoLevel::l3);
  EXPECT_TRUE(at(1, true).clutter);
  EXPECT_FALSE(at(2, true).clutter);
  EXPECT_EQ(at(2, true).level, EchoLevel::l3);
  EXPECT_EQ(at(3, true).level, EchoLevel::l2);
  EXPECT_EQ(at(4, true).level, EchoLevel::l1);
  EXPECT_EQ(at(5, true).level, EchoLevel::depth_only);
  EXPECT_TRUE(at(5, true).degraded);
  // Not below L1 by the level steps: an L1 scene keeps L1 until the last step.
  hub.scene.echo.fidelity = core::Fidelity::l1;
  EXPECT_EQ(at(4, true).level, EchoLevel::l1);
  EXPECT_EQ(server::output_deadline_s(1.0), 0.1);
}

TEST(Demand, SceneReadsAutoWithItsBudgetAndRefusesABudgetWithoutIt) {
  const auto s = core::parse_scene(
      R"({"schema": "echotwin.scene/1", "fidelity": "auto", "accuracy": {"depth_error_m": 0.05}})", "auto.json", ".");
  ASSERT_TRUE(s.fidelity_auto);
  EXPECT_EQ(s.fidelity_auto->depth_error_m, 0.05);
  EXPECT_EQ(s.fidelity_auto->echo_level_error_db, 1.0);
  EXPECT_EQ(s.echo.fidelity, core::Fidelity::l3) << "auto's ceiling";
  try {
    core::parse_scene(R"({"schema": "echotwin.scene/1", "fidelity": "L1", "accuracy": {}})", "fixed.json", ".");
    FAIL() << "a budget without auto was taken";
  } catch (const core::SceneError& e) {
    EXPECT_EQ(e.file(), "fixed.json");
    EXPECT_EQ(e.pointer(), "/accuracy");
  }
}
