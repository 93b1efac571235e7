#include <gtest/gtest.h>

#include <random>

#include "protocol/nmea/sentence.hpp"
#include "server/endpoint.hpp"
#include "protocol/nmea/datagram.hpp"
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

namespace {
std::uint64_t by_kind(const server::Ingest& in, std::string_view kind) {
  for (std::size_t i = 0; i < server::decoded_kind_count; ++i)
    if (protocol::decoded_index_name(i) == kind) return in.counters().accepted_by_kind[i];
  return 0;
}
}  // namespace

TEST(Ingest, EveryInputKindReachesTheState) {
  core::OwnShipTracker t;
  server::Ingest in(t);
  // Real captures (gpsd test logs) where we have them; the rest framed from their documented layout.
  const std::string d =
      "$GPRMC,204132.00,A,4205.733476,N,08802.041110,W,9.415,21.404,190214,,,D*7C\r\n"  // rst39.log
      "$GPHDT,25.50,T*37\r\n"                                                             // rst39.log
      "$HEROT,0.0,A*2B\r\n"                                                               // saab-r4.log
      "$SDVHW,231.3,T,229.9,M,6.6,N,12.3,K*71\r\n"                                        // bundg_zeus_9.log
      "$APXDR,A,3.861,D,ROLL*65\r\n"                                                      // pypilot.log
      "$APXDR,A,0.135,D,PTCH*7C\r\n"                                                      // pypilot.log
      "$PASHR,204132.000,010.51,T,+00.39,-00.79,-00.84,0.151,0.075,0.555,1,0*03\r\n";     // rst39.log
  // Received when it was sent (2014-02-19 20:41:32 UTC): a sentence time far ahead of the receive
  // clock is refused as implausible (inputs.plausibility.max_future_s).
  in.on_datagram(d, 1392842492.0);
  EXPECT_EQ(in.counters().accepted, 7u);
  const auto s = t.state();
  EXPECT_NEAR(s.position->value.lat_deg, 42 + 5.733476 / 60, 1e-9);
  EXPECT_DOUBLE_EQ(s.sog_kn->value, 9.415);
  EXPECT_DOUBLE_EQ(s.heading_deg->value, 25.50);  // HDT came first; PASHR and VHW are superseded
  EXPECT_DOUBLE_EQ(s.rot_deg_per_min->value, 0.0);
  EXPECT_DOUBLE_EQ(s.stw_kn->value, 6.6);
  EXPECT_DOUBLE_EQ(s.roll_deg->value, 3.861);
  EXPECT_DOUBLE_EQ(s.pitch_deg->value, 0.135);
  EXPECT_DOUBLE_EQ(s.heave_m->value, -0.84);  // only PASHR gives heave
  // The RMC's date and time made the input time 2014-02-19T20:41:32Z.
  EXPECT_DOUBLE_EQ(s.position->t_s, 1392842492.0);
  EXPECT_EQ(by_kind(in, "XDR"), 2u);
  EXPECT_EQ(by_kind(in, "PASHR"), 1u);
}

TEST(Ingest, TagBlocksAndIec450GiveTimeAndCount) {
  core::OwnShipTracker t;
  server::Ingest in(t);
  in.on_datagram(protocol::format_iec450("HE0002", 1, 1704110400.0, protocol::frame_sentence("HEHDT,90.0,T")) +
                     "\\s:GP0001,c:1704110401*2D\\" + protocol::frame_sentence("GPVTG,45.0,T,,M,5.0,N,,K,A"),
                 1704110400.0);  // received when sent (a time far ahead of the receive clock is implausible)
  EXPECT_EQ(in.counters().accepted, 2u);
  EXPECT_EQ(in.counters().tag_blocks, 2u);
  EXPECT_EQ(in.counters().iec450_datagrams, 1u);
  EXPECT_DOUBLE_EQ(t.state().heading_deg->t_s, 1704110400.0);
  EXPECT_DOUBLE_EQ(t.state().cog_deg->t_s, 1704110401.0);
}

TEST(Ingest, MissingChecksumOnlyFromSourcesThatMaySendIt) {
  core::InputsConfig c;
  core::SourceRule furuno;
  furuno.sender = "10.0.0.9";
  furuno.allow_missing_checksum = true;
  c.sources.push_back(furuno);
  core::OwnShipTracker t(c);
  server::Ingest in(t);
  in.on_datagram("$PFEC,GPatt,123.4,+01.5,-02.5\r\n", 0.0, "10.0.0.8");
  EXPECT_EQ(rejected(in, ParseError::missing_checksum), 1u);
  EXPECT_FALSE(t.state().roll_deg);
  in.on_datagram("$PFEC,GPatt,123.4,+01.5,-02.5\r\n", 0.0, "10.0.0.9");
  EXPECT_EQ(in.counters().accepted, 1u);
  EXPECT_DOUBLE_EQ(t.state().roll_deg->value, -2.5);
  // A wrong checksum is never excused.
  in.on_datagram("$PFEC,GPatt,123.4,+01.5,-02.5*00\r\n", 0.0, "10.0.0.9");
  EXPECT_EQ(rejected(in, ParseError::bad_checksum), 1u);
}

TEST(Ingest, OutcomesAddUpUnderHostileInput) {
  core::OwnShipTracker t;
  server::Ingest in(t);
  std::mt19937 rng(3);
  const std::string good = protocol::format_iec450("SD0001", 1, 1704110400.0, "$GPHDT,274.07,T*03\r\n") +
                           "$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4B\r\n";
  for (int i = 0; i < 5000; ++i) {
    std::string d = good;
    for (int k = 0; k < 3; ++k) d[rng() % d.size()] = static_cast<char>(rng());
    in.on_datagram(d, i);
  }
  in.on_refused("x", ParseError::source_not_allowed, 0.0, "10.9.9.9");
  const auto& c = in.counters();
  EXPECT_EQ(c.datagrams, 5001u);
  EXPECT_EQ(c.accepted + c.rejected_total(), c.outcomes);
  EXPECT_GE(c.outcomes, c.datagrams);
  EXPECT_EQ(rejected(in, ParseError::source_not_allowed), 1u);
  EXPECT_GT(rejected(in, ParseError::bad_checksum), 0u);
  EXPECT_LE(c.unknown.size(), server::Ingest::max_unknown_kinds + 1);
}
