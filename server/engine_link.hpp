#pragma once
// Linking a ship's echo engine: built from the ship's scene (hub.scene.echo) and the device's
// channel, then installed as hub.ping_fn. Called at start and again when an instructor changes the
// scene's phenomena (server/bus); pings already on the engine pool keep the engine they were
// given (each job holds its own copy of ping_fn), so a rebuild never races a running ping.
#include "server/hub.hpp"

namespace echotwin::server {

/// Builds the engine of hub.scene.echo and installs it. Runs on the io thread; building costs the
/// engine's tables (milliseconds for the seabed table, more for L3's scatterers).
void link_echo_engine(Hub& hub);

}  // namespace echotwin::server
