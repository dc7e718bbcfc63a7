#include "quality.hpp"

#include "report.hpp"

#include <cager/errors.hpp>
#include <cager/measures/contacts.hpp>

#include <fmt/core.h>

#include <cmath>

namespace cager::cli {

nlohmann::json enclosure_json(const EnclosureResult& e) {
  return {{"points", e.winding.size()},
          {"points_outside", e.outside},
          {"worst_point", e.worst_point},
          {"worst_distance", e.worst_distance},
          {"worst_distance_fraction", e.worst_distance_fraction},
          {"winding_min", e.winding.size() ? finite(e.winding.minCoeff()) : nlohmann::json()}};
}

std::string enclosure_summary(const EnclosureResult& e) {
  if (e.winding.size() == 0) return "";  // not measured
  if (e.outside == 0)
    return fmt::format("  enclosure: all {} points inside the cage\n", e.winding.size());
  return fmt::format("  enclosure: {} of {} points OUTSIDE the cage, the farthest {:.3g}% of the diagonal away (point {})\n",
                     e.outside, e.winding.size(), 100.0 * e.worst_distance_fraction, e.worst_point);
}

void check_enclosure(Warnings& warnings, const EnclosureResult& e, const std::string& cage_file,
                     const std::string& points_file) {
  if (e.outside == 0) return;
  const std::string where = fmt::format(
      "{} leaves {} of the {} points of {} outside (winding number <= 1/2), the farthest (point {}) "
      "{:.3g}% of the diagonal away",
      cage_file, e.outside, e.winding.size(), points_file, e.worst_point, 100.0 * e.worst_distance_fraction);
  if (e.outside == e.winding.size())
    throw InvalidInputError(where + ": the cage encloses none of them (is it the cage of this mesh, "
                                    "placed on it?)");
  warnings.warn(where + ": their coordinates are extrapolated");
}

void warn_encode_quality(Warnings& warnings, const EncodeResult& result, const std::string& cage_file,
                         const std::string& mesh_file, const std::string& out) {
  for (const QualityWarning& q : quality_warnings(result)) {
    switch (q.issue) {
      case QualityIssue::points_outside:
        check_enclosure(warnings, result.enclosure, cage_file, mesh_file);
        break;
      case QualityIssue::green_vertex_only:
        warnings.warn(q.text + " (" + out + "/unknowns.npy, not " + out + "/cages.pc2)");
        break;
      default:
        warnings.warn(cage_file + ": " + q.text);
    }
  }
}

void add_encode_quality(nlohmann::json& report, const EncodeResult& result) {
  report["enclosure"] = enclosure_json(result.enclosure);
  if (result.green_vertex_only) {
    const SequenceMeasures& g = *result.green_vertex_only;
    report["green_vertex_only"] = {{"l2_mean", finite(g.l2_mean)}, {"l2_max", finite(g.l2_max)},
                                   {"linf_mean", finite(g.linf_mean)}, {"linf_max", finite(g.linf_max)}};
  }
  const QualityThresholds t;
  report["quality_thresholds"] = {{"points_outside", t.points_outside},
                                  {"cond_F", t.cond_W},
                                  {"jitter_ratio", t.jitter_ratio},
                                  {"green_vertex_only_ratio", t.green_vertex_only_ratio}};
}

std::string encode_quality_summary(const EncodeResult& result) {
  std::string s = enclosure_summary(result.enclosure);
  if (result.green_vertex_only)
    s += fmt::format("  vertices alone (cages.pc2, the standard Green deformation): L2 mean {:.3e} max {:.3e}, "
                     "Linf max {:.3e} (unknowns.npy: Linf max {:.3e})\n",
                     result.green_vertex_only->l2_mean, result.green_vertex_only->l2_max,
                     result.green_vertex_only->linf_max, result.measures.linf_max);
  return s;
}

nlohmann::json worst_contact_json(const Mesh& reference, const SequenceMeasures& measures, MatrixCRef frame) {
  if (measures.worst_point < 0 || reference.V.rows() != frame.rows()) return nullptr;
  ContactOptions o;
  o.points = {measures.worst_point};
  const ContactResult c = find_contacts(reference.V, reference.F, frame, o);
  const ContactPair p = widest_contact_of(c, measures.worst_point);
  if (p.i < 0) return nullptr;
  return {{"point", p.i == measures.worst_point ? p.j : p.i},
          {"rest", p.rest / c.diagonal},
          {"apart", p.widest / c.diagonal}};
}

}  // namespace cager::cli
