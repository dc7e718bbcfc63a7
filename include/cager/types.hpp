#pragma once
/// \file
/// Basic shapes and callbacks shared by every stage of the pipeline.
///
/// Conventions (libigl style): one row per element. Point sets are `#P by 3`,
/// triangle lists `#F by 3` (0-based), cage unknowns `m by 3`. A sequence of
/// `T` frames of `n` points is stored as one `n by 3T` matrix whose columns
/// `[3t, 3t+3)` are frame `t`: every per-frame linear map then applies to all
/// frames in one matrix product.

#include <Eigen/Core>

#include <functional>
#include <string_view>

namespace cager {

using Eigen::Index;

/// Read-only view of a dense double matrix.
using MatrixCRef = Eigen::Ref<const Eigen::MatrixXd>;
/// Read-only view of a dense index matrix (faces, row selections).
using IndexMatrixCRef = Eigen::Ref<const Eigen::MatrixXi>;
/// Read-only view of an index vector.
using IndexVectorCRef = Eigen::Ref<const Eigen::VectorXi>;

/// Progress report: `stage` names the work, `fraction` is in [0, 1].
/// Return `false` to ask the library to cancel (it then throws `Cancelled`).
using ProgressCallback = std::function<bool(std::string_view stage, double fraction)>;

}  // namespace cager
