#include "core/echo/stages/assembly.hpp"

#include <string_view>

namespace echotwin::core::stages {

// Each stage's file defines its factory; the list below is the only place that names them all.
std::unique_ptr<PingStage> make_bottom_stage(const StageContext&);
std::unique_ptr<PingStage> make_coherent_bottom_stage(const StageContext&);
std::unique_ptr<PingStage> make_multiples_stage(const StageContext&);
std::unique_ptr<PingStage> make_noise_stage(const StageContext&);
std::unique_ptr<PingStage> make_layers_stage(const StageContext&);
std::unique_ptr<PingStage> make_bubbles_stage(const StageContext&);
std::unique_ptr<PingStage> make_fish_stage(const StageContext&);
std::unique_ptr<PingStage> make_point_targets_stage(const StageContext&);
std::unique_ptr<PingStage> make_aeration_stage(const StageContext&);
std::unique_ptr<PingStage> make_speckle_stage(const StageContext&);
std::unique_ptr<PingStage> make_interference_stage(const StageContext&);
std::unique_ptr<PingStage> make_transmission_line_stage(const StageContext&);
std::unique_ptr<PingStage> make_bubble_attenuation_stage(const StageContext&);
std::unique_ptr<PingStage> make_second_trace_stage(const StageContext&);

namespace {

bool envelope(const EchoConfig& c) { return c.fidelity != Fidelity::l0; }
bool clutter(const EchoConfig& c) { return c.fidelity == Fidelity::l2 || c.fidelity == Fidelity::l3; }

/// One stage: its kind and name, whether a scene's config wants it, and how it is built.
struct Row {
  EchoStage kind;
  std::string_view name;
  bool (*wanted)(const EchoConfig&);
  std::unique_ptr<PingStage> (*make)(const StageContext&);
};

// The assembly list, in the order the stages run. The order is physics where it matters: the
// transmission comes first (it is not an echo and is not speckled); the bottom, multiples, volume
// and point echoes are summed; the drop-out darkens what lies below the near band of all of them
// and the bubble band extinguishes what lies below and inside it; speckle multiplies the sum (but
// L3's coherent bottom, which has its own); another sounder's pulses are not speckled. Within the
// sums the order is the single-function engine's, so that its outputs stay byte-identical.
const Row rows[] = {
    {EchoStage::l0_image, "l0_image", [](const EchoConfig& c) { return c.fidelity == Fidelity::l0; }, nullptr},
    {EchoStage::transmission_line, "transmission_line", [](const EchoConfig& c) { return envelope(c) && c.phenomena.transmission_line.has_value(); }, make_transmission_line_stage},
    {EchoStage::bottom, "bottom", [](const EchoConfig& c) { return envelope(c) && c.fidelity != Fidelity::l3; }, make_bottom_stage},
    {EchoStage::coherent_bottom, "coherent_bottom", [](const EchoConfig& c) { return c.fidelity == Fidelity::l3; }, make_coherent_bottom_stage},
    // Earlier transmissions' bottom in this window (core/echo/second_trace.hpp); it adds nothing
    // unless the seabed's echo outlasts the ping interval.
    {EchoStage::second_trace, "second_trace", envelope, make_second_trace_stage},
    {EchoStage::multiples, "multiples", [](const EchoConfig& c) { return envelope(c) && c.multiples.count >= 2; }, make_multiples_stage},
    {EchoStage::noise, "noise", envelope, make_noise_stage},
    {EchoStage::layers, "layers", [](const EchoConfig& c) { return clutter(c) && !c.phenomena.layers.empty(); }, make_layers_stage},
    {EchoStage::bubbles, "bubbles", [](const EchoConfig& c) { return clutter(c) && c.phenomena.bubbles.has_value(); }, make_bubbles_stage},
    {EchoStage::fish, "fish", [](const EchoConfig& c) { return clutter(c) && c.phenomena.fish.has_value(); }, make_fish_stage},
    {EchoStage::point_targets, "point_targets", [](const EchoConfig& c) { return clutter(c) && c.phenomena.point_targets.has_value(); }, make_point_targets_stage},
    {EchoStage::aeration, "aeration", [](const EchoConfig& c) { return clutter(c) && c.phenomena.bubbles.has_value(); }, make_aeration_stage},
    {EchoStage::bubble_attenuation, "bubble_attenuation", [](const EchoConfig& c) { return clutter(c) && c.phenomena.bubbles && c.phenomena.bubbles->attenuation; }, make_bubble_attenuation_stage},
    // L3's coherent bottom has its own speckle; the rest of its echo (multiples, volume, fish) is
    // drawn from the mean as at L2 and needs L2's.
    {EchoStage::speckle, "speckle", [](const EchoConfig& c) { return (c.fidelity == Fidelity::l2 && c.phenomena.speckle) || c.fidelity == Fidelity::l3; }, make_speckle_stage},
    {EchoStage::interference, "interference", [](const EchoConfig& c) { return clutter(c) && c.phenomena.interference.has_value(); }, make_interference_stage},
};

}  // namespace

std::vector<AssembledStage> assemble(const StageContext& ctx) {
  std::vector<AssembledStage> out;
  for (const Row& r : rows)
    if (r.wanted(ctx.config)) out.push_back({r.kind, r.make ? r.make(ctx) : nullptr});
  return out;
}

std::vector<AssembledStage> assemble_earlier_echoes(const StageContext& ctx) {
  std::vector<AssembledStage> out;
  for (const Row& r : rows) {
    const bool echo = r.kind == EchoStage::multiples || r.kind == EchoStage::layers || r.kind == EchoStage::bubbles ||
                      r.kind == EchoStage::fish || r.kind == EchoStage::point_targets;
    if (echo && r.wanted(ctx.config)) out.push_back({r.kind, r.make(ctx)});
  }
  return out;
}

std::unique_ptr<const PingStage> make_stage(EchoStage kind, const StageContext& ctx) {
  for (const Row& r : rows)
    if (r.kind == kind) return r.make ? r.make(ctx) : nullptr;
  return nullptr;
}

}  // namespace echotwin::core::stages

namespace echotwin::core {

std::string_view stage_name(EchoStage s) {
  for (const auto& r : stages::rows)
    if (r.kind == s) return r.name;
  return "?";
}

}  // namespace echotwin::core
