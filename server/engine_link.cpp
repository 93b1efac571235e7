#include "server/engine_link.hpp"

#include <memory>

#include "core/echo/engine.hpp"
#include "server/pipeline.hpp"

namespace echotwin::server {

void link_echo_engine(Hub& hub) {
  // The tables are built here, once per link; the pool calls ping() concurrently for different
  // ships (EchoEngine::ping is const).
  core::EchoSetup setup;
  setup.channels.push_back(channel_settings(hub));
  auto engine = std::make_shared<const core::EchoEngine>(core::EchoEngine::create(hub.scene.echo, setup));
  hub.ping_fn = [engine](const core::PingInput& in, const core::ChannelSettings& ch, core::ShipRng& rng) {
    return engine->ping(in, ch, rng);
  };
}

}  // namespace echotwin::server
