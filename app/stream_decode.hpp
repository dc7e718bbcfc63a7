#pragma once
// Decoding a cage animation to a sequence file a chunk of frames at a time:
// `decode`, `unpack` and `transfer` hold the decoder (n by m), the cage frames
// (m by 3T) and one chunk of output points (n by 3 chunk), never the n by 3T
// sequence.

#include <cager/codec/decoder.hpp>
#include <cager/mesh.hpp>

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace cager::cli {

struct StreamDecodeResult {
  Index frames = 0;
  Index points = 0;
  double decode_ms = 0;  ///< the products alone (the writes excluded)
};

/// Decodes `unknowns` (m by 3T, as frame_unknowns gives them) with `decoder`,
/// `chunk` frames at a time (0: all at once), into `path` with faces F and the
/// given timing (an MDD output with `frame_times`, one per frame, stores
/// those), committed at the end. The file is byte-identical to
/// write_sequence_timed of decode_frames(decoder, unknowns) for any chunk: the
/// precision (float32 or float64) is chosen once over all the frames.
StreamDecodeResult decode_to_file(const std::string& path, const FrameDecoder& decoder, MatrixCRef unknowns,
                                  double fps, double start_frame, IndexMatrixCRef F,
                                  const std::vector<double>& frame_times, Index chunk);

/// Adds `--chunk-frames N` to a subcommand (default kDefaultChunkFrames).
void add_chunk_frames_option(CLI::App& cmd, Index& chunk);

}  // namespace cager::cli
