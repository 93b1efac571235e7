#pragma once
// The one assembly list of the engine's stages (docs/model.md "Engine stages"): which stages a
// scene runs, in which order, built from what. A new phenomenon is one new file under
// core/echo/stages/ (its PingStage and its make_*_stage) plus one row in assembly.cpp and its
// name in EchoStage (core/echo/engine.hpp).

#include <memory>
#include <vector>

#include "core/echo/engine.hpp"
#include "core/echo/stages/ping_job.hpp"

namespace echotwin::core::stages {

struct AssembledStage {
  EchoStage kind;
  std::unique_ptr<const PingStage> stage;  ///< nullptr for l0_image (the whole ping, l0_image.hpp)
};

/// The stages a scene's config names, in the order they run (the assembly list's order).
std::vector<AssembledStage> assemble(const StageContext& ctx);

/// The stages that draw an echo of the water or the seabed's multiples (multiples, layers, bubbles,
/// fish, point targets) among those the config names, in the list's order: the second-trace stage
/// runs them again for earlier transmissions (second_trace.cpp).
std::vector<AssembledStage> assemble_earlier_echoes(const StageContext& ctx);

/// One stage by kind, built from ctx whether or not its config names it (the stages' own tests);
/// nullptr for l0_image. The config must hold the stage's phenomenon where it has one.
std::unique_ptr<const PingStage> make_stage(EchoStage kind, const StageContext& ctx);

}  // namespace echotwin::core::stages
