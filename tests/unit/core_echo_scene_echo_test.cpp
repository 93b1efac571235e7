// The scene-to-echo wiring (core/echo/scene_echo.hpp) and the engine's sediment tables: every
// catalogue sediment draws its own echo whether or not it was listed at creation, built once per
// channel and sediment from any thread; the charts' sediments and point targets reach the setup;
// a sediment the catalogue lacks is a scene error naming it; the lever arm moves the face
// vertically under roll and pitch.

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "core/chart/chart_stack.hpp"
#include "core/echo/scene_echo.hpp"
#include "core/geo/local_frame.hpp"
#include "core/scene/scene.hpp"
#include "core/seabed/sediment.hpp"
#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {

EchoConfig l1_config() {
  EchoConfig c;
  c.fidelity = Fidelity::l1;
  c.multiples.count = 1;
  return c;
}

Ping ping_over(const EchoEngine& e, const std::string& sediment) {
  PingInput in = flat_input(30.0);
  in.sediment = sediment;
  ShipRng rng(1);
  return e.ping(in, channel(50e3, 12.0, 0.3e-3, 0.0, 50.0, 1000), rng);
}

double peak_db(const Ping& p) { return *std::max_element(p.samples_db.begin(), p.samples_db.end()); }

}  // namespace

TEST(EchoSediments, EveryCatalogueSedimentDrawsItsOwnTableWithoutBeingListed) {
  const EchoEngine e = EchoEngine::create(l1_config());  // lists no sediment
  const Ping def = ping_over(e, "");
  EXPECT_EQ(def.sediment, "medium-sand");  // the scene's default where the chart names none
  int differs = 0;
  for (const auto& s : sediment_catalogue()) {
    const Ping p = ping_over(e, s.name);
    EXPECT_EQ(p.sediment, s.name);
    if (s.name != "medium-sand" && p.samples_db != def.samples_db) ++differs;
  }
  // Some catalogue rows share their parameters (seed rock = apl-rock); all others differ.
  EXPECT_GE(differs, static_cast<int>(sediment_catalogue().size()) - 4);
  // The seed's contrast (its Fig. 8): rock above clay at normal incidence.
  EXPECT_GT(peak_db(ping_over(e, "rock")) - peak_db(ping_over(e, "clay")), 1.0);
  // Aliases resolve to the catalogue's name.
  EXPECT_EQ(ping_over(e, "mucky").sediment, "silt");
}

TEST(EchoSediments, ListedOrNotGivesTheSameEcho) {
  EchoSetup listed;
  listed.channels = {channel(50e3, 12.0, 0.3e-3, 0.0, 50.0, 1000)};
  listed.sediments = {"rock", "clay"};
  const EchoEngine a = EchoEngine::create(l1_config(), listed);
  const EchoEngine b = EchoEngine::create(l1_config());
  for (const char* s : {"rock", "clay", "silt"}) EXPECT_EQ(ping_over(a, s).samples_db, ping_over(b, s).samples_db) << s;
}

TEST(EchoSediments, TablesBuiltFromManyThreadsAtOnceAreThoseOfOne) {
  const EchoEngine serial = EchoEngine::create(l1_config());
  const EchoEngine shared = EchoEngine::create(l1_config());
  const std::vector<std::string> names{"rock", "clay", "silt", "coarse-sand", "fine-sand", "apl-sandy-silt"};
  std::vector<std::vector<Ping>> got(8);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < got.size(); ++t)
    threads.emplace_back([&, t] {
      for (std::size_t k = 0; k < names.size(); ++k) got[t].push_back(ping_over(shared, names[(k + t) % names.size()]));
    });
  for (auto& th : threads) th.join();
  for (std::size_t t = 0; t < got.size(); ++t)
    for (std::size_t k = 0; k < names.size(); ++k)
      EXPECT_EQ(got[t][k].samples_db, ping_over(serial, names[(k + t) % names.size()]).samples_db);
}

TEST(EchoSediments, AnUnknownListedSedimentIsAnErrorNamingIt) {
  EchoSetup s;
  s.sediments = {"cheese"};
  try {
    EchoEngine::create(l1_config(), s);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'cheese'"), std::string::npos) << e.what();
  }
}

TEST(EchoSediments, ANoSeabedPingNamesNoSediment) {
  const EchoEngine e = EchoEngine::create(l1_config());
  PingInput in = flat_input(30.0);
  in.sediment = "rock";
  in.seabed_depth_below_surface_m.reset();
  ShipRng rng(1);
  EXPECT_EQ(e.ping(in, channel(50e3, 12.0, 0.3e-3, 0.0, 50.0, 100), rng).sediment, "");
}

TEST(SceneEcho, TheSetupHoldsEverySedimentAndPointTargetOfTheCharts) {
  Scene scene = parse_scene(R"({"schema": "echotwin.scene/1", "charts": [{"kind": "builtin",
      "west_sediment": "coarse-sand", "sediment_zones": [{"east_m": 0, "north_m": 3000, "radius_m": 100, "sediment": "apl-sandy-silt"}],
      "extra_channels": [{"from_m": [0, 0], "to_m": [0, 100], "sediment": "clay"}],
      "wrecks": [{"east_m": 100, "north_m": 200, "height_m": 4}]},
      {"kind": "route_depths", "points": [[50.0, -10.0, 20], [50.01, -10.0, 20]], "sediment": "sand-gravel"}]})",
                             "s.json", ".");
  const ChartStack stack = make_chart_stack(scene);
  const EchoSetup setup = scene_echo_setup(stack, {channel(50e3, 12.0, 0.3e-3, 0.0, 50.0, 100)}, 7);
  for (const char* s : {"rock", "coarse-sand", "clay", "apl-sandy-silt", "silt", "sand-gravel"})
    EXPECT_NE(std::find(setup.sediments.begin(), setup.sediments.end(), s), setup.sediments.end()) << s;
  ASSERT_EQ(setup.point_targets.size(), 1u);
  EXPECT_EQ(setup.point_targets[0].kind, "wreck");
  EXPECT_EQ(setup.seed, 7u);
  EXPECT_EQ(setup.channels.size(), 1u);
  // Every sediment the charts report at any point is one the setup lists.
  for (double e = -3000; e <= 3000; e += 250)
    for (double n = -3000; n <= 3000; n += 250) {
      const auto s = stack.sample(LocalFrame({50.10, -10.10}).to_geo({e, n}));
      if (s && !s->sediment.empty()) {
        EXPECT_NE(std::find(setup.sediments.begin(), setup.sediments.end(), s->sediment), setup.sediments.end()) << s->sediment;
      }
    }
}

TEST(SceneEcho, AChartSedimentTheCatalogueLacksIsASceneErrorNamingIt) {
  auto err = [](const std::string& charts) {
    try {
      make_chart_stack(parse_scene(R"({"schema": "echotwin.scene/1", "charts": )" + charts + "}", "bad.json", "."));
    } catch (const SceneError& e) {
      return e.pointer() + " " + e.reason();
    }
    return std::string("no error");
  };
  EXPECT_EQ(err(R"([{"kind": "builtin", "sediment_zones": [{"east_m": 0, "north_m": 0, "sediment": "cheese"}]}])")
                .rfind("/charts/0/sediment_zones/0/sediment unknown sediment 'cheese'", 0), 0u);
  EXPECT_EQ(err(R"([{"kind": "builtin", "east_sediment": "mud-pie"}])").rfind("/charts/0/east_sediment", 0), 0u);
  EXPECT_EQ(err(R"([{"kind": "builtin"}, {"kind": "route_depths", "points": [[50.0, -10.0, 20], [50.01, -10.0, 20]], "sediment": "x"}])")
                .rfind("/charts/1/sediment unknown sediment 'x'", 0), 0u);
  EXPECT_EQ(err(R"([{"kind": "builtin", "east_sediment": "Open Sand"}])"), "no error");  // an alias
}

TEST(SceneEcho, TheLeverArmMovesTheFaceVerticallyUnderPitchAndRoll) {
  TransducerConfig t;
  t.draft_m = 2.5;
  t.lever_arm_m = {30.0, 0.0, 0.0};
  ShipPose pose;
  pose.reference = {50.0, -10.0};
  pose.heading_deg = 0.0;
  EXPECT_NEAR(transducer_place(pose, t).depth_below_surface_m, 2.5, 1e-12);
  pose.pitch_deg = 5.0;  // bow up: the forward transducer rises 30 sin 5 deg
  EXPECT_NEAR(transducer_place(pose, t).depth_below_surface_m, 2.5 - 30.0 * std::sin(5.0 * M_PI / 180.0), 1e-9);
  pose.pitch_deg = -5.0;
  EXPECT_NEAR(transducer_place(pose, t).depth_below_surface_m, 2.5 + 30.0 * std::sin(5.0 * M_PI / 180.0), 1e-9);
  // Starboard arm, starboard down: the face goes deeper by stbd sin(roll).
  t.lever_arm_m = {0.0, 4.0, 0.0};
  pose.pitch_deg = 0.0;
  pose.roll_deg = 10.0;
  EXPECT_NEAR(transducer_place(pose, t).depth_below_surface_m, 2.5 + 4.0 * std::sin(10.0 * M_PI / 180.0), 1e-9);
  // 10 m below the reference point: it rises 10 (1 - cos 10 deg) and swings 10 sin 10 deg to port.
  t.lever_arm_m = {0.0, 0.0, 10.0};
  const auto place = transducer_place(pose, t);
  EXPECT_NEAR(place.depth_below_surface_m, 2.5 - 10.0 * (1.0 - std::cos(10.0 * M_PI / 180.0)), 1e-9);
  const auto leg = geodesic_inverse(pose.reference, place.position);
  // (The face 9.8 m below the ellipsoid projects onto it 2.7 um farther out: 1.74 m x 9.8 / 6.4e6.)
  EXPECT_NEAR(leg.distance_m, 10.0 * std::sin(10.0 * M_PI / 180.0), 1e-5);
  EXPECT_NEAR(leg.azimuth_deg, 270.0, 1e-6);
  // Heave lifts the face; without a heading the vertical part still holds, the horizontal not.
  pose.heave_m = 0.4;
  pose.heading_deg.reset();
  const auto no_hdg = transducer_place(pose, t);
  EXPECT_NEAR(no_hdg.depth_below_surface_m, place.depth_below_surface_m - 0.4, 1e-9);
  EXPECT_EQ(no_hdg.position, pose.reference);
}

TEST(SceneEcho, ThePingInputReadsTheChartUnderThePlacedTransducer) {
  Scene scene = embedded_default_scene();
  scene.transducer.lever_arm_m = {30.0, 0.0, 0.0};
  const ChartStack stack = make_chart_stack(scene);
  ShipPose pose;
  pose.reference = LocalFrame({50.10, -10.10}).to_geo({800.0, 600.0});  // the rock shoal's top
  pose.heading_deg = 90.0;
  pose.pitch_deg = 5.0;
  const PingInput in = scene_ping_input(scene, stack, pose, 0.0);
  const auto s = stack.sample(in.transducer);
  ASSERT_TRUE(s && in.seabed_depth_below_surface_m);
  EXPECT_EQ(in.sediment, "rock");
  EXPECT_DOUBLE_EQ(*in.seabed_depth_below_surface_m, s->depth_below_chart_datum_m + in.water_level_m);
  EXPECT_NEAR(in.transducer_depth_m, scene.transducer.draft_m - 30.0 * std::sin(5.0 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(geodesic_inverse(pose.reference, in.transducer).distance_m, 30.0 * std::cos(5.0 * M_PI / 180.0), 1e-3);
  EXPECT_FALSE(scene_ping_input(scene, stack, pose, 0.0, false).seabed_depth_below_surface_m);
}
