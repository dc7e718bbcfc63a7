#pragma once
/// \file
/// Frames read and written a chunk at a time, so that a pipeline holds
/// O(points x chunk) of a sequence, never the whole of it.
///
/// A `FrameSource` hands out any range of frames of one animation (PC2 and MDD
/// by byte ranges, OBJ sequences file by file, glTF frame by frame, or a
/// `Sequence` already in memory); a `FrameSink` takes the frames of an output
/// in order and puts the file in place only when `commit` is called (written to
/// a temporary name and renamed, as every writer of cager does). Streaming
/// stages read from the first and write to the second; the whole-sequence
/// functions (`read_sequence`, `write_sequence`) stay for callers that want a
/// matrix.

#include <cager/io/sequence_io.hpp>
#include <cager/mesh.hpp>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace cager {

/// The frames of one animation, any range of them at a time.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual Index points() const = 0;
  virtual Index frames() const = 0;
  /// Frames per second and first frame number, as `Sequence` has them.
  virtual double fps() const = 0;
  virtual double start_frame() const = 0;
  /// Frames [first, first + count) into `out`, resized to points() by
  /// 3 count (frame-major columns, as `Sequence::X`). The values are exactly
  /// those `read_sequence` gives for those frames. InvalidInputError when the
  /// range is not inside [0, frames()); FormatError naming the file, the frame
  /// and the point for a NaN or infinite value.
  virtual void read(Index first, Index count, Eigen::MatrixXd& out) = 0;
  /// True when read() itself has checked every value it hands out (a NaN or
  /// an infinity is its FormatError), so that a consumer need not scan the
  /// frames again: PC2, MDD and OBJ frames check while they decode, and a
  /// scan of 24 GB of doubles costs a long capture's encode about a third of
  /// its frame pass. False by default: the encode then checks every chunk.
  virtual bool values_checked() const { return false; }
  /// Rows `rows` (points, each in [0, points())) of frames [first, first +
  /// count) into `out`, rows.size() by 3 count: read()'s values at those rows,
  /// bit for bit, and the same errors. For a consumer that needs a few points
  /// of every frame (MaxVol's handles, when nothing measures the others). The
  /// default reads the frames whole (checking them unless values_checked())
  /// and keeps the rows; PC2 and MDD decode only those rows, while checking
  /// every value of the frames.
  virtual void read_rows(Index first, Index count, IndexVectorCRef rows, Eigen::MatrixXd& out);
  /// The path or a description, for messages.
  virtual std::string name() const = 0;
};

/// Opens `path` as `read_sequence` would read it (same extensions, same
/// checks of the header or of the first frame), reading no frame yet.
std::unique_ptr<FrameSource> open_frame_source(const std::string& path,
                                               const SequenceReadOptions& options = {});

/// A source over a sequence in memory (not copied: it must outlive the source).
std::unique_ptr<FrameSource> sequence_frame_source(const Sequence& sequence,
                                                   std::string name = "sequence");

/// Everything a sink must know before the first frame.
struct FrameSinkInfo {
  Index points = 0;
  Index frames = 0;  ///< exactly this many frames must be written before commit
  double fps = 24.0;
  double start_frame = 0.0;
};

/// The frames of one output, in order.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// The next frames (points by 3k, k >= 0), after those already written.
  /// InvalidInputError for a wrong row count or more frames than announced.
  virtual void write(MatrixCRef frames) = 0;
  /// Puts the file in place; InvalidInputError when fewer frames than
  /// announced were written. A sink destroyed without commit removes its
  /// temporary file and leaves nothing at the path.
  virtual void commit() = 0;
};

/// A sink writing what `write_sequence(path, ...)` writes for the same frames:
/// byte-identical files, whatever the sizes of the chunks. `F` is used by the
/// containers that hold faces (glTF, OBJ frames) and copied. PC2 and MDD are
/// written as the frames come, to `<path>.tmp.<pid>` renamed at commit (the
/// values checked per chunk as write_pc2 and write_mdd check them); OBJ frames
/// are written to a staging folder `<path>.staging.<pid>` beside the target
/// and moved in place at commit. glTF and GLB are not streamed: the frames are
/// gathered (n by 3 frames doubles) and `write_gltf` writes them at commit, as
/// the container's morph targets and weights (T by T) are one buffer anyway.
/// The format comes from the path as in `write_sequence`
/// (`check_sequence_output_path`); InvalidInputError for an unknown extension,
/// a non-positive fps or counts a point cache cannot hold, before any file is
/// created.
std::unique_ptr<FrameSink> open_frame_sink(const std::string& path, const FrameSinkInfo& info,
                                           IndexMatrixCRef F);

/// The same, except that an MDD output stores `frame_times` (seconds, one per
/// frame, InvalidInputError otherwise; fps then unused), as
/// `write_mdd_with_times` does; empty, or another container: as above.
std::unique_ptr<FrameSink> open_frame_sink(const std::string& path, const FrameSinkInfo& info,
                                           IndexMatrixCRef F, const std::vector<double>& frame_times);

/// Default chunk of the streaming stages: frames per read.
inline constexpr Index kDefaultChunkFrames = 64;

}  // namespace cager
