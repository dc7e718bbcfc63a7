#pragma once
// What the subcommands say about the quality of their inputs and results:
// cage enclosure and the encode's quality warnings, as report JSON, summary
// lines and warnings. The thresholds are the library's (QualityThresholds).

#include "cli_common.hpp"

#include <cager/measures/enclosure.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace cager::cli {

/// The "enclosure" object of a report.
nlohmann::json enclosure_json(const EnclosureResult& e);

/// One summary line: "  enclosure: ...\n".
std::string enclosure_summary(const EnclosureResult& e);

/// The points of `points_file` against the cage of `cage_file`: an error when
/// the cage encloses none of them (nothing sensible can come out), a warning
/// when it leaves some outside (their coordinates are extrapolated).
void check_enclosure(Warnings& warnings, const EnclosureResult& e, const std::string& cage_file,
                     const std::string& points_file);

/// Raises the encode's quality warnings (library thresholds), naming the files
/// they are about. `out` is the output folder (for unknowns.npy).
void warn_encode_quality(Warnings& warnings, const EncodeResult& result, const std::string& cage_file,
                         const std::string& mesh_file, const std::string& out);

/// Report fields of the encode's quality: "enclosure", "green_vertex_only"
/// (Green only) and "quality_thresholds".
void add_encode_quality(nlohmann::json& report, const EncodeResult& result);

/// Summary lines of the same.
std::string encode_quality_summary(const EncodeResult& result);

/// Whether the worst point error lies in a contact (measures/contacts.hpp):
/// of the points near it at the reference (V, F), with air between, the one
/// the worst frame `frame` (#P by 3) pulls farthest from it, as report.json's
/// `linf_worst.contact` {point, rest, apart} (fractions of the diagonal).
/// Null when it is in none, or nothing was measured.
nlohmann::json worst_contact_json(const Mesh& reference, const SequenceMeasures& measures, MatrixCRef frame);

}  // namespace cager::cli
