#include "fallens/background_writer.hpp"

#include <chrono>
#include <exception>
#include <utility>

namespace fallens {

BackgroundWriter::BackgroundWriter(size_t max_waiting_bytes)
    : max_waiting_bytes_(max_waiting_bytes), thread_([this] { work(); }) {}

BackgroundWriter::~BackgroundWriter() { close(); }

void BackgroundWriter::push(Write write, size_t bytes) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] {
    return waiting_.empty() || waiting_bytes_ + bytes <= max_waiting_bytes_ || failure_ || closing_;
  });
  if (failure_ || closing_) return;
  waiting_.push_back(Waiting{std::move(write), bytes});
  waiting_bytes_ += bytes;
  changed_.notify_all();
}

void BackgroundWriter::close() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::optional<std::string> BackgroundWriter::failure() const {
  std::lock_guard lock(mutex_);
  return failure_;
}

int64_t BackgroundWriter::written() const {
  std::lock_guard lock(mutex_);
  return written_;
}

double BackgroundWriter::busy_seconds() const {
  std::lock_guard lock(mutex_);
  return busy_seconds_;
}

void BackgroundWriter::work() {
  std::unique_lock lock(mutex_);
  while (true) {
    changed_.wait(lock, [&] { return !waiting_.empty() || closing_; });
    if (waiting_.empty()) return;  // closing, with everything handed over written
    Write write = std::move(waiting_.front().write);
    waiting_bytes_ -= waiting_.front().bytes;
    waiting_.pop_front();
    lock.unlock();
    changed_.notify_all();  // room for one more
    const auto start = std::chrono::steady_clock::now();
    std::optional<std::string> failed;
    try {
      write();
    } catch (const std::exception& e) {
      failed = e.what();
    }
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    lock.lock();
    busy_seconds_ += took;
    if (failed) {
      failure_ = std::move(failed);
      waiting_.clear();  // nothing more is written
      waiting_bytes_ = 0;
      changed_.notify_all();  // a push waiting for room gives up
      return;
    }
    ++written_;
  }
}

}  // namespace fallens
