#include "speleo/io/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <string>
#include <vector>

#include "test_env.hpp"

namespace speleo::io {
namespace {

using test::ScratchDir;

std::vector<std::string> names_in(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(AtomicWrite, ReplacesTheWholeFileAndLeavesNoTemporaryFile) {
  ScratchDir dir;
  test::write_file(dir / "f.txt", std::string(10000, 'a'));
  write_file_atomic(dir / "f.txt", "short");
  EXPECT_EQ(test::read_file(dir / "f.txt"), "short");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"f.txt"});
}

TEST(AtomicWrite, IntoAMissingFolderFailsNamingTheFileAndCreatesNothing) {
  ScratchDir dir;
  const auto target = dir / "missing" / "f.txt";
  try {
    write_file_atomic(target, "data");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(names_in(dir.path()).empty());
}

// A write that fails half-way (the file-size limit stands in for a full disk) leaves the old file as it was.
TEST(AtomicWrite, AWriteThatFailsHalfWayLeavesTheOldFileIntactAndNoTemporaryFile) {
  ScratchDir dir;
  const std::string old_content(3000, 'o');
  test::write_file(dir / "f.bin", old_content);

  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  auto* saved_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    write_file_atomic(dir / "f.bin", std::string(1 << 20, 'n'));
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, saved_handler);

  EXPECT_NE(error.find("f.bin: writing failed"), std::string::npos) << error;
  EXPECT_EQ(test::read_file(dir / "f.bin"), old_content);
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"f.bin"});
}

TEST(AtomicWrite, WhenTheRenameFailsTheTargetIsUntouchedAndTheTemporaryFileRemoved) {
  ScratchDir dir;
  std::filesystem::create_directory(dir / "target");
  test::write_file(dir / "target" / "inside.txt", "keep");
  EXPECT_THROW(write_file_atomic(dir / "target", "data"), std::runtime_error);
  EXPECT_EQ(test::read_file(dir / "target" / "inside.txt"), "keep");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"target"});
}

TEST(AtomicWrite, IntoAReadOnlyFolderFailsAndLeavesTheOldFileIntact) {
  if (geteuid() == 0) GTEST_SKIP() << "running as root: folder permissions do not stop writes";
  ScratchDir dir;
  std::filesystem::create_directory(dir / "ro");
  test::write_file(dir / "ro" / "f.txt", "old");
  ASSERT_EQ(chmod((dir / "ro").c_str(), 0555), 0);
  EXPECT_THROW(write_file_atomic(dir / "ro" / "f.txt", "new"), std::runtime_error);
  chmod((dir / "ro").c_str(), 0755);
  EXPECT_EQ(test::read_file(dir / "ro" / "f.txt"), "old");
  EXPECT_EQ(names_in(dir / "ro"), std::vector<std::string>{"f.txt"});
}

}  // namespace
}  // namespace speleo::io
