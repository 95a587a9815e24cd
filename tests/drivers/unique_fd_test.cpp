// The owning descriptor: each way of letting go closes exactly once, and a
// moved-from or released owner closes nothing.
#include "posix/unique_fd.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/eventfd.h>

#include <cerrno>
#include <utility>

namespace omega {
namespace {

bool is_open(int fd) {
  return fcntl(fd, F_GETFD) != -1;
}

int fresh_fd() {
  const int fd = eventfd(0, EFD_CLOEXEC);
  EXPECT_GE(fd, 0);
  return fd;
}

TEST(UniqueFd, ClosesWhenItGoes) {
  const int fd = fresh_fd();
  {
    const UniqueFd owner(fd);
    EXPECT_TRUE(owner.valid());
    EXPECT_EQ(owner.get(), fd);
    EXPECT_TRUE(is_open(fd));
  }
  EXPECT_FALSE(is_open(fd));
}

TEST(UniqueFd, AMoveHandsOverAndTheSourceOwnsNothing) {
  const int fd = fresh_fd();
  UniqueFd first(fd);
  UniqueFd second(std::move(first));
  EXPECT_FALSE(first.valid());  // NOLINT(bugprone-use-after-move): the point of the test
  EXPECT_EQ(second.get(), fd);
  UniqueFd third;
  third = std::move(second);
  EXPECT_EQ(third.get(), fd);
  EXPECT_TRUE(is_open(fd));
  third.reset();
  EXPECT_FALSE(is_open(fd));
}

TEST(UniqueFd, AssigningOverAnOwnerClosesWhatItHeld) {
  const int old_fd = fresh_fd();
  const int new_fd = fresh_fd();
  UniqueFd owner(old_fd);
  owner = UniqueFd(new_fd);
  EXPECT_FALSE(is_open(old_fd));
  EXPECT_TRUE(is_open(new_fd));
  owner.reset(-3);  // a failed open's result: owns nothing
  EXPECT_FALSE(owner.valid());
  EXPECT_FALSE(is_open(new_fd));
}

TEST(UniqueFd, ReleaseGivesItUpOpen) {
  const int fd = fresh_fd();
  int released = -1;
  {
    UniqueFd owner(fd);
    released = owner.release();
    EXPECT_FALSE(owner.valid());
  }
  EXPECT_EQ(released, fd);
  EXPECT_TRUE(is_open(fd));
  UniqueFd cleanup(released);
}

TEST(UniqueFd, CloseReportsTheResultAndOwnsNothingAfter) {
  const int fd = fresh_fd();
  UniqueFd owner(fd);
  EXPECT_EQ(owner.close(), 0);
  EXPECT_FALSE(owner.valid());
  EXPECT_FALSE(is_open(fd));
  EXPECT_EQ(owner.close(), 0) << "closing nothing is not an error";
  // A descriptor someone else closed: close(2) fails with EBADF, and it says so.
  const int stolen = fresh_fd();
  UniqueFd victim(stolen);
  ASSERT_EQ(::close(stolen), 0);
  errno = 0;
  EXPECT_EQ(victim.close(), -1);
  EXPECT_EQ(errno, EBADF);
}

}  // namespace
}  // namespace omega
