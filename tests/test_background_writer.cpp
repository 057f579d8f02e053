// BackgroundWriter: rank 0's checkpoints written off its MPI loop, in order, with the first
// failure kept and nothing written after it, and a bounded number waiting.
#include "fallens/background_writer.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>
#include <vector>

namespace fallens {
namespace {

TEST(BackgroundWriter, WritesEverythingInOrderBeforeCloseReturns) {
  std::vector<int> done;  // touched by the writer's thread only, read after close()
  BackgroundWriter writer(8);
  for (int i = 0; i < 1000; ++i) writer.push([&done, i] { done.push_back(i); }, 1);
  writer.close();
  ASSERT_EQ(done.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(done[i], i);
  EXPECT_EQ(writer.written(), 1000);
  EXPECT_FALSE(writer.failure().has_value());
  writer.close();  // idempotent
  EXPECT_EQ(writer.written(), 1000);
}

TEST(BackgroundWriter, DestructionFinishesTheWritesHandedOver) {
  std::vector<int> done;
  {
    BackgroundWriter writer(4);
    for (int i = 0; i < 50; ++i) writer.push([&done, i] { done.push_back(i); }, 1);
  }
  EXPECT_EQ(done.size(), 50u);
}

TEST(BackgroundWriter, KeepsTheFirstFailureAndWritesNothingAfterIt) {
  std::vector<int> done;
  BackgroundWriter writer(16);
  for (int i = 0; i < 10; ++i)
    writer.push([&done, i] {
      if (i == 3) throw std::runtime_error("cannot write checkpoint 'x/run-000003.h5': No space left on device");
      if (i == 5) throw std::runtime_error("a second failure, never reached");
      done.push_back(i);
    }, 1);
  writer.close();
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(writer.written(), 3);
  ASSERT_TRUE(writer.failure().has_value());
  EXPECT_EQ(*writer.failure(), "cannot write checkpoint 'x/run-000003.h5': No space left on device");
}

TEST(BackgroundWriter, APushAfterAFailureIsDropped) {
  BackgroundWriter writer(4);
  writer.push([] { throw std::runtime_error("full"); }, 1);
  while (!writer.failure()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  bool ran = false;
  writer.push([&ran] { ran = true; }, 1);
  writer.close();
  EXPECT_FALSE(ran);
  EXPECT_EQ(writer.written(), 0);
}

TEST(BackgroundWriter, APushWaitsWhileTheBytesWaitingWouldPassTheBound) {
  BackgroundWriter writer(100);
  std::promise<void> started, release;
  std::shared_future<void> gate = release.get_future().share();
  std::vector<int> done;
  writer.push([&, gate] {
    started.set_value();
    gate.wait();
    done.push_back(0);
  }, 1000);  // larger than the bound: it waits alone
  started.get_future().wait();  // write 0 is being written: nothing waits
  writer.push([&done] { done.push_back(1); }, 60);
  writer.push([&done] { done.push_back(2); }, 40);  // 100 bytes wait: full
  std::atomic<bool> pushed{false};
  std::thread third([&] {
    writer.push([&done] { done.push_back(3); }, 1);
    pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(pushed.load()) << "a push went through with the bound's bytes waiting";
  release.set_value();
  third.join();
  EXPECT_TRUE(pushed.load());
  writer.close();
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2, 3}));
}

TEST(BackgroundWriter, CountsTheTimeSpentWriting) {
  BackgroundWriter writer(4);
  for (int i = 0; i < 3; ++i) writer.push([] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }, 1);
  writer.close();
  EXPECT_GE(writer.busy_seconds(), 0.055);
  EXPECT_LT(writer.busy_seconds(), 10.0);
}

}  // namespace
}  // namespace fallens
