#include <gtest/gtest.h>

#include <fstream>

#include "core/scene/scene.hpp"

using namespace echotwin::core;

namespace {
SceneError error_of(const std::string& text) {
  try {
    parse_scene(text, "s.json", ".");
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for " << text;
  return SceneError("", "", "");
}
}  // namespace

TEST(Scene, EmbeddedDefaultLoads) {
  const Scene s = embedded_default_scene();
  EXPECT_EQ(s.transducer.draft_m, 2.5);
  EXPECT_EQ(s.ship.keel_draft_m, 3.2);
  EXPECT_EQ(s.charts.size(), 1u);
  EXPECT_EQ(s.charts[0].kind, "builtin");
  EXPECT_GE(s.route.waypoints.size(), 2u);
  EXPECT_EQ(s.device.dpt_offset, DptOffsetRef::keel);
}

TEST(Scene, DefaultsForOmittedKeys) {
  const Scene s = parse_scene(R"({"schema":"echotwin.scene/1"})", "s.json", ".");
  EXPECT_EQ(s, [] {
    Scene d;
    return d;
  }());
}

TEST(Scene, ErrorsNameFilePointerAndReason) {
  auto e = error_of(R"({"schema":"echotwin.scene/1","transducer":{"draft_m":2,"colour":"red"}})");
  EXPECT_EQ(e.file(), "s.json");
  EXPECT_EQ(e.pointer(), "/transducer/colour");
  EXPECT_EQ(e.reason(), "unknown key");

  e = error_of(R"({"schema":"echotwin.scene/1","transducer":{"draft_m":-2}})");
  EXPECT_EQ(e.pointer(), "/transducer/draft_m");
  EXPECT_NE(e.reason().find("outside the allowed range"), std::string::npos);

  e = error_of(R"({"schema":"echotwin.scene/1","device":{"range_m":"deep"}})");
  EXPECT_EQ(e.pointer(), "/device/range_m");
  EXPECT_EQ(e.reason(), "expected a number");

  e = error_of(R"({"schema":"echotwin.scene/2"})");
  EXPECT_EQ(e.pointer(), "/schema");

  e = error_of(R"({"schema":"echotwin.scene/1","charts":[{"kind":"paper"}]})");
  EXPECT_EQ(e.pointer(), "/charts/0/kind");

  e = error_of(R"({"schema":"echotwin.scene/1","route":{"waypoints":[[50,-10],[95,-10]]}})");
  EXPECT_EQ(e.pointer(), "/route/waypoints/1/0");

  e = error_of(R"({"schema":"echotwin.scene/1",)");
  EXPECT_EQ(e.pointer(), "");
  EXPECT_NE(std::string(e.what()).find("s.json"), std::string::npos);

  e = error_of(R"({"schema":"echotwin.scene/1","ship":{"keel_draft_m":2},"transducer":{"draft_m":3}})");
  EXPECT_EQ(e.pointer(), "/transducer/draft_m");
}

TEST(Scene, MissingFileIsNamed) {
  try {
    load_scene_file("/nonexistent/scene.json");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/scene.json");
    EXPECT_EQ(e.reason(), "cannot open the file");
  }
}
