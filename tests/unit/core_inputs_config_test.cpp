// The scene's "inputs" object (core/scene/inputs_config.hpp): parsed strictly.
#include <gtest/gtest.h>

#include "core/scene/scene.hpp"

using namespace echotwin::core;

namespace {
Scene parse(const std::string& inputs) {
  return parse_scene(R"({"schema":"echotwin.scene/1","inputs":)" + inputs + "}", "test.json", ".");
}
}  // namespace

TEST(InputsConfig, ParsesRules) {
  const auto s = parse(R"({"stale_after_s":3,"max_extrapolation_s":1,"sources":[
      {"sentence":"PSXN23","priority":10,"roll_sign":-1},{"sender":"10.0.0.9","allow_missing_checksum":true}]})");
  EXPECT_DOUBLE_EQ(s.inputs.stale_after_s, 3.0);
  EXPECT_DOUBLE_EQ(s.inputs.max_extrapolation_s, 1.0);
  ASSERT_EQ(s.inputs.sources.size(), 2u);
  EXPECT_EQ(s.inputs.sources[0].sentence, "PSXN23");
  EXPECT_EQ(s.inputs.sources[0].priority, 10);
  EXPECT_DOUBLE_EQ(s.inputs.sources[0].roll_sign, -1.0);
  EXPECT_TRUE(s.inputs.sources[1].allow_missing_checksum);
  EXPECT_EQ(parse("{}").inputs, InputsConfig{});
}

TEST(InputsConfig, ErrorsNameTheKey) {
  try {
    parse(R"({"sources":[{"sentence":"HDT","roll_sgn":-1}]})");
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.file(), "test.json");
    EXPECT_EQ(e.pointer(), "/inputs/sources/0/roll_sgn");
  }
  EXPECT_THROW(parse(R"({"sources":[{"roll_sign":0.5}]})"), SceneError);
  EXPECT_THROW(parse(R"({"sources":[{"priority":1.5}]})"), SceneError);
  EXPECT_THROW(parse(R"({"stale_after_s":-1})"), SceneError);
  EXPECT_THROW(parse(R"({"sources":{}})"), SceneError);
}
