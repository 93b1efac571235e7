#pragma once
// The scene's chart sources in priority order: the first that covers a point answers.

#include <memory>
#include <optional>
#include <vector>

#include "core/chart/depth_source.hpp"
#include "core/scene/scene.hpp"

namespace echotwin::core {

class ChartStack final : public DepthSource {
 public:
  void add(std::unique_ptr<DepthSource> source) { sources_.push_back(std::move(source)); }
  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::string name() const override { return "stack"; }
  std::size_t size() const { return sources_.size(); }

 private:
  std::vector<std::unique_ptr<DepthSource>> sources_;
};

/// Builds the scene's chart sources; throws SceneError naming the source that cannot be opened.
ChartStack make_chart_stack(const Scene& scene);

}  // namespace echotwin::core
