#include "stream_decode.hpp"

#include <cager/io/frame_stream.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <limits>
#include <memory>

namespace cager::cli {

namespace {

bool is_mdd(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".mdd";
}

}  // namespace

StreamDecodeResult decode_to_file(const std::string& path, const FrameDecoder& decoder, MatrixCRef unknowns,
                                  double fps, double start_frame, IndexMatrixCRef F,
                                  const std::vector<double>& frame_times, Index chunk) {
  StreamDecodeResult r;
  r.frames = unknowns.cols() / 3;
  r.points = decoder.points();
  // the checks of decode_frames (shapes, finite values) before any file is opened
  const bool float64 = decodes_in_float64(decoder, unknowns);
  const FrameSinkInfo info{.points = r.points, .frames = r.frames, .fps = fps, .start_frame = start_frame};
  // as write_sequence_timed: the times only when there is one per frame
  const bool timed = is_mdd(path) && static_cast<Index>(frame_times.size()) == r.frames;
  const std::unique_ptr<FrameSink> sink = open_frame_sink(path, info, F, timed ? frame_times : std::vector<double>{});
  if (chunk <= 0) chunk = std::max<Index>(r.frames, 1);
  for (Index first = 0; first < r.frames; first += chunk) {
    const Index count = std::min(chunk, r.frames - first);
    const auto start = std::chrono::steady_clock::now();
    const Eigen::MatrixXd points = decode_frames(decoder, unknowns.middleCols(3 * first, 3 * count), float64);
    r.decode_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    sink->write(points);
  }
  sink->commit();
  return r;
}

void add_chunk_frames_option(CLI::App& cmd, Index& chunk) {
  cmd.add_option("--chunk-frames", chunk,
                 "Frames decoded and written at a time (0: all at once); the output does not depend on it")
      ->check(CLI::Range(Index{0}, Index{std::numeric_limits<int>::max()}))
      ->capture_default_str();
}

}  // namespace cager::cli
