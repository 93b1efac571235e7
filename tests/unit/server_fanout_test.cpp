// The client fan-out on writer threads (server/fanout.hpp): the NMEA TCP sessions (server/net.hpp
// NmeaTcpServer) and the echogram sessions (server/echogram.hpp EchogramTcpServer) on two
// writers, real sockets on 127.0.0.1, the io thread broadcasting and answering requests.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/echo/ping.hpp"
#include "core/scene/scene.hpp"
#include "protocol/ping/frame.hpp"
#include "protocol/ping/messages.hpp"
#include "server/echogram.hpp"
#include "server/fanout.hpp"
#include "server/net.hpp"

using namespace echotwin;
namespace asio = boost::asio;
namespace ping = protocol::ping;
using tcp = asio::ip::tcp;

namespace {

/// Whatever a client socket has now, without waiting.
std::string drain(tcp::socket& s) {
  std::string got;
  s.non_blocking(true);
  char buf[65536];
  for (;;) {
    boost::system::error_code ec;
    const auto n = s.read_some(asio::buffer(buf), ec);
    if (ec || n == 0) break;
    got.append(buf, n);
  }
  return got;
}

/// What a client socket receives within `seconds` (up to `want` bytes), never waiting longer (a
/// blocking read with SO_RCVTIMEO would not do: Asio's synchronous read polls again after it).
std::string read_within(tcp::socket& s, std::size_t want, double seconds) {
  std::string got;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (got.size() < want && std::chrono::steady_clock::now() < give_up) {
    got += drain(s);
    if (got.size() < want) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return got;
}

/// What a client socket receives within 5 s, up to `want` bytes.
std::string read_bytes(tcp::socket& s, std::size_t want) { return read_within(s, want, 5.0); }

/// A ping of n samples, the levels a ramp (every u8/u16 value the encoder scales into differs).
std::shared_ptr<const core::Ping> make_ping(std::uint64_t number, std::size_t n) {
  auto p = std::make_shared<core::Ping>();
  p->number = number;
  p->t_s = 1000.0 + static_cast<double>(number) * 0.5;
  p->settings.range_m = 50.0;
  p->settings.frequency_hz = 200000.0;
  p->range_step_m = 50.0 / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) p->samples_db.push_back(-90.0f + 80.0f * static_cast<float>(i) / static_cast<float>(n));
  return p;
}

/// The io thread (this one, run by the tests), a ship's Hub and two writer threads; the servers
/// under test are made on them. The writers stop before the servers go, whichever way a test ends
/// (as run_daemon orders it: the sessions on a writer refer to their server).
class Fanout : public ::testing::Test {
 protected:
  asio::io_context io{1};
  server::Hub hub{core::embedded_default_scene()};
  server::FanoutPool pool{2};
  std::unique_ptr<server::NmeaTcpServer> nmea;
  std::unique_ptr<server::EchogramTcpServer> echogram;
  asio::io_context client_io;

  void SetUp() override { pool.start(); }
  void TearDown() override {
    if (nmea) nmea->stop();
    if (echogram) echogram->stop();
    io.poll();
    pool.stop();
  }

  server::NmeaTcpServer& start_nmea(server::NmeaTcpLimits limits = {}) {
    limits.fanout = &pool;
    nmea = std::make_unique<server::NmeaTcpServer>(io, server::Endpoint{"tcp", "127.0.0.1", 0}, hub, limits);
    nmea->start();
    return *nmea;
  }
  server::EchogramTcpServer& start_echogram(server::EchogramLimits limits = {}) {
    limits.fanout = &pool;
    echogram = std::make_unique<server::EchogramTcpServer>(io, server::Endpoint{"tcp", "127.0.0.1", 0}, hub, limits);
    echogram->start();
    return *echogram;
  }

  /// Runs the io thread until pred holds or 5 s pass.
  template <class Pred>
  bool run_until(Pred pred) {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!pred() && std::chrono::steady_clock::now() < give_up) io.run_for(std::chrono::milliseconds(5));
    return pred();
  }

  /// Every writer thread held busy (a job that waits) from construction until release() or the end
  /// of the scope, as writers that do not get the CPU.
  class BusyWriters {
   public:
    explicit BusyWriters(Fanout& f) : f_(f) {
      for (std::size_t w = 0; w < f.pool.size(); ++w)
        asio::post(f.pool.context(w), [released = released_, blocked = blocked_] {
          ++*blocked;
          while (!*released) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        });
    }
    ~BusyWriters() { release(); }
    BusyWriters(const BusyWriters&) = delete;
    BusyWriters& operator=(const BusyWriters&) = delete;
    /// Runs the io thread until every writer is in its job (or 5 s pass).
    bool all_blocked() { return f_.run_until([&] { return *blocked_ == static_cast<int>(f_.pool.size()); }); }
    void release() { *released_ = true; }

   private:
    Fanout& f_;
    std::shared_ptr<std::atomic<bool>> released_ = std::make_shared<std::atomic<bool>>(false);
    std::shared_ptr<std::atomic<int>> blocked_ = std::make_shared<std::atomic<int>>(0);
  };

  /// n clients of `at`, connected once the io thread has counted them in `clients` (the sessions
  /// are made on their writers after the accept: give them a moment to exist).
  std::vector<tcp::socket> connect(const tcp::endpoint& at, int n, const std::uint64_t& clients) {
    std::vector<tcp::socket> socks;
    for (int i = 0; i < n; ++i) {
      socks.emplace_back(client_io);
      socks.back().connect(at);
    }
    EXPECT_TRUE(run_until([&] { return clients == static_cast<std::uint64_t>(n); })) << clients;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    return socks;
  }
};

}  // namespace

TEST_F(Fanout, EveryClientOnEveryWriterGetsEveryTickInOrderAndTheCountsReachTheHub) {
  auto& server = start_nmea();
  constexpr int clients = 7;  // odd: the writers and the io thread hold 3, 2 and 2
  auto socks = connect(server.local_endpoint(), clients, hub.out.nmea_clients);
  std::string expected;
  constexpr int ticks = 20;
  for (int k = 0; k < ticks; ++k) {
    const std::string line = "$SDDPT," + std::to_string(k) + ".0,0.0,50*00\r\n";
    expected += line;
    server.broadcast(std::make_shared<const std::string>(line), 1);
    io.poll();
  }
  for (auto& s : socks) EXPECT_EQ(read_bytes(s, expected.size()), expected);
  // The writers' counts are folded into hub.out at the next broadcast, on this thread.
  ASSERT_TRUE(run_until([&] {
    server.broadcast(std::make_shared<const std::string>(std::string()), 0);
    return hub.out.nmea_bytes == expected.size() * clients;
  })) << hub.out.nmea_bytes;
  EXPECT_EQ(hub.out.nmea_sentences, static_cast<std::uint64_t>(ticks * clients));
  EXPECT_EQ(hub.out.nmea_buffers_dropped, 0u);
  // A client that leaves is counted on the io thread; its connection slot comes back there.
  socks.front().close();
  ASSERT_TRUE(run_until([&] { return hub.out.nmea_clients == clients - 1; })) << hub.out.nmea_clients;
  EXPECT_EQ(hub.out.nmea_clients_dropped, 0u);
}

TEST_F(Fanout, ASilentClientOnAWriterIsDroppedPastItsLimitAndOthersKeepTheirTicks) {
  server::NmeaTcpLimits limits;
  limits.queue_buffers = 4;
  limits.drop_limit = 8;
  limits.send_buffer_bytes = 4096;
  auto& server = start_nmea(limits);
  tcp::socket silent(client_io), reader(client_io);
  // A small receive buffer, so that the silent client's socket fills after a few kB.
  silent.open(tcp::v4());
  silent.set_option(asio::socket_base::receive_buffer_size(4096));
  silent.connect(server.local_endpoint());
  reader.connect(server.local_endpoint());
  ASSERT_TRUE(run_until([&] { return hub.out.nmea_clients == 2; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string line(1000, 'x');
  std::size_t sent = 0;
  // The reader drains as we go; the silent one never reads, so its queue fills and it goes.
  ASSERT_TRUE(run_until([&] {
    server.broadcast(std::make_shared<const std::string>(line), 1);
    ++sent;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    drain(reader);
    return hub.out.nmea_clients_dropped == 1;
  })) << "sent " << sent << ", dropped " << hub.out.nmea_buffers_dropped;
  EXPECT_EQ(hub.out.nmea_clients, 1u);
  // Discards in a row: one past the limit drops it (server/client_queue.hpp), counted on the
  // writer and folded at the next tick.
  server.broadcast(std::make_shared<const std::string>(std::string()), 0);
  EXPECT_EQ(hub.out.nmea_buffers_dropped, limits.drop_limit + 1);
}

TEST_F(Fanout, ATickReachesTheClientsOfABusyWriterWithoutWaitingForIt) {
  // A writer that does not get the CPU when a tick falls due must not hold up the clients it owns:
  // the tick's clients are one list that whichever thread runs takes from (server/fanout.hpp).
  auto& server = start_nmea();
  constexpr int clients = 6;  // two on the io thread, two on each writer
  auto socks = connect(server.local_endpoint(), clients, hub.out.nmea_clients);
  BusyWriters busy(*this);
  ASSERT_TRUE(busy.all_blocked());
  const std::string first = "$SDDPT,12.3,0.0,50*00\r\n";
  server.broadcast(std::make_shared<const std::string>(first), 1);
  // Every client has it while both writers are still busy (with each writer writing its own
  // clients, four of the six would get nothing until they are released).
  for (int i = 0; i < clients; ++i) EXPECT_EQ(read_within(socks[i], first.size(), 2.0), first) << "client " << i;
  busy.release();
  // The writers then run the tick's job and find nothing left to send: no client gets it twice.
  const std::string second = "$SDDPT,45.6,0.0,50*00\r\n";
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server.broadcast(std::make_shared<const std::string>(second), 1);
  for (int i = 0; i < clients; ++i) EXPECT_EQ(read_within(socks[i], second.size(), 2.0), second) << "client " << i;
  ASSERT_TRUE(run_until([&] {
    server.broadcast(std::make_shared<const std::string>(std::string()), 0);
    return hub.out.nmea_sentences == 2u * clients;
  })) << hub.out.nmea_sentences;
  EXPECT_EQ(hub.out.nmea_bytes, (first.size() + second.size()) * clients);
}

TEST_F(Fanout, EchogramClientsOnWritersGetEachPingAsEncodedAndTheirRequestsAreAnsweredOnTheIoThread) {
  auto& server = start_echogram();
  constexpr int clients = 3;  // the two writers hold 2 and 1
  auto socks = connect(server.local_endpoint(), clients, hub.out.echogram_clients);
  // The last client asks for 30100 too: decoded on its writer, answered here, acked back.
  const auto start = ping::encode_frame(ping::id::continuous_start, ping::Writer().u16(ping::id::echotwin_ping_info).take());
  asio::write(socks.back(), asio::buffer(start));
  std::string ack_bytes;
  ASSERT_TRUE(run_until([&] {
    ack_bytes += drain(socks.back());
    return !ack_bytes.empty();
  }));
  ping::FrameDecoder acks;
  acks.feed(ack_bytes);
  auto ack = acks.next();
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->message_id, ping::id::ack);
  // Every ping's frames, byte for byte as encode_ping_messages gives them, to every client, in order.
  std::string plain, with_info;
  constexpr int pings = 10;
  for (int k = 0; k < pings; ++k) {
    const auto p = make_ping(static_cast<std::uint64_t>(k + 1), 1000);
    core::Sounding s;
    s.depth_below_transducer_m = 20.0 + k;
    const auto m = server::encode_ping_messages(*p, s, hub.ship_index, hub.scene.transducer.draft_m,
                                                hub.scene.device.sound_speed_mps, hub.input_alarm.active);
    plain += m.profile + m.profile6;
    with_info += m.profile + m.profile6 + m.info;
    hub.publishers.ping(p, s);
    io.poll();
  }
  for (int i = 0; i < clients - 1; ++i) EXPECT_EQ(read_bytes(socks[i], plain.size()), plain) << "client " << i;
  EXPECT_EQ(read_bytes(socks.back(), with_info.size()), with_info);
  // The writers' counts reach hub.out at the next ping's hand-back, on this thread.
  ASSERT_TRUE(run_until([&] {
    server.on_ping(make_ping(99, 0), core::Sounding{});  // no depth: a tiny ping
    return hub.out.echogram_frames >= static_cast<std::uint64_t>(pings * clients);
  })) << hub.out.echogram_frames;
  EXPECT_EQ(hub.out.echogram_frames_dropped, 0u);
  socks.front().close();
  ASSERT_TRUE(run_until([&] { return hub.out.echogram_clients == clients - 1; })) << hub.out.echogram_clients;
  EXPECT_EQ(hub.out.echogram_clients_dropped, 0u);
}

TEST_F(Fanout, APingReachesTheEchogramClientsOfABusyWriterWithoutWaitingForIt) {
  // The thread that has the ping sends its frames to every client with nothing queued, whichever
  // writer owns the client: a writer without the CPU holds up none of them (server/echogram.hpp).
  auto& server = start_echogram();
  constexpr int clients = 4;  // two on each writer
  auto socks = connect(server.local_endpoint(), clients, hub.out.echogram_clients);
  BusyWriters busy(*this);
  ASSERT_TRUE(busy.all_blocked());
  auto frames_of = [&](std::uint64_t number, double depth_m) {
    const auto p = make_ping(number, 1000);
    core::Sounding s;
    s.depth_below_transducer_m = depth_m;
    const auto m = server::encode_ping_messages(*p, s, hub.ship_index, hub.scene.transducer.draft_m,
                                                hub.scene.device.sound_speed_mps, hub.input_alarm.active);
    return std::pair{std::pair{p, s}, m.profile + m.profile6};
  };
  const auto [first, first_bytes] = frames_of(1, 21.0);
  hub.publishers.ping(first.first, first.second);
  // Every client has it while both writers are still busy (posted to their owners, none would).
  for (int i = 0; i < clients; ++i) EXPECT_EQ(read_within(socks[i], first_bytes.size(), 2.0), first_bytes) << "client " << i;
  busy.release();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // The next ping follows it once, in order: nothing was left queued to be written again.
  const auto [second, second_bytes] = frames_of(2, 22.0);
  hub.publishers.ping(second.first, second.second);
  for (int i = 0; i < clients; ++i) EXPECT_EQ(read_within(socks[i], second_bytes.size(), 2.0), second_bytes) << "client " << i;
  for (int i = 0; i < clients; ++i) EXPECT_EQ(drain(socks[i]), "") << "client " << i;
  server.on_ping(make_ping(3, 0), core::Sounding{});
  EXPECT_EQ(hub.out.echogram_frames, 3u * clients);  // each ping one frame set a client, all sent here
  EXPECT_EQ(hub.out.echogram_frames_dropped, 0u);
}

TEST_F(Fanout, APingSentFromTheEngineThreadIsNotSentAgainAtItsHandBack) {
  // The daemon's engine thread sends a ping's frames as soon as it has drawn it (server/daemon.cpp
  // Runner::ping); the io thread's hand-back of the same ping then sends nothing, and the next
  // ping that comes only by the hand-back (no engine: the depth only) is sent there.
  auto& server = start_echogram();
  constexpr int clients = 3;
  auto socks = connect(server.local_endpoint(), clients, hub.out.echogram_clients);
  const auto p1 = make_ping(1, 1000);
  core::Sounding s1;
  s1.depth_below_transducer_m = 31.0;
  const auto m1 = server::encode_ping_messages(*p1, s1, hub.ship_index, hub.scene.transducer.draft_m,
                                               hub.scene.device.sound_speed_mps, false);
  std::thread engine([&] {
    server::PingFrames frames(p1, s1, hub.ship_index, hub.scene.transducer.draft_m, hub.scene.device.sound_speed_mps, false);
    server.send_ping_now(frames, p1.get());
  });
  engine.join();
  for (int i = 0; i < clients; ++i)
    EXPECT_EQ(read_within(socks[i], (m1.profile + m1.profile6).size(), 2.0), m1.profile + m1.profile6) << "client " << i;
  hub.publishers.ping(p1, s1);  // its hand-back
  const auto p2 = make_ping(2, 0);
  const auto m2 = server::encode_ping_messages(*p2, core::Sounding{}, hub.ship_index, hub.scene.transducer.draft_m,
                                               hub.scene.device.sound_speed_mps, hub.input_alarm.active);
  hub.publishers.ping(p2, core::Sounding{});
  // Ping 2 follows ping 1 directly: ping 1 came once.
  for (int i = 0; i < clients; ++i)
    EXPECT_EQ(read_within(socks[i], (m2.profile + m2.profile6).size(), 2.0), m2.profile + m2.profile6) << "client " << i;
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (int i = 0; i < clients; ++i) EXPECT_EQ(drain(socks[i]), "") << "client " << i;
  server.on_ping(make_ping(3, 0), core::Sounding{});
  EXPECT_EQ(hub.out.echogram_frames, 3u * clients);
}

TEST_F(Fanout, ASilentEchogramClientIsDroppedPastItsLimitAndAReaderMissesNoPing) {
  server::EchogramLimits limits;
  limits.queue_frames = 4;
  limits.drop_limit = 8;
  limits.send_buffer_bytes = 4096;
  auto& server = start_echogram(limits);
  tcp::socket silent(client_io), reader(client_io);
  silent.open(tcp::v4());
  silent.set_option(asio::socket_base::receive_buffer_size(4096));
  silent.connect(server.local_endpoint());
  reader.connect(server.local_endpoint());
  ASSERT_TRUE(run_until([&] { return hub.out.echogram_clients == 2; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ping::FrameDecoder got;
  std::uint64_t sent = 0, last_number = 0, profiles = 0;
  auto read_reader = [&] {
    got.feed(drain(reader));
    while (auto f = got.next()) {
      if (f->message_id != ping::id::profile) continue;
      const auto pr = ping::decode_profile(f->payload);
      ASSERT_TRUE(pr);
      // Every ping, in order: the silent client's queue never held the reader back.
      EXPECT_EQ(pr->ping_number, last_number + 1);
      last_number = pr->ping_number;
      ++profiles;
    }
  };
  ASSERT_TRUE(run_until([&] {
    hub.publishers.ping(make_ping(++sent, 1000), core::Sounding{});
    // 10 ms a ping: the reader's queue of 4 holds 40 ms of a writer waiting for a CPU.
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    read_reader();
    return hub.out.echogram_clients_dropped == 1;
  })) << "sent " << sent << ", dropped frames " << hub.out.echogram_frames_dropped;
  EXPECT_EQ(hub.out.echogram_clients, 1u);
  // One discard past the limit *in a row* drops it (server/client_queue.hpp), counted on the
  // writer. Discards before the kernel stopped taking its frames do not count towards the run (a
  // write that completes ends it), and how many frames the kernel's buffers took first depends on
  // when the writer got the CPU: 15 were seen once on a loaded machine. So at least the limit
  // plus one, and the reader's every ping, in order, below.
  server.on_ping(make_ping(++sent, 1000), core::Sounding{});
  EXPECT_GE(hub.out.echogram_frames_dropped, limits.drop_limit + 1);
  ASSERT_TRUE(run_until([&] {
    read_reader();
    return profiles == sent;
  })) << profiles << " of " << sent;
}
