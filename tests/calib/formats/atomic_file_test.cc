#include "rigcal/calib/formats/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

class AtomicFile : public ::testing::Test {
 protected:
  test::ScratchDir scratch_{"atomic-file-test"};
  // The tests take permissions away; give them back so that the directory can be removed.
  void TearDown() override { fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add); }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  const fs::path dir_ = scratch_.path();
};

TEST_F(AtomicFile, ReplacesTheContentAndLeavesNoTemporary) {
  const std::string path = (dir_ / "a.yaml").string();
  write_file_atomically(path, "first\n");
  EXPECT_EQ(read_file(path), "first\n");
  const std::string big(3 << 20, 'x');  // several write() calls
  write_file_atomically(path, big);
  EXPECT_EQ(read_file(path), big);
  write_file_atomically(path, std::string("with\0nul", 8));
  EXPECT_EQ(read_file(path), std::string("with\0nul", 8));
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, FailureInAMissingDirectoryThrowsNamingThePath) {
  const std::string path = (dir_ / "missing" / "a.yaml").string();
  try {
    write_file_atomically(path, "x");
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code(), std::errc::no_such_file_or_directory);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

TEST_F(AtomicFile, FailureInAReadOnlyDirectoryLeavesTheOldFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores directory permissions";
  const std::string path = (dir_ / "a.yaml").string();
  write_file_atomically(path, "old content\n");
  fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec, fs::perm_options::replace);
  EXPECT_THROW(write_file_atomically(path, "new content\n"), std::system_error);
  fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add);
  EXPECT_EQ(read_file(path), "old content\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, FailureToCreateTheTemporaryLeavesTheOldFile) {
  // No file descriptor left makes creating the temporary fail before anything is replaced
  // (unlike permissions, this also stops root).
  const std::string path = (dir_ / "a.yaml").string();
  write_file_atomically(path, "old content\n");
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &saved), 0);
  rlimit none = saved;
  none.rlim_cur = 0;
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &none), 0);
  bool threw = false;
  try {
    write_file_atomically(path, "new content\n");
  } catch (const std::system_error&) {
    threw = true;
  }
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &saved), 0);
  EXPECT_TRUE(threw);
  EXPECT_EQ(read_file(path), "old content\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, FailedRenameLeavesTheOldFileAndRemovesTheTemporary) {
  // A directory in the way: the temporary is written, the rename fails (EISDIR), works as root too.
  const fs::path target = dir_ / "d";
  fs::create_directories(target / "inside");
  EXPECT_THROW(write_file_atomically(target.string(), "x"), std::system_error);
  EXPECT_TRUE(fs::is_directory(target / "inside"));
  EXPECT_EQ(entries(), 1u);  // no temporary left beside it
}

TEST_F(AtomicFile, ReadOfADirectoryThrows) {
  try {
    read_file(dir_.string());
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code(), std::errc::is_a_directory);
  }
}

TEST_F(AtomicFile, ReadOfAMissingFileThrowsNamingIt) {
  const std::string path = (dir_ / "nope").string();
  try {
    read_file(path);
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

}  // namespace
}  // namespace rigcal
