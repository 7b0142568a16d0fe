#pragma once
/// The local lattice model shared by the porosity closure (templated so Ceres Jets flow through it) and
/// the voxeliser (double): pore size p(r, z), local cell size, strut thickness and solid fraction.
#include <cmath>
#include <type_traits>
#include <vector>

#include "geometry/design.hpp"

namespace fgs::geometry {

/// The design's continuous parameters, of scalar type T (double or a Ceres Jet), so that any one of
/// them can be the closure variable.
template <class T>
struct Params {
  T cell_mm, strut_ratio, level, scale, axial_start, axial_end, radial_start, radial_end;
};

/// Parameters of `design` as T.
template <class T>
Params<T> params_of(const Design& d) {
  return Params<T>{T(d.lattice.cell_mm),     T(d.lattice.strut_ratio),  T(d.lattice.level),
                   T(d.profile.scale),       T(d.profile.axial.start),  T(d.profile.axial.end),
                   T(d.profile.radial.start), T(d.profile.radial.end)};
}

/// The parameter the closure solves, as a reference into `p`.
template <class T>
T& closure_slot(const Design& d, Params<T>& p) {
  const bool radial = d.profile.family == ProfileFamily::kRadial;
  switch (d.closure.variable) {
    case ClosureVariable::kCellSize: return p.cell_mm;
    case ClosureVariable::kStrutRatio: return p.strut_ratio;
    case ClosureVariable::kLevel: return p.level;
    case ClosureVariable::kPoreScale: return p.scale;
    case ClosureVariable::kPoreStart: return radial ? p.radial_start : p.axial_start;
    case ClosureVariable::kPoreEnd: return radial ? p.radial_end : p.axial_end;
  }
  return p.cell_mm;
}

/// Blend weight g(s) in [0, 1] for the analytic shapes (s clamped to [0, 1]).
inline double shape_weight(const Profile1D& prof, double s) {
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  switch (prof.shape) {
    case Shape::kLinear: return s;
    case Shape::kCosine: return 0.5 * (1.0 - std::cos(M_PI * s));
    case Shape::kPower: return std::pow(s, prof.exponent);
    case Shape::kPiecewise: return s;
  }
  return s;
}

/// Profile value at s in [0, 1].
template <class T>
T profile_value(const Profile1D& prof, double s, const T& start, const T& end) {
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  if (prof.shape == Shape::kPiecewise) {
    const auto& xs = prof.s;
    const auto& ys = prof.values;
    std::size_t i = 1;
    while (i + 1 < xs.size() && s > xs[i]) ++i;
    const double w = (s - xs[i - 1]) / (xs[i] - xs[i - 1]);
    return T((1.0 - w) * ys[i - 1] + w * ys[i]);
  }
  const double g = shape_weight(prof, s);
  return start + (end - start) * g;
}

/// Axial profile coordinate s_z at height z [mm].
inline double axial_coordinate(const Design& d, double z) {
  const double h = d.envelope.height_mm;
  if (d.profile.axial_mode == AxialMode::kMonotone) return z / h;
  return 1.0 - std::abs(2.0 * z / h - 1.0);
}

/// Radial profile coordinate s_r at radius r [mm].
inline double radial_coordinate(const Design& d, double r) {
  const double ro = 0.5 * d.envelope.diameter_mm, ri = 0.5 * d.envelope.inner_diameter_mm;
  return (r - ri) / (ro - ri);
}

/// Pore size p(r, z) [mm] at radius r and height z [mm].
template <class T>
T pore_at(const Design& d, const Params<T>& p, double r, double z) {
  switch (d.profile.family) {
    case ProfileFamily::kUniform: return p.scale * T(d.profile.pore_mm);
    case ProfileFamily::kAxial:
      return p.scale * profile_value(d.profile.axial, axial_coordinate(d, z), p.axial_start, p.axial_end);
    case ProfileFamily::kRadial:
      return p.scale *
             profile_value(d.profile.radial, radial_coordinate(d, r), p.radial_start, p.radial_end);
    case ProfileFamily::kAxialRadial:
      return p.scale * profile_value(d.profile.axial, axial_coordinate(d, z), p.axial_start, p.axial_end) *
             profile_value(d.profile.radial, radial_coordinate(d, r), p.radial_start, p.radial_end);
  }
  return T(d.profile.pore_mm);
}

/// Solid fraction of one unit cell.
///  cubic square, tau = t / a:            3 tau^2 - 2 tau^3
///  cubic round,  rho = d / (2 a):        3 pi rho^2 - 8 sqrt(2) rho^3   (rho <= 1/2)
///  gyroid / Schwarz-P, level t:          polynomial fits (see mechanobiology reference, section 3),
///                                        checked against voxel counting in the tests.
template <class T>
T cubic_solid_fraction(LatticeType type, const T& ratio) {
  if (type == LatticeType::kCubicSquare) return ratio * ratio * (3.0 - 2.0 * ratio);
  const T rho = 0.5 * ratio;
  return rho * rho * (3.0 * M_PI - 8.0 * std::sqrt(2.0) * rho);
}
template <class T>
T tpms_solid_fraction(LatticeType type, const T& t) {
  const T t2 = t * t;
  if (type == LatticeType::kGyroid) return 0.5 + t * (0.32185 + t2 * (0.00647 + 0.001434 * t2));
  return 0.5 + t * (0.29809 - t2 * (0.01619 + 0.000933 * t2));
}

/// Pore over cell size at a given strut ratio (cubic: 1 - ratio) or level (TPMS). Double only: the
/// gyroid value is numerical (inscribed-sphere radius by ray marching, tabulated once).
double pore_fraction(LatticeType type, double ratio_or_level);
/// Strut (solid throat / solid inscribed sphere) over cell size: cubic ratio; Schwarz-P
/// acos(-level) / pi; gyroid the inscribed sphere of the solid network, pore_fraction(-level).
double strut_fraction(LatticeType type, double ratio_or_level);

/// Gyroid pore fraction table: levels t_i (increasing, -1.2 .. 1.2) and pore_fraction(gyroid, t_i)
/// (decreasing), computed once on first use.
const std::vector<double>& gyroid_table_levels();
const std::vector<double>& gyroid_table_pore_fractions();

/// The value part of a double or a Ceres Jet (member `a`).
template <class T>
double scalar_of(const T& v) {
  if constexpr (std::is_arithmetic_v<T>) return double(v);
  else return v.a;
}

/// Gyroid level whose pore fraction is q (piecewise-linear inverse of the table; differentiable in
/// q between nodes). Valid for q in [q(1.2), q(-1.2)].
template <class T>
T gyroid_level_from_pore_fraction(const T& q) {
  const auto& t = gyroid_table_levels();
  const auto& c = gyroid_table_pore_fractions();
  const double qs = scalar_of(q);
  std::size_t i = 0;
  while (i + 2 < c.size() && c[i + 1] > qs) ++i;
  return T(t[i]) + (q - c[i]) * ((t[i + 1] - t[i]) / (c[i + 1] - c[i]));
}

/// Gyroid pore fraction at level t by interpolation of the table.
template <class T>
T gyroid_pore_fraction_interp(const T& level) {
  const auto& t = gyroid_table_levels();
  const auto& c = gyroid_table_pore_fractions();
  const double ls = scalar_of(level);
  std::size_t i = 0;
  while (i + 2 < t.size() && t[i + 1] < ls) ++i;
  return T(c[i]) + (level - t[i]) * ((c[i + 1] - c[i]) / (t[i + 1] - t[i]));
}

/// Local state of the lattice at one point.
template <class T>
struct LocalState {
  T pore_mm;        ///< pore size p(r, z) [mm]
  T cell_mm;        ///< local cell size [mm]
  T strut_mm;       ///< local strut thickness [mm]
  T solid_fraction; ///< local solid volume fraction
};

/// Local state at (r, z) [mm]. For kCell grading with TPMS, `tpms_pore_fraction` and
/// `tpms_strut_fraction` must be pore_fraction(type, level) and strut_fraction(type, level)
/// (the level is not differentiated through them: the solid fraction depends on the level only).
template <class T>
LocalState<T> local_state(const Design& d, const Params<T>& p, double r, double z,
                          double tpms_pore_fraction = 0.0, double tpms_strut_fraction = 0.0) {
  LocalState<T> s;
  s.pore_mm = pore_at(d, p, r, z);
  const LatticeType type = d.lattice.type;
  const bool cubic = type == LatticeType::kCubicSquare || type == LatticeType::kCubicRound;
  if (d.lattice.grading == Grading::kStrut) {
    s.cell_mm = p.cell_mm;
    s.strut_mm = p.cell_mm - s.pore_mm;
    if (cubic) {
      s.solid_fraction = cubic_solid_fraction(type, s.strut_mm / p.cell_mm);
    } else if (type == LatticeType::kSchwarzP) {  // level from the window width, acos(level) = pi p / a
      using std::cos;
      const T level = cos(M_PI * s.pore_mm / p.cell_mm);
      s.solid_fraction = tpms_solid_fraction(type, level);
    } else {  // gyroid: level from the inscribed-sphere table; strut = solid network's sphere
      const T level = gyroid_level_from_pore_fraction(T(s.pore_mm / p.cell_mm));
      s.solid_fraction = tpms_solid_fraction(type, level);
      s.strut_mm = p.cell_mm * gyroid_pore_fraction_interp(T(-level));
    }
  } else if (cubic) {
    s.cell_mm = s.pore_mm / (1.0 - p.strut_ratio);
    s.strut_mm = p.strut_ratio * s.cell_mm;
    s.solid_fraction = cubic_solid_fraction(type, p.strut_ratio);
  } else {
    s.cell_mm = s.pore_mm / tpms_pore_fraction;
    s.strut_mm = s.cell_mm * tpms_strut_fraction;
    s.solid_fraction = tpms_solid_fraction(type, p.level);
  }
  return s;
}

}  // namespace fgs::geometry
