#include "core/chart/chart_stack.hpp"

#include "core/chart/synthetic_world.hpp"

namespace echotwin::core {

std::optional<ChartSample> ChartStack::sample(GeoPoint p) const {
  for (const auto& s : sources_) {
    if (auto r = s->sample(p)) return r;
  }
  return std::nullopt;
}

ChartStack make_chart_stack(const Scene& scene) {
  ChartStack stack;
  for (std::size_t i = 0; i < scene.charts.size(); ++i) {
    const auto& c = scene.charts[i];
    if (c.kind == "builtin") {
      stack.add(std::make_unique<SyntheticWorld>());
    } else {
      throw SceneError("<scene>", "/charts/" + std::to_string(i) + "/kind", "unknown chart kind '" + c.kind + "'");
    }
  }
  return stack;
}

}  // namespace echotwin::core
