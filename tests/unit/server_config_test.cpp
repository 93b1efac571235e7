#include <string>

#include <gtest/gtest.h>

#include "server/config.hpp"

namespace echotwin::server {
namespace {

std::string error_of(const std::string& text) {
  DaemonOptions d;
  try {
    apply_config_text(d, text, "daemon.json", ".");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ServerConfig, NmeaOutputLimits) {
  DaemonOptions o;
  const Limits defaults = o.limits;
  apply_config_text(o,
                    R"({"schema":"echotwin.daemon/1","limits":{"nmea_queue_buffers":8,"nmea_drop_limit":40,
                        "nmea_send_buffer_bytes":8192}})",
                    "daemon.json", ".");
  EXPECT_EQ(o.limits.nmea_queue_buffers, 8u);
  EXPECT_EQ(o.limits.nmea_drop_limit, 40u);
  EXPECT_EQ(o.limits.nmea_send_buffer_bytes, 8192u);
  EXPECT_EQ(o.limits.echogram_queue_frames, defaults.echogram_queue_frames);  // the others keep theirs
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","limits":{"nmea_send_buffer_bytes":0}})", "daemon.json", ".");
  EXPECT_EQ(o.limits.nmea_send_buffer_bytes, 0u);  // the kernel's autotuning
}

TEST(ServerConfig, NmeaOutputLimitErrorsNameFilePointerAndReason) {
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","limits":{"nmea_queue_buffers":0}})"),
            "daemon.json: /limits/nmea_queue_buffers: 0 outside 1..100000");
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","limits":{"nmea_drop_limit":-3}})"),
            "daemon.json: /limits/nmea_drop_limit: must be a whole number");
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","limits":{"nmea_drop_limit":2.5}})"),
            "daemon.json: /limits/nmea_drop_limit: must be a whole number");
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","limits":{"nmea_send_buffer_bytes":100}})"),
            "daemon.json: /limits/nmea_send_buffer_bytes: 100 outside 2048..67108864 (or 0: the kernel's)");
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","limits":{"nmea_queue_frames":8}})"),
            "daemon.json: /limits/nmea_queue_frames: unknown key");
}

TEST(ServerConfig, DegradationPolicyIsOnUnlessSwitchedOff) {
  DaemonOptions o;
  EXPECT_TRUE(o.degrade);
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","degrade":false})", "daemon.json", ".");
  EXPECT_FALSE(o.degrade);
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","degrade":"no"})"), "daemon.json: /degrade: must be true or false");
}

TEST(ServerConfig, EchogramSendBufferIsTheKernelsUnlessSet) {
  DaemonOptions o;
  EXPECT_EQ(o.limits.echogram_send_buffer_bytes, 0u);
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","limits":{"echogram_send_buffer_bytes":65536}})", "daemon.json", ".");
  EXPECT_EQ(o.limits.echogram_send_buffer_bytes, 65536u);
  EXPECT_EQ(o.limits.nmea_send_buffer_bytes, DaemonOptions{}.limits.nmea_send_buffer_bytes);
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","limits":{"echogram_send_buffer_bytes":10}})"),
            "daemon.json: /limits/echogram_send_buffer_bytes: 10 outside 2048..67108864 (or 0: the kernel's)");
}

TEST(ServerConfig, FanoutThreadsFromTheConfig) {
  DaemonOptions o;
  EXPECT_EQ(o.fanout_threads, 0u);  // cores - 1 (server/fanout.hpp)
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","fanout_threads":3})", "daemon.json", ".");
  EXPECT_EQ(o.fanout_threads, 3u);
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","fanout_threads":-1})"),
            "daemon.json: /fanout_threads: must be a whole number");
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","fanout_threads":1000})"),
            "daemon.json: /fanout_threads: 1000 outside 0..256");
}

TEST(ServerConfig, PlayARecordingFromTheConfig) {
  DaemonOptions o;
  EXPECT_TRUE(o.play.path.empty());
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","play":{"file":"run.rec","speed":"asap","paused":true}})",
                    "cfg/daemon.json", "cfg");
  EXPECT_EQ(o.play.path, "cfg/run.rec");  // relative to the config file
  EXPECT_EQ(o.play.speed, 0.0);
  EXPECT_TRUE(o.play.paused);
  apply_config_text(o, R"({"schema":"echotwin.daemon/1","play":{"file":"/data/run.rec","speed":10}})", "daemon.json", ".");
  EXPECT_EQ(o.play.path, "/data/run.rec");
  EXPECT_EQ(o.play.speed, 10.0);
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","play":{}})"),
            "daemon.json: /play/file: missing: the record file to play");
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","play":{"file":"r.rec","speed":"fast"}})"),
            "daemon.json: /play/speed: must be a number 0.01..10000 or \"asap\"");
  EXPECT_NE(error_of(R"({"schema":"echotwin.daemon/1","play":{"file":"r.rec","speed":0}})").find("/play/speed: "),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"schema":"echotwin.daemon/1","play":{"file":"r.rec","loop":true}})"),
            "daemon.json: /play/loop: unknown key");
}

}  // namespace
}  // namespace echotwin::server
