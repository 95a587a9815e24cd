// The lock-free hand-off: values come out whole and in order, a reader that
// falls a ring behind is told it lost values, and a racing reader never sees
// a torn value.
#include "omegad/seqlock.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "allocation_counter.hpp"
#include "omegad/byte_queue.hpp"
#include "omegad/publisher.hpp"

#include <sys/socket.h>
#include <unistd.h>

namespace omega::service {
namespace {

struct Wide {
  std::array<std::uint64_t, 16> words{};  // every word = the same value when whole
};

TEST(SeqlockCell, EmptyThenStoredValue) {
  SeqlockCell<Wide> cell;
  Wide out;
  EXPECT_FALSE(cell.load(out));
  Wide in;
  in.words.fill(7);
  cell.store(in);
  ASSERT_TRUE(cell.load(out));
  EXPECT_EQ(out.words[15], 7u);
}

TEST(SeqlockRing, ReadsInOrderAndReportsLoss) {
  SeqlockRing<Wide, 8> ring;
  Wide w;
  EXPECT_EQ(ring.read(0, w), RingRead::kNotYet);
  EXPECT_FALSE(ring.latest(w));
  for (std::uint64_t i = 0; i < 20; ++i) {
    Wide in;
    in.words.fill(i);
    ring.push(in);
  }
  EXPECT_EQ(ring.published(), 20u);
  EXPECT_EQ(ring.read(11, w), RingRead::kLost) << "index 11 was overwritten by 19";
  ASSERT_EQ(ring.read(12, w), RingRead::kOk);
  EXPECT_EQ(w.words[0], 12u);
  ASSERT_EQ(ring.read(19, w), RingRead::kOk);
  EXPECT_EQ(w.words[3], 19u);
  EXPECT_EQ(ring.read(20, w), RingRead::kNotYet);
  ASSERT_TRUE(ring.latest(w));
  EXPECT_EQ(w.words[9], 19u);
}

TEST(SeqlockRing, ConcurrentReaderNeverSeesATornValue) {
  static SeqlockRing<Wide, 64> ring;  // static: large for a stack frame
  constexpr std::uint64_t kValues = 1'000'000;
  std::atomic<bool> done{false};
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  std::uint64_t good = 0;
  std::thread reader([&] {
    std::uint64_t last = 0;
    while (!done.load()) {
      Wide w;
      const std::uint64_t newest = ring.published();
      // Alternately the newest value and one a little behind it, which the
      // writer is about to overwrite: the read most likely to race.
      const std::uint64_t index = (good % 2 == 0 || newest < 60) ? newest - 1 : newest - 60;
      if (newest == 0 || ring.read(index, w) != RingRead::kOk) continue;
      for (const auto word : w.words) torn += word != index ? 1 : 0;
      if (good % 2 == 0) {
        backwards += w.words[0] < last ? 1 : 0;
        last = w.words[0];
      }
      ++good;
    }
  });
  for (std::uint64_t i = 0; i < kValues; ++i) {
    Wide in;
    in.words.fill(i);
    ring.push(in);
  }
  done = true;
  reader.join();
  EXPECT_EQ(torn, 0u) << "a value that came out must be whole and the one asked for";
  EXPECT_EQ(backwards, 0u);
  EXPECT_GT(good, 10u) << "the reader must have overlapped the writer";
}

TEST(Publisher, SampleFitsTheSeqlock) {
  static Publisher publisher;
  PublishedSample s;
  s.seq = 5;
  s.omega = 1.5;
  publisher.push(s);
  PublishedSample out;
  ASSERT_TRUE(publisher.latest(out));
  EXPECT_EQ(out.seq, 5u);
  EXPECT_DOUBLE_EQ(out.omega, 1.5);
  EXPECT_FALSE(present(out.sigma)) << "unset values stay missing through the hand-off";
}

TEST(Publisher, PushAllocatesNothing) {
  static Publisher publisher;
  PublishedSample s;
  const std::uint64_t before = test::allocation_count();
  for (std::uint64_t i = 0; i < 10'000; ++i) {
    s.seq = i;
    publisher.push(s);
  }
  EXPECT_EQ(test::allocation_count() - before, 0u) << "the sampling thread pushes every pair";
  EXPECT_EQ(publisher.published(), 10'000u);
}

TEST(ByteQueue, WholeMessagesOnlyAndWrapAround) {
  ByteQueue queue(10);
  EXPECT_TRUE(queue.push("abcdef"));
  EXPECT_FALSE(queue.push("ghijk")) << "5 bytes do not fit in the 4 left: refused whole";
  EXPECT_EQ(queue.size(), 6u);
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  EXPECT_EQ(queue.flush_to(fds[0]), 6);
  EXPECT_TRUE(queue.empty());
  EXPECT_TRUE(queue.push("1234567"));
  EXPECT_TRUE(queue.push("890"));
  EXPECT_EQ(queue.free_space(), 0u);
  EXPECT_EQ(queue.flush_to(fds[0]), 10);
  char buffer[32] = {};
  EXPECT_EQ(read(fds[1], buffer, sizeof buffer), 16);
  EXPECT_EQ(std::string(buffer, 16), "abcdef1234567890");
  close(fds[0]);
  close(fds[1]);
}

TEST(ByteQueue, WrappedContentSurvivesGrowth) {
  ByteQueue queue(64 * 1024);
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  std::string expected;
  std::string received;
  for (int i = 0; i < 2000; ++i) {
    const std::string message =
        std::to_string(i) + std::string(static_cast<std::size_t>(i % 50), 'x') + "\n";
    ASSERT_TRUE(queue.push(message));
    expected += message;
    if (i % 7 == 0) {
      ASSERT_GE(queue.flush_to(fds[0]), 0);
      char buffer[65536];
      const ssize_t n = read(fds[1], buffer, sizeof buffer);
      if (n > 0) received.append(buffer, static_cast<std::size_t>(n));
    }
  }
  while (!queue.empty()) {
    ASSERT_GE(queue.flush_to(fds[0]), 0);
    char buffer[65536];
    const ssize_t n = read(fds[1], buffer, sizeof buffer);
    if (n > 0) received.append(buffer, static_cast<std::size_t>(n));
  }
  EXPECT_EQ(received, expected);
  close(fds[0]);
  close(fds[1]);
}

}  // namespace
}  // namespace omega::service
