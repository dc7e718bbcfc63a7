#pragma once
// A FrameSource over a matrix of frames already in memory (not copied): the
// whole-sequence entry points that run the streaming code, and
// sequence_frame_source. check_frame_range: every source's range check.

#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>

#include <Eigen/Core>

#include <string>
#include <utility>

namespace cager::internal {

/// InvalidInputError unless [first, first + count) lies in [0, frames).
inline void check_frame_range(const std::string& name, Index first, Index count, Index frames) {
  if (first < 0 || count < 0 || first > frames - count)
    throw InvalidInputError(name + ": frames [" + std::to_string(first) + ", " +
                            std::to_string(first + count) + ") requested, the source has " +
                            std::to_string(frames));
}

/// InvalidInputError unless every row lies in [0, points).
inline void check_rows(const std::string& name, const Eigen::Ref<const Eigen::VectorXi>& rows, Index points) {
  if (rows.size() > 0 && (rows.minCoeff() < 0 || rows.maxCoeff() >= points))
    throw InvalidInputError(name + ": rows [" + std::to_string(rows.minCoeff()) + ", " +
                            std::to_string(rows.maxCoeff()) + "] requested, the source has " +
                            std::to_string(points) + " points");
}

class MatrixFrameSource final : public FrameSource {
 public:
  /// `checked`: the caller has checked that every value of X is finite.
  explicit MatrixFrameSource(const Eigen::Ref<const Eigen::MatrixXd>& X, double fps = 24.0,
                             double start_frame = 0.0, std::string name = "sequence", bool checked = false)
      : X_(X), fps_(fps), start_frame_(start_frame), name_(std::move(name)), checked_(checked) {}
  bool values_checked() const override { return checked_; }
  Index points() const override { return X_.rows(); }
  Index frames() const override { return X_.cols() / 3; }
  double fps() const override { return fps_; }
  double start_frame() const override { return start_frame_; }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    check_frame_range(name_, first, count, frames());
    out = X_.middleCols(3 * first, 3 * count);
  }
  std::string name() const override { return name_; }

 private:
  Eigen::Ref<const Eigen::MatrixXd> X_;
  double fps_, start_frame_;
  std::string name_;
  bool checked_;
};

}  // namespace cager::internal
