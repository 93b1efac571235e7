#pragma once
// The depth logbook (IMO MSC.74(69) Annex 4: depths and time kept for 12 h): one row per ship per
// second in SQLite, WAL journal. A writer thread commits each batch as it arrives, so the io thread
// never waits on the disk and a kill -9 at any moment loses at most the row of the current second;
// WAL with synchronous=NORMAL never leaves a corrupt file after a process kill (sqlite.org/wal.html).
// Rows older than the retention are deleted once a minute. The file survives restarts: a restarted
// daemon appends to it (rows are keyed by ship and second, so a second written twice is kept once).
//
// The HTTP side (/api/logbook?from=&to=&ship=&format=csv) calls query() and a renderer. query()
// reads on its own connection under a mutex: safe from any thread, and WAL lets it read while the
// writer writes. A 12 h query of one ship is 43200 rows (~10 ms); callers that must not wait can
// run it on a worker and post the answer back.

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/pipeline.hpp"

struct sqlite3;

namespace echotwin::server {

class LogbookError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Logbook {
 public:
  /// Opens (creating if needed) the logbook file; throws LogbookError naming the file and reason.
  /// retention_s: rows older than this (by t_s against the newest row) are deleted; >= 12 h.
  Logbook(const std::string& path, double retention_s = 12 * 3600.0);
  ~Logbook();
  Logbook(const Logbook&) = delete;
  Logbook& operator=(const Logbook&) = delete;

  /// Queues rows for the writer (never blocks on the disk). Thread-safe.
  void append(std::vector<LogbookRow> rows);
  /// Waits until everything queued so far is committed (tests, shutdown).
  void flush();
  /// Rows with from_t_s <= t_s <= to_t_s, ordered by time then ship; ship empty = every ship.
  /// At most `limit` rows (the earliest). Thread-safe.
  std::vector<LogbookRow> query(double from_t_s, double to_t_s, const std::string& ship = {},
                                std::size_t limit = 200000) const;

  std::uint64_t rows_written() const;
  std::uint64_t errors() const;
  const std::string& path() const { return path_; }

 private:
  void writer_loop();
  void write_batch(const std::vector<LogbookRow>& rows);
  std::string path_;
  double retention_s_;
  sqlite3* write_db_ = nullptr;
  sqlite3* read_db_ = nullptr;
  mutable std::mutex read_mutex_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::condition_variable done_cv_;
  std::vector<LogbookRow> queue_;
  std::uint64_t queued_batches_ = 0, written_batches_ = 0;
  std::uint64_t rows_written_ = 0, errors_ = 0;
  double last_prune_t_s_ = -1e300;
  bool stop_ = false;
  std::thread writer_;
};

/// {"rows":[{"t_s":..,"ship_id":..,"lat_deg":..,...}]} with null for absent values.
std::string render_logbook_json(const std::vector<LogbookRow>& rows);
/// CSV with a header line: t_s,utc,ship_id,lat_deg,lon_deg,depth_below_transducer_m,
/// depth_below_surface_m,depth_below_keel_m,range_m,shallow_alarm,input_alarm,ping_number,
/// real_depth_below_surface_m,twin_residual_m,chart_alarm,input_age_s,input_gap
/// (empty fields for absent values).
std::string render_logbook_csv(const std::vector<LogbookRow>& rows);

}  // namespace echotwin::server
