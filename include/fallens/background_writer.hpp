#pragma once
// Writes on a thread of its own, in the order the writes were handed over, so that the loop
// handing them over never waits on the file system. Rank 0's loop serves every rank and
// checkpoints every run: creating a file has cost it up to 700 us here (docs/performance.md,
// session 16) and costs a metadata server's round trip on a cluster's parallel file system,
// time in which no rank got its next run.
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace fallens {

class BackgroundWriter {
 public:
  using Write = std::function<void()>;
  // At most `max_waiting_bytes` of writes wait at a time (one larger write waits alone): a file
  // system slower than the runs holds the loop back instead of filling the memory with results.
  explicit BackgroundWriter(size_t max_waiting_bytes);
  ~BackgroundWriter();  // close()
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;

  // Hands over a write of `bytes`, waiting for room. After a write failed, nothing more is
  // written: the write is dropped.
  void push(Write write, size_t bytes);
  // Returns once every write handed over is done, or one failed; the thread ends. Idempotent.
  void close();
  // What the first failed write threw (its what()), if one failed.
  [[nodiscard]] std::optional<std::string> failure() const;
  [[nodiscard]] int64_t written() const;       // writes done without failing
  [[nodiscard]] double busy_seconds() const;  // time spent writing

 private:
  void work();

  struct Waiting {
    Write write;
    size_t bytes;
  };
  const size_t max_waiting_bytes_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Waiting> waiting_;
  size_t waiting_bytes_ = 0;
  bool closing_ = false;
  std::optional<std::string> failure_;
  int64_t written_ = 0;
  double busy_seconds_ = 0.0;
  std::thread thread_;  // last: started once the rest is built
};

}  // namespace fallens
