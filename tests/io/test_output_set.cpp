// The output-set transaction (all outputs replaced together or none) and the
// refusal of output formats write_sequence does not have.

#include <cager/errors.hpp>
#include <cager/io/output_set.hpp>
#include <cager/io/sequence_io.hpp>

#include "io_test_util.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace cager {
namespace {

namespace fs = std::filesystem;
void put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
std::string get(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `fn`, expects an E whose message contains `file`.
template <typename E, typename Fn>
void expect_error_naming(Fn&& fn, const std::string& file) {
  try {
    fn();
    ADD_FAILURE() << "no error for " << file;
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
}

/// The pid of a process that has exited and been reaped.
long dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

TEST(OutputSet, CommitReplacesEveryTargetAtOnce) {
  test::ScratchDir dir;
  put(dir.file("a.txt"), "old a");
  put(dir.file("b.txt"), "old b");
  OutputSet set;
  put(set.stage(dir.file("a.txt")), "new a");
  put(set.stage(dir.file("sub/b.txt")), "new b");
  EXPECT_EQ(get(dir.file("a.txt")), "old a");  // nothing replaced before commit
  set.commit();
  EXPECT_EQ(get(dir.file("a.txt")), "new a");
  EXPECT_EQ(get(dir.file("sub/b.txt")), "new b");
  for (const auto& e : fs::recursive_directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(OutputSet, WithoutCommitNothingIsReplacedAndNothingLeft) {
  test::ScratchDir dir;
  put(dir.file("a.txt"), "old a");
  {
    OutputSet set;
    put(set.stage(dir.file("a.txt")), "new a");
    put(set.stage(dir.file("c.txt")), "new c");
  }
  EXPECT_EQ(get(dir.file("a.txt")), "old a");
  EXPECT_FALSE(fs::exists(dir.file("c.txt")));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(OutputSet, AFailedSetTakesAwayTheFoldersItCreated) {
  test::ScratchDir dir;
  fs::create_directories(dir.file("kept"));
  {
    OutputSet set;
    put(set.stage(dir.file("new/deeper/a.txt")), "a");
    put(set.stage(dir.file("kept/b.txt")), "b");
    EXPECT_TRUE(fs::is_directory(dir.file("new/deeper")));
  }  // no commit: a failed run
  EXPECT_FALSE(fs::exists(dir.file("new")));
  EXPECT_TRUE(fs::is_directory(dir.file("kept")));  // it was there before
  EXPECT_TRUE(fs::is_empty(dir.file("kept")));
}

TEST(OutputSet, AFolderIsSwappedInWhole) {
  test::ScratchDir dir;
  fs::create_directories(dir.file("frames"));
  for (int i = 0; i < 5; ++i) put(dir.file("frames/f" + std::to_string(i)), "old");
  OutputSet set;
  const std::string staged = set.stage(dir.file("frames/"), true);
  fs::create_directories(staged);
  put(staged + "/f0", "new");
  set.commit();
  EXPECT_EQ(get(dir.file("frames/f0")), "new");
  EXPECT_FALSE(fs::exists(dir.file("frames/f1")));
}

TEST(OutputSet, AnUnwritablePlaceIsFoundWhenStaged) {
  test::ScratchDir dir;
  put(dir.file("file"), "x");
  OutputSet set;
  expect_error_naming<IoError>([&] { set.stage(dir.file("file/out.pc2")); }, dir.file("file/out.pc2"));
  EXPECT_THROW(set.stage(dir.file("file"), true), InvalidInputError);  // a file where a folder goes
}

TEST(OutputSet, StaleTemporariesOfDeadProcessesAreRemoved) {
  test::ScratchDir dir;
  const std::string dead = std::to_string(dead_pid());
  put(dir.file("a.pc2.tmp." + dead), "partial");
  fs::create_directories(dir.file(".cager.tmp." + dead));
  put(dir.file(".cager.tmp." + dead + "/a.pc2"), "partial");
  put(dir.file("b.pc2.tmp.1"), "pid 1 is alive");
  put(dir.file("notes.tmp.txt"), "not a temporary");
  fs::create_directories(dir.file("user.tmp." + dead));  // a folder not named like ours
  EXPECT_TRUE(remove_stale_temporaries(dir.path().string()).empty());
  EXPECT_FALSE(fs::exists(dir.file("a.pc2.tmp." + dead)));
  EXPECT_FALSE(fs::exists(dir.file(".cager.tmp." + dead)));
  EXPECT_TRUE(fs::exists(dir.file("b.pc2.tmp.1")));
  EXPECT_TRUE(fs::exists(dir.file("notes.tmp.txt")));
  EXPECT_TRUE(fs::exists(dir.file("user.tmp." + dead)));
  EXPECT_EQ(temporary_owner("x.obj.tmp.123"), 123);
  EXPECT_EQ(temporary_owner("x.tmp.12a"), -1);
  EXPECT_EQ(temporary_owner(".tmp.5"), -1);
}

TEST(SequenceOutput, AnUnknownExtensionIsRefusedNotAFolder) {
  test::ScratchDir dir;
  Sequence seq{.X = Eigen::MatrixXd::Zero(3, 6)};
  const Eigen::MatrixXi F = (Eigen::MatrixXi(1, 3) << 0, 1, 2).finished();
  for (const char* ext : {".abc", ".fbx", ".usd", ".npy"}) {
    const std::string path = dir.file(std::string("anim") + ext);
    expect_error_naming<InvalidInputError>([&] { write_sequence(path, seq, F); }, path);
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_TRUE(check_sequence_output_path(dir.file("frames.v2/")));
  EXPECT_TRUE(check_sequence_output_path(dir.file("frames")));
  EXPECT_FALSE(check_sequence_output_path(dir.file("a.PC2")));
  fs::create_directories(dir.file("existing.d"));
  EXPECT_TRUE(check_sequence_output_path(dir.file("existing.d")));
  write_sequence(dir.file("frames.v2/"), seq, F);
  EXPECT_TRUE(fs::exists(dir.file("frames.v2/frame_0001.obj")));
}

}  // namespace
}  // namespace cager
