#pragma once
// Helpers for the I/O tests: a scratch directory per test, raw byte access,
// and an assertion that a call throws a given error class whose message
// names the file (and, for text formats, the line).

#include <cager/errors.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

namespace cager::test {

/// A fresh directory, removed with its content at the end of the test.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("cager_io_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  /// Path of `name` inside the directory.
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `fn`, expects a FormatError for `file` at `line` (0: any line, as for
/// binary formats) whose message contains the file name and `fragment`.
template <typename Fn>
void expect_format_error(Fn&& fn, const std::string& file, std::size_t line,
                         const std::string& fragment = {}) {
  try {
    fn();
    ADD_FAILURE() << "no FormatError for " << file;
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(what.find(file), std::string::npos) << what;
    if (line > 0) {
      EXPECT_EQ(e.line(), line) << what;
      EXPECT_NE(what.find(file + ":" + std::to_string(line) + ":"), std::string::npos) << what;
    }
    if (!fragment.empty()) {
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
}

/// Runs `fn`, expects an IoError whose message contains `file`.
template <typename Fn>
void expect_io_error(Fn&& fn, const std::string& file) {
  try {
    fn();
    ADD_FAILURE() << "no IoError for " << file;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
}

}  // namespace cager::test
