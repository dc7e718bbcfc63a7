#pragma once
// Shared by the fuzz entry points: the parsers read files, so each input is
// written to a temporary file first. One file per process, overwritten by
// every input (libFuzzer runs inputs one at a time in a process).

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace cager::fuzz {

/// The bytes of one input as a temporary file with extension `ext`; removed
/// on destruction.
class TempInput {
 public:
  TempInput(const std::uint8_t* data, std::size_t size, const std::string& ext)
      : path_((std::filesystem::temp_directory_path() /
               ("cager_fuzz_" + std::to_string(::getpid()) + ext))
                  .string()) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", path_.c_str());
      std::abort();
    }
  }
  TempInput(const TempInput&) = delete;
  TempInput& operator=(const TempInput&) = delete;
  ~TempInput() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// A broken invariant on an accepted input is a bug: abort so the fuzzer
/// (or the driver) reports it with the input.
inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant broken: %s\n", what);
    std::abort();
  }
}

// One function per parser, called by LLVMFuzzerTestOneInput in its file and
// by the standalone driver. Each returns whether the input was accepted; a
// cager::Error is a rejection, anything else (another exception, a crash, a
// broken invariant) is a bug.
bool fuzz_obj(const std::uint8_t* data, std::size_t size);
bool fuzz_pc2(const std::uint8_t* data, std::size_t size);
bool fuzz_npy(const std::uint8_t* data, std::size_t size);
bool fuzz_mdd(const std::uint8_t* data, std::size_t size);
bool fuzz_cager(const std::uint8_t* data, std::size_t size);
bool fuzz_gltf(const std::uint8_t* data, std::size_t size);

}  // namespace cager::fuzz
