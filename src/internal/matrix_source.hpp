#pragma once
// A FrameSource over a matrix of frames already in memory (not copied), for
// the whole-sequence entry points that run the streaming code.

#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>

#include <Eigen/Core>

#include <string>

namespace cager::internal {

class MatrixFrameSource final : public FrameSource {
 public:
  explicit MatrixFrameSource(const Eigen::Ref<const Eigen::MatrixXd>& X, double fps = 24.0,
                             double start_frame = 0.0)
      : X_(X), fps_(fps), start_frame_(start_frame) {}
  Index points() const override { return X_.rows(); }
  Index frames() const override { return X_.cols() / 3; }
  double fps() const override { return fps_; }
  double start_frame() const override { return start_frame_; }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    if (first < 0 || count < 0 || first + count > frames())
      throw InvalidInputError("frames [" + std::to_string(first) + ", " + std::to_string(first + count) +
                              ") are not inside the " + std::to_string(frames()) + " frames of the sequence");
    out = X_.middleCols(3 * first, 3 * count);
  }
  std::string name() const override { return "sequence"; }

 private:
  Eigen::Ref<const Eigen::MatrixXd> X_;
  double fps_, start_frame_;
};

}  // namespace cager::internal
