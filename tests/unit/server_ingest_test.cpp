#include <gtest/gtest.h>

#include <random>

#include "protocol/nmea/sentence.hpp"
#include "server/endpoint.hpp"
#include "server/ingest.hpp"

using namespace echotwin;
using protocol::ParseError;

namespace {
std::uint64_t rejected(const server::Ingest& in, ParseError e) {
  return in.counters().rejected[static_cast<std::size_t>(e)];
}
}  // namespace

TEST(Ingest, GgaAndHdtUpdateTheState) {
  core::OwnShipTracker t;
  server::Ingest in(t);
  in.on_datagram("$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4B\r\n$GPHDT,274.07,T*03\r\n", 5.0);
  ASSERT_TRUE(t.state().position);
  EXPECT_NEAR(t.state().position->value.lat_deg, 52.850157, 1e-6);
  // DESIGN §3: the sentence's own time of day (09:47:36 UTC) on the day nearest the receive time.
  EXPECT_EQ(t.state().position->t_s, 9 * 3600 + 47 * 60 + 36.0);
  EXPECT_DOUBLE_EQ(t.state().heading_deg->value, 274.07);
  EXPECT_EQ(in.counters().accepted, 2u);
  EXPECT_EQ(in.counters().datagrams, 1u);
}

TEST(Ingest, BadInputIsCountedAndChangesNothing) {
  core::OwnShipTracker t;
  server::Ingest in(t);
  in.on_datagram("$GPHDT,274.07,T*03", 1.0);
  const auto before = t.state();
  in.on_datagram("$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4C", 2.0);  // checksum
  in.on_datagram("$GPGGA,094736,5251.00", 2.0);                                               // truncated
  in.on_datagram("", 2.0);                                                                    // empty
  std::string binary(2000, '\0');
  std::mt19937 rng(1);
  for (auto& c : binary) c = static_cast<char>(rng());
  in.on_datagram(binary, 2.0);
  in.on_datagram(protocol::frame_sentence("GPGGA,094736,52X1.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,"), 2.0);
  in.on_datagram(protocol::frame_sentence("WIMWV,214.8,R,0.1,K,A"), 2.0);
  EXPECT_EQ(t.state(), before);
  EXPECT_EQ(in.counters().accepted, 1u);
  EXPECT_EQ(rejected(in, ParseError::bad_checksum), 1u);
  EXPECT_EQ(rejected(in, ParseError::missing_checksum), 1u);
  EXPECT_EQ(rejected(in, ParseError::empty), 1u);
  EXPECT_EQ(rejected(in, ParseError::bad_field), 1u);
  EXPECT_EQ(rejected(in, ParseError::unknown_sentence), 1u);
  EXPECT_EQ(in.counters().unknown.at("MWV"), 1u);
  EXPECT_GE(in.counters().rejected_total(), 6u);
}

TEST(Ingest, UnknownKindsStayBounded) {
  core::OwnShipTracker t;
  server::Ingest in(t);
  for (int i = 0; i < 5000; ++i) {
    char f[4] = {static_cast<char>('A' + i % 26), static_cast<char>('A' + i / 26 % 26), static_cast<char>('A' + i / 676 % 26), 0};
    in.on_datagram(protocol::frame_sentence(std::string("XX") + f + ",1"), 0.0);
  }
  EXPECT_LE(in.counters().unknown.size(), 65u);
}

TEST(Endpoint, Parses) {
  auto e = server::parse_endpoint("udp://127.0.0.1:10110", "udp", "udp");
  ASSERT_TRUE(e);
  EXPECT_EQ(*e, (server::Endpoint{"udp", "127.0.0.1", 10110}));
  EXPECT_EQ(server::parse_endpoint("0.0.0.0:8080", "tcp", "tcp,http")->address, "0.0.0.0");
  EXPECT_EQ(server::parse_endpoint("tcp://[::1]:1", "tcp", "tcp")->address, "::1");
  EXPECT_FALSE(server::parse_endpoint("tcp://127.0.0.1:10110", "udp", "udp"));
  EXPECT_FALSE(server::parse_endpoint("udp://127.0.0.1:70000", "udp", "udp"));
  EXPECT_FALSE(server::parse_endpoint("udp://127.0.0.1", "udp", "udp"));
  EXPECT_FALSE(server::parse_endpoint("udp://127.0.0.1:x", "udp", "udp"));
}
