// Reading an encode folder: the manifest tells the run's own files from
// stale or changed ones, the shapes are checked against report.json, and a
// folder without a manifest is read with a warning.

#include <cager/errors.hpp>
#include <cager/io/encode_folder.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include "io_test_util.hpp"
#include "support/shapes.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace cager {
namespace {

/// Writes a Green encode folder of `frames` frames: cage.obj, cages.pc2,
/// unknowns.npy and a report.json with (or without) the manifest.
struct Folder {
  test::ScratchDir dir;
  Mesh cage = test::icosphere(1);
  Eigen::MatrixXd vertices, unknowns;

  explicit Folder(bool manifest, Index frames = 4) {
    vertices = test::animate_cage(cage.V, frames, "twist");
    unknowns = Eigen::MatrixXd::Random(cage.V.rows() + cage.F.rows(), 3 * frames);
    unknowns.topRows(cage.V.rows()) = vertices;
    write_obj(dir.file("cage.obj"), cage.V, cage.F);
    write_pc2(dir.file("cages.pc2"), vertices, 2.0, 30.0);
    write_npy(dir.file("unknowns.npy"), unknowns);
    std::string report = "{\"coords\": \"green\", \"hc_resolution\": 40, \"cage_vertices\": " +
                         std::to_string(cage.V.rows()) + ", \"unknowns\": " + std::to_string(unknowns.rows()) +
                         ", \"frames\": " + std::to_string(frames);
    if (manifest) {
      report += ", \"format\": \"cager-encode\", \"format_version\": 1, \"files\": {";
      const char* names[] = {"cage.obj", "cages.pc2", "unknowns.npy"};
      for (const char* name : names)
        report += std::string(name == names[0] ? "" : ", ") + "\"" + name + "\": {\"bytes\": " +
                  std::to_string(std::filesystem::file_size(dir.file(name))) + ", \"fnv1a64\": \"" +
                  file_fnv1a64(dir.file(name)) + "\"}";
      report += "}";
    }
    test::write_bytes(dir.file("report.json"), report + "}\n");
  }
  std::string path() const { return dir.path().string(); }
};

TEST(EncodeFolder, FnvHashOfKnownBytes) {
  test::ScratchDir dir;
  test::write_bytes(dir.file("a"), "a");
  EXPECT_EQ(file_fnv1a64(dir.file("a")), "af63dc4c8601ec8c");  // FNV-1a 64 of "a"
  test::write_bytes(dir.file("empty"), "");
  EXPECT_EQ(file_fnv1a64(dir.file("empty")), "cbf29ce484222325");  // the offset basis
}

TEST(EncodeFolder, ReadsEveryFileTheManifestLists) {
  const Folder f(true);
  ASSERT_TRUE(is_encode_folder(f.path()));
  int warnings = 0;
  const EncodeFolder e = read_encode_folder(f.path(), {.warning = [&](const std::string&) { ++warnings; }});
  EXPECT_EQ(warnings, 0);
  EXPECT_TRUE(e.manifest);
  EXPECT_EQ(e.coords, "green");
  EXPECT_EQ(e.coordinates.system, CoordinateSystem::green);
  EXPECT_EQ(e.coordinates.harmonic.resolution, 40);
  EXPECT_FALSE(e.user_weights);
  EXPECT_EQ(e.cage.F, f.cage.F);
  EXPECT_EQ(e.vertices.frames(), 4);
  EXPECT_EQ(e.vertices.start_frame, 2.0);
  ASSERT_TRUE(e.unknowns.has_value());
  EXPECT_EQ(*e.unknowns, f.unknowns);
  EXPECT_EQ(&e.cages(), &*e.unknowns);  // every unknown of each frame: the face vectors too
}

TEST(EncodeFolder, AChangedFileIsRefusedByName) {
  const Folder f(true);
  write_pc2(f.dir.file("cages.pc2"), 2.0 * f.vertices, 2.0, 30.0);  // same size, other bytes
  try {
    read_encode_folder(f.path());
    FAIL() << "a changed cages.pc2 was read";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(f.dir.file("cages.pc2") + ": not the file the run"), std::string::npos) << what;
  }
}

TEST(EncodeFolder, ShapesThatDisagreeWithTheReportAreRefused) {
  const Folder f(false);
  std::string report = test::read_bytes(f.dir.file("report.json"));
  const std::string four = "\"frames\": 4";
  report.replace(report.find(four), four.size(), "\"frames\": 5");
  test::write_bytes(f.dir.file("report.json"), report);
  try {
    read_encode_folder(f.path());
    FAIL() << "a report of 5 frames was read with files of 4";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("`frames` 5"), std::string::npos) << what;
  }
}

TEST(EncodeFolder, WithoutAManifestAWarningIsRaisedWhereItArises) {
  const Folder f(false);
  std::vector<std::string> warnings;
  const EncodeFolder e = read_encode_folder(f.path(), {.warning = [&](const std::string& w) { warnings.push_back(w); }});
  EXPECT_FALSE(e.manifest);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("has no file manifest"), std::string::npos) << warnings[0];
  // A warning that throws (--strict) stops the read.
  EXPECT_THROW(read_encode_folder(f.path(), {.warning = [](const std::string& w) { throw InvalidInputError(w); }}),
               InvalidInputError);
}

TEST(EncodeFolder, AMissingReportIsAnIoError) {
  test::ScratchDir dir;
  EXPECT_FALSE(is_encode_folder(dir.path().string()));
  EXPECT_THROW(read_encode_folder(dir.path().string()), IoError);
}

}  // namespace
}  // namespace cager
