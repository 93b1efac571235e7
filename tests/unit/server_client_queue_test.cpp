#include "server/client_queue.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace echotwin::server {
namespace {

/// Writes everything queued, in order, as a reading client would receive it.
std::vector<int> drain(ClientQueue<int>& q) {
  std::vector<int> got;
  while (const int* next = q.start_write()) {
    got.push_back(*next);
    q.finish_write();
  }
  return got;
}

TEST(ClientQueue, HoldsUpToCapacityInOrder) {
  ClientQueue<int> q({.capacity = 3, .drop_limit = 10});
  EXPECT_EQ(q.push(1), QueuePush::queued);
  EXPECT_EQ(q.push(2), QueuePush::queued);
  EXPECT_EQ(q.push(3), QueuePush::queued);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.droppable(), 3u);
  EXPECT_EQ(q.discarded_total(), 0u);
  EXPECT_EQ(drain(q), (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.droppable(), 0u);
}

TEST(ClientQueue, FullQueueDiscardsTheOldest) {
  ClientQueue<int> q({.capacity = 3, .drop_limit = 10});
  for (int i = 1; i <= 3; ++i) q.push(i);
  EXPECT_EQ(q.push(4), QueuePush::discarded);
  EXPECT_EQ(q.push(5), QueuePush::discarded);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.discarded_total(), 2u);
  EXPECT_EQ(q.discarded_in_a_row(), 2u);
  EXPECT_EQ(drain(q), (std::vector<int>{3, 4, 5}));
}

TEST(ClientQueue, TheItemBeingWrittenIsNeverDiscarded) {
  // It is partly on the wire: discarding it would cut a sentence or a frame in two.
  ClientQueue<int> q({.capacity = 3, .drop_limit = 10});
  for (int i = 1; i <= 3; ++i) q.push(i);
  ASSERT_EQ(*q.start_write(), 1);
  EXPECT_EQ(q.push(4), QueuePush::discarded);  // 2 goes, not 1
  EXPECT_EQ(q.push(5), QueuePush::discarded);  // then 3
  EXPECT_EQ(q.size(), 3u);
  q.finish_write();
  EXPECT_EQ(drain(q), (std::vector<int>{4, 5}));
}

TEST(ClientQueue, CapacityOneWhileWritingDiscardsThePushedItem) {
  // The bound holds even when the only droppable item is in flight.
  ClientQueue<int> q({.capacity = 1, .drop_limit = 10});
  EXPECT_EQ(q.push(1), QueuePush::queued);
  ASSERT_EQ(*q.start_write(), 1);
  EXPECT_EQ(q.push(2), QueuePush::discarded);
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.discarded_total(), 1u);
  q.finish_write();
  EXPECT_EQ(q.push(3), QueuePush::queued);
  EXPECT_EQ(drain(q), (std::vector<int>{3}));
}

TEST(ClientQueue, OneDiscardPastTheLimitDropsTheClient) {
  ClientQueue<int> q({.capacity = 2, .drop_limit = 3});
  q.push(1);
  q.push(2);
  for (int i = 3; i <= 5; ++i) EXPECT_EQ(q.push(i), QueuePush::discarded) << i;
  EXPECT_EQ(q.discarded_in_a_row(), 3u);
  EXPECT_EQ(q.push(6), QueuePush::over_limit);
  EXPECT_EQ(q.discarded_total(), 4u);  // 6 is lost too
  // Nothing was queued by the refused push.
  EXPECT_EQ(drain(q), (std::vector<int>{4, 5}));
}

TEST(ClientQueue, ACompletedWriteEndsTheRunOfDiscards) {
  ClientQueue<int> q({.capacity = 2, .drop_limit = 3});
  q.push(1);
  q.push(2);
  for (int i = 3; i <= 5; ++i) q.push(i);
  ASSERT_EQ(q.discarded_in_a_row(), 3u);
  q.start_write();
  q.finish_write();  // the client read one
  EXPECT_EQ(q.discarded_in_a_row(), 0u);
  EXPECT_EQ(q.push(6), QueuePush::queued);
  for (int i = 7; i <= 9; ++i) EXPECT_EQ(q.push(i), QueuePush::discarded) << i;
  EXPECT_EQ(q.push(10), QueuePush::over_limit);
  EXPECT_EQ(q.discarded_total(), 7u);  // 1, 2, 3 before the write; 5, 6, 7 and the refused 10 after
}

TEST(ClientQueue, KeptItemsAreNeitherDiscardedNorCounted) {
  ClientQueue<std::string> q({.capacity = 2, .drop_limit = 10});
  q.push("p1");
  q.push_kept("reply1");
  q.push("p2");
  q.push_kept("reply2");
  EXPECT_EQ(q.size(), 4u);
  EXPECT_EQ(q.droppable(), 2u);
  EXPECT_EQ(q.push("p3"), QueuePush::discarded);  // p1 goes; the replies stay
  std::vector<std::string> got;
  while (const auto* next = q.start_write()) {
    got.push_back(*next);
    q.finish_write();
  }
  EXPECT_EQ(got, (std::vector<std::string>{"reply1", "p2", "reply2", "p3"}));
}

TEST(ClientQueue, WritingAKeptItemDoesNotEndTheRun) {
  // Only a droppable item written shows that the client keeps up with the stream.
  ClientQueue<int> q({.capacity = 1, .drop_limit = 1});
  q.push_kept(100);
  q.push(1);
  ASSERT_EQ(*q.start_write(), 100);
  EXPECT_EQ(q.push(2), QueuePush::discarded);  // 1 goes
  q.finish_write();
  EXPECT_EQ(q.discarded_in_a_row(), 1u);
  EXPECT_EQ(q.push(3), QueuePush::over_limit);
}

TEST(ClientQueue, ClearEmptiesAndKeepsTheCounts) {
  ClientQueue<int> q({.capacity = 1, .drop_limit = 10});
  q.push(1);
  q.push(2);
  q.start_write();
  q.clear();
  EXPECT_TRUE(q.empty());
  EXPECT_FALSE(q.writing());
  EXPECT_EQ(q.droppable(), 0u);
  EXPECT_EQ(q.discarded_total(), 1u);
  EXPECT_EQ(q.push(3), QueuePush::queued);
}

TEST(ClientQueue, SlowReaderGetsAnIncreasingStreamAndEveryItemIsAccounted) {
  // Property loop: a client that completes one write in every seven pushes never has more than
  // the capacity queued, receives items in increasing order ending with the newest, and every
  // item pushed is either written or counted as discarded.
  const ClientQueueLimits lim{.capacity = 5, .drop_limit = 1000000};
  ClientQueue<int> q(lim);
  std::vector<int> written;
  int in_flight = -1;
  auto start = [&] {
    if (const int* next = q.start_write()) in_flight = *next;
  };
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    ASSERT_NE(q.push(i), QueuePush::over_limit);
    ASSERT_LE(q.size(), lim.capacity);
    if (!q.writing()) start();
    if (i % 7 == 6) {
      written.push_back(in_flight);
      q.finish_write();
      start();
    }
  }
  while (q.writing()) {
    written.push_back(in_flight);
    q.finish_write();
    start();
  }
  EXPECT_EQ(written.size() + q.discarded_total(), static_cast<std::size_t>(n));
  EXPECT_GT(q.discarded_total(), 0u);
  for (std::size_t k = 1; k < written.size(); ++k) ASSERT_LT(written[k - 1], written[k]) << k;
  EXPECT_EQ(written.back(), n - 1);
}

}  // namespace
}  // namespace echotwin::server
