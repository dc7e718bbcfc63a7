#pragma once
/// \file
/// The folder `cager encode` writes, read back and checked: report.json (the
/// encode's parameters and the manifest of the files the run wrote),
/// cage.obj, cages.pc2 and, when the run wrote it, unknowns.npy.
///
/// The manifest (report.json `format`, `format_version`, `files`: name to
/// {bytes, fnv1a64}) tells a stale or foreign file from the run's own: every
/// listed file must be there with its size and FNV-1a hash, and none of
/// cage.obj, cages.pc2, unknowns.npy may be present unlisted. A report
/// without a manifest (an older cager) is read with a warning and checked by
/// its shapes only.

#include <cager/coordinates/coordinates.hpp>
#include <cager/inversion/corrections.hpp>
#include <cager/mesh.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cager {

/// Version of the manifest `encode` writes into report.json (`format_version`).
inline constexpr int kEncodeFolderVersion = 1;

/// FNV-1a 64-bit hash of a file's bytes, 16 lowercase hex digits (IoError naming it).
std::string file_fnv1a64(const std::string& path);

/// An encode output folder, read and checked.
struct EncodeFolder {
  std::string dir;
  Mesh cage;                       ///< cage.obj (#V by 3, #T by 3), closed and outward oriented
  std::string coords;              ///< report.json `coords`: mvc, green, harmonic or the W.npy path
  CoordinatesOptions coordinates;  ///< system and harmonic resolution (mvc for user weights)
  bool user_weights = false;       ///< encoded with --coords W.npy
  Sequence vertices;               ///< cages.pc2: #V by 3T, with its fps and start frame
  /// unknowns.npy (m by 3T; Green: the vertices then the fitted face vectors),
  /// when the run that wrote report.json wrote it.
  std::optional<Eigen::MatrixXd> unknowns;
  /// corrections.json, when the run wrote it (encode --correct-linf): the
  /// decoders' coordinates are W + S (empty otherwise).
  CoordinateCorrections corrections;
  bool manifest = false;  ///< report.json has the file manifest (format_version >= 1)
  /// report.json `frame_times`: the input MDD's frame times when uneven (else empty).
  std::vector<double> frame_times;
  /// Every unknown of each frame: unknowns.npy when present, else the vertices.
  const Eigen::MatrixXd& cages() const { return unknowns ? *unknowns : vertices.X; }
};

struct EncodeFolderOptions {
  /// Called with each warning (a report without a manifest), at the point of
  /// the read where it arises; it may throw to make the warning an error.
  /// Empty: warnings are dropped.
  std::function<void(const std::string&)> warning;
};

/// Writes coordinate corrections as JSON (what encode puts in corrections.json):
/// {"format": "cager-corrections", "version": 1, "points": #P, "unknowns": m,
///  "rows": [[point, [columns...], [values...]], ...]}, the values float32
/// printed so that they read back to the same float. Atomic (temporary name, then renamed).
void write_corrections_json(const std::string& path, const CoordinateCorrections& corrections, Index points,
                            Index unknowns);

/// Reads what write_corrections_json writes, checked against `points` and
/// `unknowns` (FormatError naming the file and what is wrong).
CoordinateCorrections read_corrections_json(const std::string& path, Index points, Index unknowns);

/// True when `dir` is a folder holding a report.json (an encode output folder).
bool is_encode_folder(const std::string& dir);

/// Reads the folder `cager encode` wrote in `dir`, checking every file
/// against the manifest in report.json: a listed file missing or differing
/// in size or hash, or one of cage.obj, cages.pc2, unknowns.npy present but
/// not written by the run that wrote report.json (a stale file of an earlier
/// run), is an error naming the file and the field; so are shapes that
/// disagree with report.json (`cage_vertices`, `unknowns`, `frames`) and a
/// malformed field. Throws IoError (unreadable or missing files),
/// FormatError (report.json malformed: names the file and the field) and
/// InvalidInputError (files that disagree with the report); the readers'
/// own errors (OBJ, PC2, NPY, an invalid cage) pass through.
EncodeFolder read_encode_folder(const std::string& dir, const EncodeFolderOptions& options = {});

}  // namespace cager
