#pragma once
// The encode report: JSON for tools, a short summary for people.

#include <cager/pipeline.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace cager::cli {

/// What was asked, recorded beside the results.
struct EncodeSettings {
  std::string mesh, frames, cage, coords = "mvc";
  std::string term = "laplacian";
  Index cage_vertices = 0, cage_faces = 0;
  double read_ms = 0, write_ms = 0;
};

nlohmann::json encode_report(const EncodeResult& result, const EncodeOptions& options,
                             const EncodeSettings& settings);

/// A few lines: sizes, accuracy, stability, time.
std::string encode_summary(const nlohmann::json& report);

/// A report number as a table cell ("-" when absent or not finite).
std::string format_cell(const nlohmann::json& v, const char* format = "{:.3g}");

/// Header and one row of the per-run table that `cager bench` and `cager compare` share.
std::string encode_table_header();
std::string encode_table_row(const std::string& name, const std::string& config,
                             const nlohmann::json& report);

/// Vector as a JSON array.
nlohmann::json to_json(const Eigen::VectorXd& v);
/// x, or null when it is not finite (JSON has no infinity).
nlohmann::json finite(double x);

}  // namespace cager::cli
