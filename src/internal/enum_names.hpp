#pragma once
// The names of the library's option enums (coordinate system, solver,
// regularization, term kind): one table per enum gives both directions, so
// to_string and parse cannot drift apart, and the parse error lists exactly
// the names the table holds.

#include <cager/errors.hpp>
#include <cager/pipeline.hpp>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace cager::internal {

/// Every value of an enum with its name, in the order a parse error lists them.
template <typename Enum, std::size_t N>
using EnumNames = std::array<std::pair<Enum, std::string_view>, N>;

inline constexpr EnumNames<CoordinateSystem, 3> kCoordinateSystemNames = {
    {{CoordinateSystem::mvc, "mvc"}, {CoordinateSystem::green, "green"}, {CoordinateSystem::harmonic, "harmonic"}}};

inline constexpr EnumNames<Solver, 4> kSolverNames = {
    {{Solver::maxvol, "maxvol"}, {Solver::rect_maxvol, "rectmaxvol"}, {Solver::lsq, "lsq"}, {Solver::lawson, "lawson"}}};

inline constexpr EnumNames<Regularization, 3> kRegularizationNames = {
    {{Regularization::none, "none"}, {Regularization::spectral, "spectral"}, {Regularization::global, "global"}}};

inline constexpr EnumNames<TermKind, 7> kTermKindNames = {{{TermKind::laplacian, "laplacian"},
                                                            {TermKind::cotan, "cotan"},
                                                            {TermKind::differential, "differential"},
                                                            {TermKind::reference, "reference"},
                                                            {TermKind::previous, "previous"},
                                                            {TermKind::rotated, "rotated"},
                                                            {TermKind::rigid, "rigid"}}};

/// The name of `value` in `names`, or nothing for a value the table lacks.
template <typename Enum, std::size_t N>
std::optional<std::string> name_of(const EnumNames<Enum, N>& names, Enum value) {
  for (const auto& [v, name] : names)
    if (v == value) return std::string(name);
  return std::nullopt;
}

/// The value named `name`; otherwise throws InvalidInputError
/// "unknown WHAT 'name' (expected a, b or c)".
template <typename Enum, std::size_t N>
Enum parse_name(const EnumNames<Enum, N>& names, std::string_view name, std::string_view what) {
  for (const auto& [v, n] : names)
    if (n == name) return v;
  std::string expected;
  for (std::size_t i = 0; i < N; ++i)
    expected += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(names[i].second);
  throw InvalidInputError("unknown " + std::string(what) + " '" + std::string(name) + "' (expected " + expected + ")");
}

}  // namespace cager::internal
