// The Python module `cager`: the library's public API over numpy arrays.
//
// Matrices come in as Eigen::Ref views: a float64 Fortran-ordered (column-
// major) array is used in place, anything else is converted once. Results
// are moved into numpy arrays that own them (no copy). Long calls release
// the GIL. The library's exceptions become the Python classes registered
// below, with the same messages.

#include <cager/codec/cager_file.hpp>
#include <cager/codec/decoder.hpp>
#include <cager/coordinates/coordinates.hpp>
#include <cager/demo.hpp>
#include <cager/errors.hpp>
#include <cager/io/encode_folder.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/mdd.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/obj_sequence.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/measures/contacts.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/fast_winding.hpp>
#include <cager/measures/validity.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>
#include <cager/selection/maxvol.hpp>
#include <cager/selection/rect_maxvol.hpp>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <string_view>
#include <utility>

namespace py = pybind11;

namespace {

using namespace cager;
using Release = py::call_guard<py::gil_scoped_release>;

/// A Python exception class with two bases (cager.Error and a builtin).
/// The class is also held by a reference that is never given back, so that
/// the translator can raise it until the process ends (a static py::object
/// would be released after the interpreter is gone).
py::handle new_exception(py::module_& m, const char* name, py::handle base, py::handle builtin,
                         const char* doc) {
  const std::string qualified = std::string("cager.") + name;
  py::object bases = builtin ? py::object(py::make_tuple(base, builtin)) : py::reinterpret_borrow<py::object>(base);
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (!type) throw py::error_already_set();
  m.attr(name) = py::handle(type);
  return type;
}

void register_exceptions(py::module_& m) {
  static py::handle error, invalid_input, io_error, format_error, solver_error, cancelled;
  error = new_exception(m, "Error", PyExc_Exception, py::handle(),
                        "Base class of every error the cager library raises (cager::Error).");
  invalid_input = new_exception(m, "InvalidInputError", error, PyExc_ValueError,
                                "Inputs that cannot be encoded: shapes, values, options (cager::InvalidInputError).");
  io_error = new_exception(m, "IoError", error, PyExc_OSError,
                           "A file that cannot be opened, read or written (cager::IoError).");
  format_error = new_exception(m, "FormatError", error, PyExc_ValueError,
                               "A malformed file; the message starts with file[:line] (cager::FormatError).");
  solver_error = new_exception(m, "SolverError", error, PyExc_ArithmeticError,
                               "A fit the numerics cannot make, e.g. rank-deficient (cager::SolverError).");
  cancelled = new_exception(m, "Cancelled", error, py::handle(), "A progress callback stopped the work (cager::Cancelled).");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FormatError& e) {
      PyErr_SetString(format_error.ptr(), e.what());
    } catch (const InvalidInputError& e) {
      PyErr_SetString(invalid_input.ptr(), e.what());
    } catch (const IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    } catch (const SolverError& e) {
      PyErr_SetString(solver_error.ptr(), e.what());
    } catch (const Cancelled& e) {
      PyErr_SetString(cancelled.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
}

/// A Python callable as a ProgressCallback: callable(stage: str, fraction:
/// float) -> bool (False, or an exception, cancels: the library raises
/// Cancelled; the exception is reported as unraisable). The library may copy,
/// call and drop the callback in any thread while the GIL is released, so the
/// callable is held through a pointer whose deleter takes the GIL.
ProgressCallback python_progress(py::object callable) {
  if (callable.is_none()) return {};
  std::shared_ptr<py::object> f(new py::object(std::move(callable)), [](py::object* o) {
    py::gil_scoped_acquire gil;
    delete o;
  });
  return [f](std::string_view stage, double fraction) {
    py::gil_scoped_acquire gil;
    try {
      const py::object r = (*f)(std::string(stage), fraction);
      return r.is_none() || r.cast<bool>();
    } catch (py::error_already_set& e) {
      e.discard_as_unraisable("cager progress callback");
      return false;
    } catch (const py::cast_error&) {
      return false;
    }
  };
}

/// A Sequence from a #P by 3T array (fps and start frame as given).
Sequence as_sequence(MatrixCRef X, double fps, double start_frame) {
  return Sequence{.X = X, .fps = fps, .start_frame = start_frame};
}

void bind_enums(py::module_& m) {
  py::enum_<CoordinateSystem>(m, "CoordinateSystem", "Generalized barycentric coordinates of the cage.")
      .value("mvc", CoordinateSystem::mvc, "mean value coordinates, m = #V")
      .value("green", CoordinateSystem::green, "Green coordinates, m = #V + #T")
      .value("harmonic", CoordinateSystem::harmonic, "harmonic coordinates on a grid, m = #V");
  py::enum_<Solver>(m, "Solver", "How the cages are fitted.")
      .value("maxvol", Solver::maxvol)
      .value("rect_maxvol", Solver::rect_maxvol)
      .value("lsq", Solver::lsq)
      .value("lawson", Solver::lawson);
  py::enum_<Regularization>(m, "Regularization", "Regularization of the inversion.")
      .value("none", Regularization::none)
      .value("spectral", Regularization::spectral)
      .value("global_", Regularization::global);
  py::enum_<TermKind>(m, "TermKind", "The regularization term D C = d.")
      .value("laplacian", TermKind::laplacian)
      .value("cotan", TermKind::cotan)
      .value("differential", TermKind::differential)
      .value("reference", TermKind::reference)
      .value("previous", TermKind::previous)
      .value("rotated", TermKind::rotated)
      .value("rigid", TermKind::rigid);
  py::enum_<FrameNorm>(m, "FrameNorm", "Lawson: which frame error the weights follow.")
      .value("worst", FrameNorm::worst)
      .value("rms", FrameNorm::rms);
  // The library's own name parsers, so that Python accepts the CLI's spellings.
  m.def("parse_coordinate_system", [](const std::string& s) { return parse_coordinate_system(s); }, py::arg("name"),
        "The value of a `cager encode` option spelling; InvalidInputError when unknown.");
  m.def("parse_solver", [](const std::string& s) { return parse_solver(s); }, py::arg("name"),
        "The value of a `cager encode` option spelling; InvalidInputError when unknown.");
  m.def("parse_regularization", [](const std::string& s) { return parse_regularization(s); }, py::arg("name"),
        "The value of a `cager encode` option spelling; InvalidInputError when unknown.");
  m.def("parse_term_kind", [](const std::string& s) { return parse_term_kind(s); }, py::arg("name"),
        "The value of a `cager encode` option spelling; InvalidInputError when unknown.");
  m.def("parse_frame_norm", [](const std::string& s) { return parse_frame_norm(s); }, py::arg("name"),
        "The value of a `cager encode` option spelling; InvalidInputError when unknown.");
}

void bind_options(py::module_& m) {
  py::class_<MvcOptions>(m, "MvcOptions").def(py::init<>());
  py::class_<GreenOptions>(m, "GreenOptions").def(py::init<>());
  py::class_<HarmonicOptions>(m, "HarmonicOptions")
      .def(py::init<>())
      .def_readwrite("resolution", &HarmonicOptions::resolution, "grid cells along the longest side")
      .def_readwrite("block_size", &HarmonicOptions::block_size);
  py::class_<CoordinatesOptions>(m, "CoordinatesOptions", "Which coordinates, and their settings.")
      .def(py::init<>())
      .def(py::init([](CoordinateSystem system, int hc_resolution) {
             CoordinatesOptions o;
             o.system = system;
             o.harmonic.resolution = hc_resolution;
             return o;
           }),
           py::arg("system"), py::arg("hc_resolution") = HarmonicOptions{}.resolution)
      .def_readwrite("system", &CoordinatesOptions::system)
      .def_readwrite("mvc", &CoordinatesOptions::mvc)
      .def_readwrite("green", &CoordinatesOptions::green)
      .def_readwrite("harmonic", &CoordinatesOptions::harmonic);
  py::class_<MaxVolOptions>(m, "MaxVolOptions")
      .def(py::init<>())
      .def_readwrite("delta", &MaxVolOptions::delta, "stop when every |B_ij| <= 1 + delta")
      .def_readwrite("max_iterations", &MaxVolOptions::max_iterations, "0: the library's bound")
      .def_readwrite("keep_coefficients", &MaxVolOptions::keep_coefficients);
  py::class_<RectMaxVolOptions>(m, "RectMaxVolOptions")
      .def(py::init<>())
      .def_readwrite("rows", &RectMaxVolOptions::rows, "rows k > m (0: 2m)")
      .def_readwrite("tolerance", &RectMaxVolOptions::tolerance)
      .def_readwrite("maxvol", &RectMaxVolOptions::maxvol);
  py::class_<InversionOptions>(m, "InversionOptions")
      .def(py::init<>())
      .def_readwrite("regularization", &InversionOptions::regularization)
      .def_readwrite("spectrum", &InversionOptions::spectrum,
                     "Sub-spectral: directions regularized (None: default_spectrum(m), 20 or 5% beyond 400)")
      .def_readwrite("spectrum_tau", &InversionOptions::spectrum_tau)
      .def_readwrite("lambda_", &InversionOptions::lambda)
      .def_readwrite("mu", &InversionOptions::mu)
      .def_readwrite("ridge", &InversionOptions::ridge);
  py::class_<LawsonOptions>(m, "LawsonOptions")
      .def(py::init<>())
      .def_readwrite("inversion", &LawsonOptions::inversion)
      .def_readwrite("iterations", &LawsonOptions::iterations)
      .def_readwrite("exponent", &LawsonOptions::exponent)
      .def_readwrite("frame_norm", &LawsonOptions::frame_norm)
      .def_readwrite("rms_budget", &LawsonOptions::rms_budget);
  py::class_<RegularizationTerm>(m, "RegularizationTerm", "A user term D C = d (D: sparse in C++, dense here).")
      .def(py::init([](const Eigen::MatrixXd& D, const Eigen::MatrixXd& d, const std::string& name) {
             RegularizationTerm t;
             t.D = D.sparseView();
             t.d = d;
             t.name = name;
             return t;
           }),
           py::arg("D"), py::arg("d") = Eigen::MatrixXd(), py::arg("name") = "user");
  py::class_<EncloseOptions>(m, "EncloseOptions",
                             "Moving each frame's fitted cage until it encloses its points (enclose.hpp).")
      .def(py::init<>())
      .def_readwrite("enabled", &EncloseOptions::enabled)
      .def_readwrite("margin", &EncloseOptions::margin, "fraction of the diagonal")
      .def_readwrite("stiffness", &EncloseOptions::stiffness)
      .def_readwrite("softness", &EncloseOptions::softness)
      .def_readwrite("rounds", &EncloseOptions::rounds)
      .def_readwrite("max_constraints", &EncloseOptions::max_constraints);
  py::class_<UntangleOptions>(m, "UntangleOptions",
                              "Moving each frame's fitted cage outward and along itself until it neither crosses "
                              "itself nor leaves its points outside (untangle.hpp).")
      .def(py::init<>())
      .def_readwrite("enabled", &UntangleOptions::enabled)
      .def_readwrite("margin", &UntangleOptions::margin, "fraction of the diagonal")
      .def_readwrite("rounds", &UntangleOptions::rounds)
      .def_readwrite("smoothing_steps", &UntangleOptions::smoothing_steps)
      .def_readwrite("step", &UntangleOptions::step)
      .def_readwrite("rings", &UntangleOptions::rings)
      .def_readwrite("spread", &UntangleOptions::spread)
      .def_readwrite("relax_steps", &UntangleOptions::relax_steps)
      .def_readwrite("stiffness", &UntangleOptions::stiffness, "the moves' filter (0: unfiltered)")
      .def_readwrite("max_change", &UntangleOptions::max_change, "fraction of the diagonal (0: no limit)");
  py::class_<CorrectionOptions>(m, "CorrectionOptions",
                                "Sparse corrections of the coordinates of the worst points (corrections.hpp).")
      .def(py::init<>())
      .def_readwrite("linf", &CorrectionOptions::linf, "fraction of the diagonal; 0: off")
      .def_readwrite("max_nonzeros", &CorrectionOptions::max_nonzeros)
      .def_readwrite("max_points", &CorrectionOptions::max_points, "0: every point above linf")
      .def_readwrite("goal", &CorrectionOptions::goal)
      .def_readwrite("ridge", &CorrectionOptions::ridge)
      .def_readwrite("rounds", &CorrectionOptions::rounds, "encode: rounds of (fit S, fit the cages to W + S)")
      .def_readwrite("radius", &CorrectionOptions::radius,
                     "a point's support: unknowns within this fraction of the diagonal of it (0: any)");
  py::class_<CoordinateCorrections>(m, "CoordinateCorrections",
                                    "S, sparse #P by m by rows: point points[k] gets values[offsets[k]:offsets[k+1]] "
                                    "at the unknowns columns[...]; decoders multiply by W + S.")
      .def(py::init<>())
      .def_readwrite("points", &CoordinateCorrections::points)
      .def_readwrite("offsets", &CoordinateCorrections::offsets)
      .def_readwrite("columns", &CoordinateCorrections::columns)
      .def_readwrite("values", &CoordinateCorrections::values)
      .def_property_readonly("nonzeros", &CoordinateCorrections::nonzeros)
      .def("__len__", &CoordinateCorrections::size);
  py::class_<EncodeOptions>(m, "EncodeOptions",
                            "Every setting of encode; the defaults are those of `cager encode`.")
      .def(py::init<>())
      .def_readwrite("coordinates", &EncodeOptions::coordinates)
      .def_readwrite("weights", &EncodeOptions::weights, "user weights W (#P by #V) instead of coordinates, or None")
      .def_readwrite("solver", &EncodeOptions::solver)
      .def_readwrite("reference_frame", &EncodeOptions::reference_frame)
      .def_readwrite("maxvol", &EncodeOptions::maxvol)
      .def_readwrite("rect_maxvol", &EncodeOptions::rect_maxvol)
      .def_readwrite("inversion", &EncodeOptions::inversion)
      .def_readwrite("term", &EncodeOptions::term)
      .def_readwrite("lawson", &EncodeOptions::lawson)
      .def_readwrite("user_term", &EncodeOptions::user_term)
      .def_readwrite("compute_measures", &EncodeOptions::compute_measures)
      .def_readwrite("compute_validity", &EncodeOptions::compute_validity)
      .def_readwrite("enclose", &EncodeOptions::enclose)
      .def_readwrite("untangle", &EncodeOptions::untangle)
      .def_readwrite("corrections", &EncodeOptions::corrections)
      .def_property(
          "progress", [](const EncodeOptions& o) { return static_cast<bool>(o.progress); },
          [](EncodeOptions& o, py::object f) { o.progress = python_progress(std::move(f)); },
          "callable(stage, fraction) -> bool, called as encode goes (any thread); False cancels "
          "(cager.Cancelled). Reads back whether one is set.");
}

void bind_results(py::module_& m) {
  py::class_<MaxVolResult>(m, "MaxVolResult")
      .def_readonly("rows", &MaxVolResult::rows)
      .def_readonly("initial_rows", &MaxVolResult::initial_rows)
      .def_readonly("iterations", &MaxVolResult::iterations)
      .def_readonly("converged", &MaxVolResult::converged)
      .def_readonly("max_abs_coefficient", &MaxVolResult::max_abs_coefficient)
      .def_readonly("log_volume_initial", &MaxVolResult::log_volume_initial)
      .def_readonly("log_volume_final", &MaxVolResult::log_volume_final)
      .def_readonly("log_volume_history", &MaxVolResult::log_volume_history)
      .def_readonly("coefficients", &MaxVolResult::coefficients);
  py::class_<SequenceMeasures>(m, "SequenceMeasures", "Errors of the decoded frames, in units of the diagonal.")
      .def_readonly("diagonal", &SequenceMeasures::diagonal)
      .def_readonly("l2", &SequenceMeasures::l2)
      .def_readonly("linf", &SequenceMeasures::linf)
      .def_readonly("l2_mean", &SequenceMeasures::l2_mean)
      .def_readonly("l2_max", &SequenceMeasures::l2_max)
      .def_readonly("linf_mean", &SequenceMeasures::linf_mean)
      .def_readonly("linf_max", &SequenceMeasures::linf_max)
      .def_readonly("linf_point", &SequenceMeasures::linf_point, "per frame: the point of its largest error")
      .def_readonly("worst_point", &SequenceMeasures::worst_point, "the point of linf_max (-1: none measured)")
      .def_readonly("worst_frame", &SequenceMeasures::worst_frame, "the frame of linf_max (-1: none measured)")
      .def_readonly("jitter", &SequenceMeasures::jitter)
      .def_readonly("motion_jitter", &SequenceMeasures::motion_jitter)
      .def_readonly("jitter_ratio", &SequenceMeasures::jitter_ratio)
      .def_readonly("edge_stretch_max", &SequenceMeasures::edge_stretch_max)
      .def_readonly("edge_stretch_p95", &SequenceMeasures::edge_stretch_p95)
      .def_readonly("laplacian_ratio_max", &SequenceMeasures::laplacian_ratio_max);
  py::class_<Conditioning>(m, "Conditioning")
      .def_readonly("cond_W", &Conditioning::cond_W)
      .def_readonly("cond_WtW", &Conditioning::cond_WtW)
      .def_readonly("cond_WH", &Conditioning::cond_WH)
      .def_readonly("sv_W", &Conditioning::sv_W)
      .def_readonly("sv_WH", &Conditioning::sv_WH)
      .def_readonly("cond_gain", &Conditioning::cond_gain);
  py::class_<ValidityResult>(m, "ValidityResult", "Per frame of a cage animation: points outside, folds, crossings.")
      .def_readonly("outside", &ValidityResult::outside, "per frame: points with w <= 1/2")
      .def_readonly("folded", &ValidityResult::folded, "per frame: points with w >= 3/2 or w <= -1/2")
      .def_readonly("covered_twice", &ValidityResult::covered_twice)
      .def_readonly("inverted", &ValidityResult::inverted)
      .def_readonly("winding_min", &ValidityResult::winding_min)
      .def_readonly("winding_max", &ValidityResult::winding_max)
      .def_readonly("self_intersections", &ValidityResult::self_intersections, "per frame: crossing face pairs")
      .def_readonly("local_intersections", &ValidityResult::local_intersections,
                    "per frame: the crossing pairs within local_rings face rings (local folds)")
      .def_readonly("local_intersections_max", &ValidityResult::local_intersections_max)
      .def_readonly("distant_intersections_max", &ValidityResult::distant_intersections_max)
      .def_readonly("error_max", &ValidityResult::error_max)
      .def_readonly("outside_max", &ValidityResult::outside_max)
      .def_readonly("folded_max", &ValidityResult::folded_max)
      .def_readonly("self_intersections_max", &ValidityResult::self_intersections_max)
      .def_readonly("frames_invalid", &ValidityResult::frames_invalid)
      .def_readonly("worst_error_point", &ValidityResult::worst_error_point)
      .def_readonly("worst_error_frame", &ValidityResult::worst_error_frame)
      .def("valid", &ValidityResult::valid);
  py::class_<ContactOptions>(m, "ContactOptions", "Thresholds of find_contacts, fractions of the diagonal.")
      .def(py::init<>())
      .def_readwrite("near", &ContactOptions::near, "close at the reference: nearer than near x diagonal")
      .def_readwrite("apart", &ContactOptions::apart, "apart: the distance grows by more than apart x diagonal")
      .def_readwrite("air", &ContactOptions::air, "air between: the mesh's winding number at the midpoint <= air")
      .def_readwrite("region", &ContactOptions::region, "points in contact this near join one region")
      .def_readwrite("points", &ContactOptions::points, "only the pairs with one of these points (empty: all)");
  py::class_<ContactPair>(m, "ContactPair", "Two points in contact; distances in model units.")
      .def_readonly("i", &ContactPair::i)
      .def_readonly("j", &ContactPair::j)
      .def_readonly("rest", &ContactPair::rest, "distance at the reference")
      .def_readonly("widest", &ContactPair::widest, "largest distance over the frames")
      .def_readonly("frame", &ContactPair::frame, "the first frame where it is widest");
  py::class_<ContactRegion>(m, "ContactRegion", "One place where the shape touches itself.")
      .def_readonly("pairs", &ContactRegion::pairs)
      .def_readonly("points", &ContactRegion::points)
      .def_readonly("widest", &ContactRegion::widest)
      .def_readonly("closest", &ContactRegion::closest);
  py::class_<ContactResult>(m, "ContactResult")
      .def_readonly("pairs", &ContactResult::pairs, "widest first")
      .def_readonly("regions", &ContactResult::regions)
      .def_readonly("region_of_pair", &ContactResult::region_of_pair)
      .def_readonly("close_pairs", &ContactResult::close_pairs)
      .def_readonly("moving_apart", &ContactResult::moving_apart)
      .def_readonly("diagonal", &ContactResult::diagonal);
  py::class_<StageTimings>(m, "StageTimings", "Milliseconds per stage.")
      .def_readonly("coordinates", &StageTimings::coordinates)
      .def_readonly("selection", &StageTimings::selection)
      .def_readonly("factorisation", &StageTimings::factorisation)
      .def_readonly("inversion", &StageTimings::inversion)
      .def_readonly("measures", &StageTimings::measures)
      .def_readonly("validity", &StageTimings::validity)
      .def_readonly("enclose", &StageTimings::enclose)
      .def_readonly("untangle", &StageTimings::untangle)
      .def_readonly("corrections", &StageTimings::corrections)
      .def_readonly("total", &StageTimings::total);
  py::class_<EncloseResult>(m, "EncloseResult", "Per frame: points outside the fitted and the moved cage.")
      .def_readonly("outside_before", &EncloseResult::outside_before)
      .def_readonly("outside_after", &EncloseResult::outside_after)
      .def_readonly("rounds", &EncloseResult::rounds)
      .def_readonly("reverted", &EncloseResult::reverted, "1 where the fitted cage was kept");
  py::class_<UntangleResult>(m, "UntangleResult",
                             "Per frame: crossing face pairs and points outside, of the fitted and the moved cage.")
      .def_readonly("outside_before", &UntangleResult::outside_before)
      .def_readonly("outside_after", &UntangleResult::outside_after)
      .def_readonly("crossings_before", &UntangleResult::crossings_before)
      .def_readonly("crossings_after", &UntangleResult::crossings_after)
      .def_readonly("rounds", &UntangleResult::rounds)
      .def_readonly("kept", &UntangleResult::kept, "fraction of the move kept (0: the fit)")
      .def_readonly("change", &UntangleResult::change, "the move's largest change of a point, of the diagonal");
  py::class_<EncodeResult>(m, "EncodeResult")
      .def_readonly("cages", &EncodeResult::cages, "m by 3T unknowns of every frame (cage vertices first)")
      .def_readonly("reference_unknowns", &EncodeResult::reference_unknowns)
      .def_readonly("W", &EncodeResult::W, "#P by m fitting matrix")
      .def_readonly("rows", &EncodeResult::rows, "rows of W the solver used")
      .def_readonly("selection", &EncodeResult::selection)
      .def_readonly("conditioning", &EncodeResult::conditioning)
      .def_readonly("measures", &EncodeResult::measures)
      .def_readonly("timings", &EncodeResult::timings)
      .def_readonly("reference_residual", &EncodeResult::reference_residual)
      .def_readonly("green_vertex_only", &EncodeResult::green_vertex_only)
      .def_readonly("validity", &EncodeResult::validity, "the cage animation against the input frames")
      .def_readonly("enclose", &EncodeResult::enclose, "with options.enclose.enabled (else empty)")
      .def_readonly("untangle", &EncodeResult::untangle, "with options.untangle.enabled (else empty)")
      .def_readonly("corrections", &EncodeResult::corrections, "with options.corrections.linf > 0 (else empty)")
      .def_readonly("uncorrected_linf_max", &EncodeResult::uncorrected_linf_max,
                    "with corrections: the worst error of the cages with their own coordinates W");
}

void bind_mesh(py::module_& m) {
  py::class_<Mesh>(m, "Mesh", "Positions V (#V by 3) and 0-based triangles F (#F by 3).")
      .def(py::init<>())
      .def(py::init([](Eigen::MatrixXd V, Eigen::MatrixXi F) { return Mesh{std::move(V), std::move(F)}; }),
           py::arg("V"), py::arg("F"))
      .def_readwrite("V", &Mesh::V)
      .def_readwrite("F", &Mesh::F);
  py::class_<Sequence>(m, "Sequence", "An animation: X is #P by 3T, frame t in columns 3t..3t+2.")
      .def(py::init<>())
      .def(py::init(&as_sequence), py::arg("X"), py::arg("fps") = 24.0, py::arg("start_frame") = 0.0)
      .def_readwrite("X", &Sequence::X)
      .def_readwrite("fps", &Sequence::fps)
      .def_readwrite("start_frame", &Sequence::start_frame)
      .def_property_readonly("points", &Sequence::points)
      .def_property_readonly("frames", &Sequence::frames);
  py::class_<DemoScene>(m, "DemoScene")
      .def_readonly("shape", &DemoScene::shape)
      .def_readonly("cage", &DemoScene::cage)
      .def_readonly("sequence", &DemoScene::sequence);
  m.def("make_demo_scene",
        [](Index frames, Index resolution, Index cage_segments) {
          return make_demo_scene({.frames = frames, .resolution = resolution, .cage_segments = cage_segments});
        },
        py::arg("frames") = DemoOptions{}.frames, py::arg("resolution") = DemoOptions{}.resolution,
        py::arg("cage_segments") = DemoOptions{}.cage_segments, Release(),
        "The demo scene of `cager demo`: a bending bar in a box cage.");
  py::class_<CageCheckResult>(m, "CageCheckResult")
      .def_readonly("closed", &CageCheckResult::closed)
      .def_readonly("consistently_oriented", &CageCheckResult::consistently_oriented)
      .def_readonly("outward", &CageCheckResult::outward)
      .def_readonly("flat", &CageCheckResult::flat)
      .def_readonly("degenerate_faces", &CageCheckResult::degenerate_faces)
      .def_readonly("boundary_edges", &CageCheckResult::boundary_edges)
      .def_readonly("components", &CageCheckResult::components)
      .def_readonly("volume", &CageCheckResult::volume)
      .def_readonly("problem", &CageCheckResult::problem)
      .def("ok", &CageCheckResult::ok);
  m.def("check_cage", &check_cage, py::arg("C"), py::arg("CF"), "Is (C, CF) a closed, outward cage?");
  m.def("bounding_box_diagonal", &bounding_box_diagonal, py::arg("P"), "Length of the diagonal of the box of P.");
  m.def("use_exact_reference", &use_exact_reference, py::arg("sequence"), py::arg("V"), py::arg("reference"),
        "Replace the reference frame by the mesh's exact positions when the frame is their float32 "
        "rounding (what `cager encode` does); returns whether it did.");
}

void bind_pipeline(py::module_& m) {
  m.def("encode", py::overload_cast<const Sequence&, MatrixCRef, IndexMatrixCRef, const EncodeOptions&>(&encode),
        py::arg("sequence"), py::arg("C"), py::arg("CF"), py::arg("options") = EncodeOptions{}, Release(),
        "Fit a cage animation to `sequence` (a Sequence) in the reference cage (C, CF).");
  m.def("encode",
        [](MatrixCRef X, MatrixCRef C, IndexMatrixCRef CF, const EncodeOptions& options) {
          // Sequence owns its X: one copy of the frames, as the library needs them.
          return encode(Sequence{.X = X}, C, CF, options);
        },
        py::arg("X"), py::arg("C"), py::arg("CF"), py::arg("options") = EncodeOptions{}, Release(),
        "Fit a cage animation to the frames X (#P by 3T) in the reference cage (C, CF).");
  m.def("decode", &decode, py::arg("P_R"), py::arg("C"), py::arg("CF"), py::arg("cages"),
        py::arg("coordinates") = CoordinatesOptions{}, py::arg("weights") = std::nullopt,
        py::arg("corrections") = CoordinateCorrections{}, Release(),
        "Rebuild every frame (#P by 3T) from the cages (m by 3T) and the reference points P_R "
        "(with an encode's corrections: W + S).");
  py::class_<FrameDecoder>(m, "FrameDecoder", "The float32 coordinates `cager decode` multiplies every cage by.")
      .def_readonly("F", &FrameDecoder::F)
      .def_readonly("F64", &FrameDecoder::F64)
      .def_readonly("tolerance", &FrameDecoder::tolerance)
      .def_readonly("cage_vertices", &FrameDecoder::cage_vertices)
      .def_property_readonly("points", &FrameDecoder::points)
      .def_property_readonly("unknowns", &FrameDecoder::unknowns);
  m.def("make_frame_decoder",
        py::overload_cast<MatrixCRef, MatrixCRef, IndexMatrixCRef, const CoordinatesOptions&,
                          const CoordinateCorrections&>(&make_frame_decoder),
        py::arg("P_R"), py::arg("C"), py::arg("CF"), py::arg("coordinates") = CoordinatesOptions{},
        py::arg("corrections") = CoordinateCorrections{}, Release(),
        "The decoder of the points P_R in the cage (C, CF) (with an encode's corrections: W + S).");
  py::class_<CorrectionSites>(m, "CorrectionSites", "Where the points and the unknowns are (CorrectionOptions.radius).")
      .def(py::init<>())
      .def_readwrite("points", &CorrectionSites::points)
      .def_readwrite("unknowns", &CorrectionSites::unknowns);
  m.def("correction_sites", &correction_sites, py::arg("P_R"), py::arg("C"), py::arg("CF"), py::arg("unknowns"),
        "The sites of the points and of the m unknowns of the cage: its vertices, then (Green) its faces' centroids.");
  m.def("fit_corrections",
        py::overload_cast<MatrixCRef, MatrixCRef, MatrixCRef, MatrixCRef, Index, double, const CorrectionOptions&,
                          const CorrectionSites&>(&fit_corrections),
        py::arg("W"), py::arg("cages"), py::arg("X"), py::arg("reference_unknowns"), py::arg("vertex_columns"),
        py::arg("diagonal"), py::arg("options"), py::arg("sites") = CorrectionSites{}, Release(),
        "Sparse corrections S of the coordinates W (#P by m) of the points whose worst error over the frames X "
        "(#P by 3T) against the cages (m by 3T) exceeds options.linf x diagonal.");
  m.def("make_frame_decoder_from_weights", py::overload_cast<MatrixCRef, MatrixCRef>(&make_frame_decoder),
        py::arg("W"), py::arg("C"), Release(), "The decoder of user weights W (#P by #V) of the cage C.");
  m.def("decode_frames", py::overload_cast<const FrameDecoder&, MatrixCRef>(&decode_frames), py::arg("decoder"), py::arg("cages"), Release(),
        "Every frame (#P by 3T) from the cages (m by 3T), as `cager decode` computes them.");
  m.def("frame_unknowns", &frame_unknowns, py::arg("system"), py::arg("unknowns"), py::arg("C"), py::arg("CF"),
        py::arg("cages"), Release(),
        "The full unknowns of every frame; Green face vectors from the deformed cages when only vertices are given.");
  m.def("compute_coordinates", &compute_coordinates, py::arg("C"), py::arg("CF"), py::arg("P"),
        py::arg("options") = CoordinatesOptions{}, Release(),
        "Coordinates of the points P in the cage (C, CF): #P by m.");
  m.def("unknown_count", &unknown_count, py::arg("system"), py::arg("cage_vertices"), py::arg("cage_faces"),
        "m, the rows of a cage's unknowns (#V, or #V + #T for Green).");
  m.def("cage_unknowns", &cage_unknowns, py::arg("system"), py::arg("C"), py::arg("CF"), Release(),
        "The unknowns (m by 3) of the cage (C, CF) itself.");
  m.def("maxvol", &maxvol, py::arg("W"), py::arg("options") = MaxVolOptions{}, Release(),
        "The m rows of W (#P by m) of (locally) maximal volume.");
  m.def("measure_sequence", &measure_sequence, py::arg("W"), py::arg("cages"), py::arg("X"), py::arg("C_R"),
        py::arg("CF"), py::arg("P_R"), Release(), "Errors of W * cages against the frames X.");
  m.def("winding_numbers", &winding_numbers, py::arg("C"), py::arg("CF"), py::arg("P"), Release(),
        "Generalized winding numbers of the points P against the triangle mesh (C, CF): the exact solid-angle sum.");
  m.def("fast_winding_numbers",
        [](MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) { return fast_winding_numbers(C, CF, P).winding; },
        py::arg("C"), py::arg("CF"), py::arg("P"), Release(),
        "The same numbers by certified ray crossings (exact classification; far faster on a closed mesh).");
  m.def("cage_validity",
        [](MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef Q) { return cage_validity(cages, CF, Q); },
        py::arg("cages"), py::arg("CF"), py::arg("Q"), Release(),
        "Validity of every frame of the cage animation (cages #V by 3T) against the points Q (#P by 3T).");
  m.def(
      "enclose_frames",
      [](MatrixCRef W, double diagonal, IndexMatrixCRef CF, const Eigen::MatrixXd& cages, MatrixCRef Q,
         const EncloseOptions& options) {
        Eigen::MatrixXd moved = cages;
        const EnclosePrecomputation pre = precompute_enclose(W, diagonal, options);
        EncloseResult r = enclose_frames(pre, CF, moved, Q);
        return std::pair<Eigen::MatrixXd, EncloseResult>(std::move(moved), std::move(r));  // cast with the GIL held
      },
      py::arg("W"), py::arg("diagonal"), py::arg("CF"), py::arg("cages"), py::arg("Q"),
      py::arg("options") = EncloseOptions{}, Release(),
      "(moved cages, EncloseResult): the cages (#V by 3T) moved until they enclose the points Q (#P by 3T); "
      "W the #P by #V vertex coordinates, diagonal the reference's bounding-box diagonal.");
  m.def(
      "untangle_frames",
      [](MatrixCRef W, double diagonal, IndexMatrixCRef CF, const Eigen::MatrixXd& cages, MatrixCRef Q,
         const UntangleOptions& options) {
        Eigen::MatrixXd moved = cages;
        const UntanglePrecomputation pre = precompute_untangle(W, CF, diagonal, options);
        UntangleResult r = untangle_frames(pre, W, CF, moved, Q);
        return std::pair<Eigen::MatrixXd, UntangleResult>(std::move(moved), std::move(r));  // cast with the GIL held
      },
      py::arg("W"), py::arg("diagonal"), py::arg("CF"), py::arg("cages"), py::arg("Q"),
      py::arg("options") = UntangleOptions{}, Release(),
      "(moved cages, UntangleResult): the cages (#V by 3T) moved until they neither cross themselves nor leave the "
      "points Q (#P by 3T) outside; W the #P by #V vertex coordinates, diagonal the reference's bounding-box "
      "diagonal.");
  m.def("find_contacts", &find_contacts, py::arg("V"), py::arg("F"), py::arg("X"),
        py::arg("options") = ContactOptions{}, Release(),
        "Pairs of points close at the reference (V, F) with air between, that the frames X pull apart.");
  m.def("widest_contact_of", &widest_contact_of, py::arg("contacts"), py::arg("point"),
        "The contact pair of `point` that moves apart most (i = -1: none).");
  m.def("conditioning", py::overload_cast<MatrixCRef, IndexVectorCRef>(&conditioning), py::arg("W"),
        py::arg("rows"), Release(), "Singular values and condition numbers of W and of W[rows, :].");
  m.def("default_spectrum", &default_spectrum, py::arg("m"),
        "The sub-spectral count when InversionOptions.spectrum is None: max(20, ceil(m / 20)).");
  m.def("singular_values_through", &singular_values_through, py::arg("W"), py::arg("rows"),
        py::arg("B") = Eigen::MatrixXd(), Release(),
        "Singular values of W (#P by m, #P > m) through the square selection W[rows, :], as conditioning "
        "takes them; B: W W_H^{-1} when known (MaxVol's coefficients), empty: computed. Empty when B is "
        "too large for the route (conditioning then takes W's own SVD).");
}

void bind_codec(py::module_& m) {
  py::class_<CagerArchive>(m, "CagerArchive", "The content of a .cager file.")
      .def(py::init<>())
      .def_readwrite("reference_points", &CagerArchive::reference_points)
      .def_readwrite("reference_faces", &CagerArchive::reference_faces)
      .def_readwrite("cage_vertices", &CagerArchive::cage_vertices)
      .def_readwrite("cage_faces", &CagerArchive::cage_faces)
      .def_readwrite("coordinates", &CagerArchive::coordinates)
      .def_readwrite("reference_frame", &CagerArchive::reference_frame)
      .def_readwrite("cages", &CagerArchive::cages)
      .def_readwrite("corrections", &CagerArchive::corrections)
      .def_readwrite("fps", &CagerArchive::fps)
      .def_readwrite("start_frame", &CagerArchive::start_frame);
  py::class_<PackOptions>(m, "PackOptions")
      .def(py::init<>())
      .def_readwrite("bits", &PackOptions::bits)
      .def_readwrite("levels", &PackOptions::levels)
      .def_readwrite("influence", &PackOptions::influence)
      .def_readwrite("zstd_level", &PackOptions::zstd_level);
  py::class_<UnpackOptions>(m, "UnpackOptions")
      .def(py::init<>())
      .def_readwrite("verify_checksums", &UnpackOptions::verify_checksums)
      .def_readwrite("max_decoded_bytes", &UnpackOptions::max_decoded_bytes)
      .def_readwrite("max_hc_grid_nodes", &UnpackOptions::max_hc_grid_nodes);
  m.def(
      "pack",
      [](const CagerArchive& a, const PackOptions& o) {
        std::string bytes;
        {
          py::gil_scoped_release release;
          bytes = pack_cager(a, o);
        }
        return py::bytes(bytes);
      },
      py::arg("archive"), py::arg("options") = PackOptions{}, "The .cager file of `archive`, as bytes.");
  m.def(
      "unpack",
      [](const py::bytes& data, const std::string& name, const UnpackOptions& o) {
        const std::string_view view = data;  // the bytes object's own buffer
        py::gil_scoped_release release;
        return unpack_cager(view, name, o);
      },
      py::arg("data"), py::arg("name") = "<bytes>", py::arg("options") = UnpackOptions{},
      "The archive in .cager bytes; `name` prefixes the error messages.");
  m.def("write_cager_file", &write_cager_file, py::arg("path"), py::arg("archive"),
        py::arg("options") = PackOptions{}, Release(),
        "Pack `archive` into a .cager file.");
  m.def("read_cager_file", &read_cager_file, py::arg("path"), py::arg("options") = UnpackOptions{}, Release(),
        "The archive in a .cager file.");
}

void bind_io(py::module_& m) {
  m.def("read_obj", &read_obj, py::arg("path"), Release(), "An OBJ mesh (triangulated) as a Mesh.");
  m.def("write_obj", &write_obj, py::arg("path"), py::arg("V"), py::arg("F"), py::arg("comment") = "", Release(),
        "Write V (#V by 3) and F (#F by 3, 0-based) as OBJ.");
  m.def("read_pc2", &read_pc2, py::arg("path"), Release(), "A PC2 point cache (float32 on disk) as a Sequence.");
  m.def("write_pc2", &write_pc2, py::arg("path"), py::arg("X"), py::arg("start_frame") = 0.0,
        py::arg("sample_rate") = 1.0, Release(),
        "Write X (#P by 3T) as a PC2 point cache (float32); sample_rate: scene frames per sample.");
  py::class_<Pc2Header>(m, "Pc2Header")
      .def_readonly("points", &Pc2Header::points)
      .def_readonly("start_frame", &Pc2Header::start_frame)
      .def_readonly("sample_rate", &Pc2Header::sample_rate)
      .def_readonly("samples", &Pc2Header::samples);
  m.def("read_pc2_header", &read_pc2_header, py::arg("path"), Release(), "A PC2 file's header alone.");
  m.def("read_pc2_frames", &read_pc2_frames, py::arg("path"), py::arg("first"), py::arg("count"), Release(),
        "Frames [first, first + count) of a PC2 file (#P by 3 count).");
  py::class_<EncodeFolder>(m, "EncodeFolder", "A `cager encode` output folder, checked against its manifest.")
      .def_readonly("dir", &EncodeFolder::dir)
      .def_readonly("cage", &EncodeFolder::cage)
      .def_readonly("coords", &EncodeFolder::coords)
      .def_readonly("coordinates", &EncodeFolder::coordinates)
      .def_readonly("user_weights", &EncodeFolder::user_weights)
      .def_readonly("vertices", &EncodeFolder::vertices, "cages.pc2")
      .def_readonly("unknowns", &EncodeFolder::unknowns, "unknowns.npy (Green), or None")
      .def_readonly("frame_times", &EncodeFolder::frame_times)
      .def_property_readonly("cages", &EncodeFolder::cages, py::return_value_policy::reference_internal,
                             "the unknowns of every frame: unknowns.npy when there is one, else cages.pc2");
  m.def("is_encode_folder", &is_encode_folder, py::arg("dir"));
  m.def(
      "read_encode_folder",
      [](const std::string& dir) {
        py::gil_scoped_release release;
        return read_encode_folder(dir);
      },
      py::arg("dir"), "Read a `cager encode` output folder (its warnings are dropped).");
  m.def("read_mdd", &read_mdd, py::arg("path"), Release(), "An MDD point cache as a Sequence.");
  m.def("write_mdd", &write_mdd, py::arg("path"), py::arg("X"), py::arg("fps") = 24.0, py::arg("start_frame") = 0.0,
        Release(), "Write X (#P by 3T) as an MDD point cache at `fps`.");
  m.def("read_npy", &read_npy, py::arg("path"), Release(), "A 2-D float .npy file as a float64 array.");
  m.def("write_npy", py::overload_cast<const std::string&, MatrixCRef>(&write_npy), py::arg("path"), py::arg("A"),
        Release(), "Write a 2-D float64 array as .npy.");
  m.def("read_obj_sequence", &read_obj_sequence, py::arg("spec"), Release(),
        "A folder (or glob) of OBJ frames as a Sequence.");
  m.def("write_obj_sequence", &write_obj_sequence, py::arg("dir"), py::arg("X"), py::arg("F"),
        py::arg("prefix") = "frame", Release(),
        "Write every frame of X as an OBJ of the faces F into the folder `dir`.");
  m.def(
      "read_gltf",
      [](const std::string& path, double fps, Index frames, int animation) {
        const GltfAnimation a = read_gltf(path, {.fps = fps, .frames = frames, .animation = animation});
        return py::make_tuple(a.mesh, a.sequence);
      },
      py::arg("path"), py::arg("fps") = 24.0, py::arg("frames") = 0, py::arg("animation") = 0,
      "The mesh and its animation baked at `fps`: (Mesh, Sequence).");
  m.def(
      "write_gltf", [](const std::string& path, const Sequence& s, IndexMatrixCRef F) { write_gltf(path, s, F); },
      py::arg("path"), py::arg("sequence"), py::arg("F"), Release(),
      "Write a Sequence as a glTF (.gltf or .glb) morph-target animation of the faces F.");
  m.def(
      "read_sequence", [](const std::string& path, double fps) { return read_sequence(path, {.gltf_fps = fps}); },
      py::arg("path"), py::arg("gltf_fps") = 24.0, Release(),
      "Any sequence format by its name: .pc2, .mdd, .gltf/.glb, a folder of OBJ frames.");
  m.def("write_sequence", &write_sequence, py::arg("path"), py::arg("sequence"), py::arg("F"), Release(),
        "Write a Sequence in the format its name says (as read_sequence reads them).");
}

}  // namespace

PYBIND11_MODULE(cager, m) {
  m.doc() = "CAGER: cage animations from animated meshes (the C++ library's Python binding).";
  register_exceptions(m);
  bind_enums(m);
  bind_options(m);
  bind_results(m);
  bind_mesh(m);
  bind_pipeline(m);
  bind_codec(m);
  bind_io(m);
}
