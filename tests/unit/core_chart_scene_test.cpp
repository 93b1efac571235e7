#include <gtest/gtest.h>

#include "core/chart/chart_stack.hpp"
#include "core/sounder/sounding.hpp"
#include "tests/unit/chart_fixtures.hpp"

using namespace echotwin::core;
using echotwin::test::chart_data;

namespace {
const std::string dir = std::string(ECHOTWIN_TEST_DATA) + "/charts";

Scene scene_with(const std::string& charts_json, const std::string& extra = "") {
  return parse_scene(R"({"schema":"echotwin.scene/1","charts":)" + charts_json + extra + "}", "test_scene.json", dir);
}

SceneError load_error(const std::string& charts_json, const std::string& extra = "") {
  try {
    make_chart_stack(scene_with(charts_json, extra));
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for " << charts_json;
  return SceneError("", "", "");
}
}  // namespace

TEST(ChartScene, AllSourceKindsLoadInPriorityOrderWithPathsRelativeToTheScene) {
  const Scene s = scene_with(R"([
    {"kind":"s57","path":"ZZ5ECHO1.000"},
    {"kind":"raster","path":"bathy_synth_gebco_style.nc","variable":"elevation","sediment":"fine-sand"},
    {"kind":"raster","path":"bathy_synth_utm29n.bag","sign":"elevation_up","band":1},
    {"kind":"route_depths","points":[[50.03,-9.99,12.0],[50.04,-9.99,18.0]],"corridor_half_width_m":300,"sediment":"clay"},
    {"kind":"builtin","shoal":{"peak_depth_m":8.0},"wrecks":[{"east_m":100,"north_m":0,"height_m":4}]}
  ])");
  EXPECT_EQ(s.charts[0].path, dir + "/ZZ5ECHO1.000");
  const ChartStack st = make_chart_stack(s);
  ASSERT_EQ(st.size(), 5u);
  EXPECT_EQ(st.sample({50.01, -9.985})->source, "ZZ5ECHO1.000");  // the cell wins over the grids
  EXPECT_EQ(st.sample({50.035, -9.99})->source, "route_depths");   // north of the cell and grids
  EXPECT_EQ(st.sample({50.10, -10.10})->source, "builtin");
  EXPECT_EQ(st.point_targets().size(), 1u);
}

TEST(ChartScene, ErrorsNameTheSceneTheKeyThePathAndTheReason) {
  SceneError e = load_error(R"([{"kind":"s57","path":"nothere/ZZ9.000"}])");
  EXPECT_EQ(e.file(), "test_scene.json");
  EXPECT_EQ(e.pointer(), "/charts/0/path");
  EXPECT_NE(e.reason().find("ZZ9.000"), std::string::npos);
  EXPECT_NE(e.reason().find("no such file"), std::string::npos);

  e = load_error(R"([{"kind":"builtin"},{"kind":"s57","path":"derived/ZZ5NODEP.000"}])");
  EXPECT_EQ(e.pointer(), "/charts/1/path");
  EXPECT_NE(e.reason().find("no depth areas"), std::string::npos);

  e = load_error(R"([{"kind":"raster","path":"derived/no_crs.asc"}])");
  EXPECT_NE(e.reason().find("no CRS"), std::string::npos);

  e = load_error(R"([{"kind":"s57","path":"derived/not_a_cell.000"}])");
  EXPECT_NE(e.reason().find("not an S-57 cell"), std::string::npos);

  e = load_error(R"([{"kind":"raster","path":"README.md"}])");
  EXPECT_NE(e.reason().find("not a raster"), std::string::npos);
}

TEST(ChartScene, StrictKeys) {
  auto parse_error = [](const std::string& charts, const std::string& extra = "") {
    try {
      scene_with(charts, extra);
    } catch (const SceneError& e) {
      return e.pointer() + " " + e.reason();
    }
    return std::string("parsed");
  };
  EXPECT_EQ(parse_error(R"([{"kind":"s57","path":"ZZ5ECHO1.000","sign":"depth_down"}])"), "/charts/0/sign unknown key");
  EXPECT_EQ(parse_error(R"([{"kind":"s57"}])").rfind("/charts/0/path required", 0), 0u);
  EXPECT_EQ(parse_error(R"([{"kind":"raster","path":"x.tif","sign":"up"}])").rfind("/charts/0/sign expected", 0), 0u);
  EXPECT_EQ(parse_error(R"([{"kind":"builtin","shoals":[]}])"), "/charts/0/shoals unknown key");
  EXPECT_EQ(parse_error(R"([{"kind":"builtin","wrecks":[{"east_m":1,"depth_m":3}]}])"), "/charts/0/wrecks/0/depth_m unknown key");
  EXPECT_EQ(parse_error(R"([{"kind":"route_depths","points":[[50,-10,5]]}])").rfind("/charts/0/points expected", 0), 0u);
  EXPECT_EQ(parse_error(R"([{"kind":"builtin"}])", R"(,"tide":{"table":[[10,1.0],[5,2.0]]})"),
            "/tide/table/1/0 times must increase down the table");
  EXPECT_EQ(parse_error(R"([{"kind":"builtin"}])", R"(,"tide":{})").rfind("/tide give exactly one", 0), 0u);
  EXPECT_EQ(parse_error(R"([{"kind":"builtin"}])", R"(,"chart_grid":{"cell_m":0.1})").rfind("/chart_grid/cell_m value", 0), 0u);
}

TEST(ChartScene, TideLeverArmAndGridKeys) {
  const Scene s = scene_with(R"([{"kind":"builtin"}])",
                             R"(,"tide":{"table":[[0,0.5],[3600,1.5]]},"chart_grid":{"mode":"off","cell_m":10},)"
                             R"("transducer":{"draft_m":2.0,"lever_arm_m":{"fwd":30.0,"stbd":-2.0}})");
  EXPECT_DOUBLE_EQ(s.tide.height_above_chart_datum_m(1800), 1.0);
  EXPECT_EQ(s.chart_grid.mode, ChartGridConfig::Mode::off);
  EXPECT_EQ(s.chart_grid.cell_m, 10.0);
  EXPECT_EQ(s.transducer.lever_arm_m, (LeverArm{30.0, -2.0, 0.0}));
  EXPECT_DOUBLE_EQ(make_chart_stack(s).water_level_m(900), 0.75);
}

TEST(ChartScene, ShipOutsideEveryChartGetsNoDepth) {
  const Scene s = scene_with(R"([{"kind":"s57","path":"ZZ5ECHO1.000"}])");
  const ChartStack st = make_chart_stack(s);
  OwnShipTracker t;
  t.set_position({50.03, -9.99}, 100.0);  // north of the cell (expected_queries.csv, last row)
  const Sounding out = sound(t.state(), st, s, 100.5);
  EXPECT_FALSE(out.depth_below_transducer_m);
  EXPECT_EQ(out.no_depth, NoDepthReason::no_chart_data);
  t.set_position({50.004, -9.983}, 101.0);  // the 18.2 m sounding
  const Sounding in = sound(t.state(), st, s, 101.5);
  ASSERT_TRUE(in.depth_below_transducer_m);
  EXPECT_NEAR(*in.depth_below_transducer_m, 18.2 - s.transducer.draft_m, 0.01);
}
