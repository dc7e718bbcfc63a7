// The Python module `cager_cagegen`: the automatic cage builder
// (include/cager/cagegen/cagegen.hpp). A module of its own because the
// builder uses GPL parts of CGAL: `cager_cagegen` is GPL-3.0-or-later, the
// module `cager` is not (python/LICENSE.md). Its errors are `cager`'s
// exception classes, and caging by example takes `cager`'s EncodeOptions, so
// `import cager` comes first.

#include <cager/cagegen/cage_by_example.hpp>
#include <cager/cagegen/cagegen.hpp>
#include <cager/errors.hpp>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace {

using namespace cager;
using Release = py::call_guard<py::gil_scoped_release>;

/// Raises the class of the same name in the module `cager` (FormatError,
/// InvalidInputError, ...), so that both modules raise one set of classes.
void register_exceptions() {
  // Never given back: a static py::object would be released after the
  // interpreter is gone.
  static py::handle cager_module = py::module_::import("cager").release();
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise = [](const char* name, const std::exception& e) {
      PyErr_SetString(cager_module.attr(name).ptr(), e.what());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FormatError& e) {
      raise("FormatError", e);
    } catch (const InvalidInputError& e) {
      raise("InvalidInputError", e);
    } catch (const IoError& e) {
      raise("IoError", e);
    } catch (const SolverError& e) {
      raise("SolverError", e);
    } catch (const Cancelled& e) {
      raise("Cancelled", e);
    } catch (const Error& e) {
      raise("Error", e);
    }
  });
}

}  // namespace

PYBIND11_MODULE(cager_cagegen, m) {
  m.doc() = "The automatic cage builder of cager (GPL-3.0-or-later: it uses GPL parts of CGAL).";
  register_exceptions();
  py::class_<CageGenOptions>(m, "CageGenOptions")
      .def(py::init<>())
      .def_readwrite("target_vertices", &CageGenOptions::target_vertices)
      .def_readwrite("offset", &CageGenOptions::offset, "offset of the wrap, fraction of the diagonal")
      .def_readwrite("resolution", &CageGenOptions::resolution)
      .def_readwrite("separate_parts", &CageGenOptions::separate_parts)
      .def_readwrite("uniformity", &CageGenOptions::uniformity)
      .def_readwrite("relax_passes", &CageGenOptions::relax_passes)
      .def_readwrite("max_attempts", &CageGenOptions::max_attempts)
      .def_readwrite("offset_growth", &CageGenOptions::offset_growth);
  py::class_<CageGenTimings>(m, "CageGenTimings")
      .def_readonly("wrap", &CageGenTimings::wrap)
      .def_readonly("simplify", &CageGenTimings::simplify)
      .def_readonly("check", &CageGenTimings::check)
      .def_readonly("total", &CageGenTimings::total);
  py::class_<CageMeasures>(m, "CageMeasures")
      .def_readonly("vertices", &CageMeasures::vertices)
      .def_readonly("faces", &CageMeasures::faces)
      .def_readonly("components", &CageMeasures::components)
      .def_readonly("genus", &CageMeasures::genus)
      .def_readonly("volume", &CageMeasures::volume)
      .def_readonly("shape_volume", &CageMeasures::shape_volume)
      .def_readonly("volume_ratio", &CageMeasures::volume_ratio)
      .def_readonly("points_outside", &CageMeasures::points_outside)
      .def_readonly("min_winding_number", &CageMeasures::min_winding_number)
      .def_readonly("max_vertex_distance", &CageMeasures::max_vertex_distance)
      .def_readonly("far_volume_fraction", &CageMeasures::far_volume_fraction);
  py::class_<CageGenResult>(m, "CageGenResult")
      .def_readonly("C", &CageGenResult::C, "#V by 3 cage vertices")
      .def_readonly("CF", &CageGenResult::CF, "#T by 3 outward-oriented triangles")
      .def_readonly("measures", &CageGenResult::measures)
      .def_readonly("component_genus", &CageGenResult::component_genus)
      .def_readonly("offset", &CageGenResult::offset)
      .def_readonly("alpha", &CageGenResult::alpha)
      .def_readonly("attempts", &CageGenResult::attempts)
      .def_readonly("enclosed_points", &CageGenResult::enclosed_points)
      .def_readonly("timings", &CageGenResult::timings);
  py::class_<CageValidity>(m, "CageValidity")
      .def_readonly("closed", &CageValidity::closed)
      .def_readonly("manifold", &CageValidity::manifold)
      .def_readonly("oriented", &CageValidity::oriented)
      .def_readonly("self_intersection_free", &CageValidity::self_intersection_free)
      .def_readonly("points_outside", &CageValidity::points_outside)
      .def_readonly("problem", &CageValidity::problem)
      .def("ok", &CageValidity::ok);
  m.def("build_cage", &build_cage, py::arg("V"), py::arg("F"), py::arg("options") = CageGenOptions{}, Release(),
        "A closed, outward cage around the mesh (V, F) of about options.target_vertices vertices.");
  // The Sequence class is the module cager's; here the frames come as an array.
  m.def(
      "build_cage_for_sequence",
      [](MatrixCRef X, IndexMatrixCRef F, Index reference_frame, const CageGenOptions& options) {
        return build_cage_for_sequence(Sequence{.X = X}, F, reference_frame, options);
      },
      py::arg("X"), py::arg("F"), py::arg("reference_frame") = 0, py::arg("options") = CageGenOptions{}, Release(),
      "A cage of the reference frame of X (#P by 3T) that encloses every frame.");
  py::class_<CageByExampleOptions>(m, "CageByExampleOptions",
                                   "Caging by example: error-driven refinement of the automatic cage "
                                   "(include/cager/cagegen/cage_by_example.hpp)")
      .def(py::init<>())
      .def_readwrite("cage", &CageByExampleOptions::cage, "the builder's options (target_vertices: every cage's)")
      .def_readwrite("encode", &CageByExampleOptions::encode,
                     "cager.EncodeOptions of the encode that measures each cage (default: lsq, no regularization); "
                     "its reference_frame is the frame whose points V are")
      .def_readwrite("iterations", &CageByExampleOptions::iterations, "refinement rounds after the plain cage")
      .def_readwrite("gain", &CageByExampleOptions::gain, "importance added per round where the error is largest")
      .def_readwrite("power", &CageByExampleOptions::power, "exponent of the normalised error in the importance")
      .def_readwrite("spread", &CageByExampleOptions::spread,
                     "fraction of the diagonal beyond a wrap vertex's nearest point within which points give it "
                     "their error")
      .def_readwrite("check_validity", &CageByExampleOptions::check_validity,
                     "check every frame's cage of each tried encode; never choose one whose fit breaks more frames "
                     "than the plain cage's");
  py::class_<CageByExampleTrial>(m, "CageByExampleTrial", "One cage tried (errors in fractions of the diagonal).")
      .def_readonly("vertices", &CageByExampleTrial::vertices)
      .def_readonly("l2_mean", &CageByExampleTrial::l2_mean)
      .def_readonly("linf_max", &CageByExampleTrial::linf_max)
      .def_readonly("frames_invalid", &CageByExampleTrial::frames_invalid, "-1 when not checked")
      .def_readonly("frames_broken", &CageByExampleTrial::frames_broken, "frames that fold or intersect themselves")
      .def_readonly("outside_max", &CageByExampleTrial::outside_max)
      .def_readonly("self_intersections_max", &CageByExampleTrial::self_intersections_max)
      .def_readonly("built", &CageByExampleTrial::built, "False when the rebuild failed the builder's checks")
      .def_readonly("problem", &CageByExampleTrial::problem)
      .def_readonly("build_ms", &CageByExampleTrial::build_ms)
      .def_readonly("encode_ms", &CageByExampleTrial::encode_ms)
      .def_readonly("validity_ms", &CageByExampleTrial::validity_ms);
  py::class_<CageByExampleResult>(m, "CageByExampleResult")
      .def_readonly("cage", &CageByExampleResult::cage, "the chosen cage (CageGenResult)")
      .def_readonly("trace", &CageByExampleResult::trace, "every cage tried; trace[0] is the plain automatic cage")
      .def_readonly("chosen", &CageByExampleResult::chosen, "index of the chosen cage in trace")
      .def_readonly("total_ms", &CageByExampleResult::total_ms);
  m.def(
      "cage_by_example",
      [](MatrixCRef V, IndexMatrixCRef F, MatrixCRef X, const CageByExampleOptions& options) {
        return cage_by_example(V, F, Sequence{.X = X}, options);
      },
      py::arg("V"), py::arg("F"), py::arg("X"), py::arg("options") = CageByExampleOptions{}, Release(),
      "The cage of the shape (V, F) that encodes the frames X (#P by 3T; frame options.encode.reference_frame "
      "at V) best, at options.cage.target_vertices vertices.");
  m.def("check_generated_cage", &check_generated_cage, py::arg("C"), py::arg("CF"), py::arg("P"), Release());
  m.def("self_intersects", &self_intersects, py::arg("V"), py::arg("F"), Release());
}
