#include "geometry/lattice.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry/local_model.hpp"

namespace fgs::geometry {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;
constexpr int kTableSize = 8193;

double gyroid_f(double x, double y, double z) {
  return std::sin(x) * std::cos(y) + std::sin(y) * std::cos(z) + std::sin(z) * std::cos(x);
}

/// Distance from c along unit direction d to the first point where the gyroid function drops to t.
double ray_to_surface(const double* c, const double* d, double t) {
  const double step = 0.05, s_max = 2.0 * M_PI;
  double s0 = 0.0;
  while (s0 < s_max) {
    const double s1 = s0 + step;
    if (gyroid_f(c[0] + s1 * d[0], c[1] + s1 * d[1], c[2] + s1 * d[2]) <= t) {
      double lo = s0, hi = s1;
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (gyroid_f(c[0] + mid * d[0], c[1] + mid * d[1], c[2] + mid * d[2]) <= t) hi = mid;
        else lo = mid;
      }
      return 0.5 * (lo + hi);
    }
    s0 = s1;
  }
  return s_max;
}

/// Radius (in radians of the phase, one cell = 2 pi) of the largest sphere centred on a gyroid void
/// room centre (pi/4, pi/4, pi/4), where the function takes its maximum 1.5, that stays in F > t.
double gyroid_room_radius(double t) {
  if (t >= 1.5) return 0.0;
  const double c[3] = {M_PI / 4, M_PI / 4, M_PI / 4};
  const int n = 400;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  double best = 1e300, best_theta = 0.0, best_phi = 0.0;
  for (int i = 0; i < n; ++i) {
    const double zc = 1.0 - 2.0 * (i + 0.5) / n;
    const double theta = std::acos(zc), phi = golden * i;
    const double d[3] = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), zc};
    const double s = ray_to_surface(c, d, t);
    if (s < best) { best = s; best_theta = theta; best_phi = phi; }
  }
  // Local refinement of the closest direction (pattern search on the two angles).
  for (double delta = 0.08; delta > 1e-5; delta *= 0.5) {
    bool improved = true;
    while (improved) {
      improved = false;
      const double cand[4][2] = {{delta, 0}, {-delta, 0}, {0, delta}, {0, -delta}};
      for (const auto& dd : cand) {
        const double th = best_theta + dd[0], ph = best_phi + dd[1];
        const double d[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
        const double s = ray_to_surface(c, d, t);
        if (s < best - 1e-13) { best = s; best_theta = th; best_phi = ph; improved = true; }
      }
    }
  }
  return best;
}

double interp(const std::vector<double>& table, double x0, double x1, double x) {
  const double f = (x - x0) / (x1 - x0) * double(table.size() - 1);
  if (f <= 0.0) return table.front() + f * (table[1] - table.front());
  const std::size_t i = std::min(std::size_t(f), table.size() - 2);
  const double w = f - double(i);
  return (1.0 - w) * table[i] + w * table[i + 1];
}

bool is_cubic(LatticeType t) { return t == LatticeType::kCubicSquare || t == LatticeType::kCubicRound; }

/// Solid test in lattice coordinates u [cells]; `param` is the strut half-width over the cell
/// (cubic) or the level (TPMS).
inline bool solid_lattice(LatticeType type, double ux, double uy, double uz, double param) {
  switch (type) {
    case LatticeType::kCubicSquare: {
      const double fx = std::abs(ux - std::floor(ux + 0.5)), fy = std::abs(uy - std::floor(uy + 0.5)),
                   fz = std::abs(uz - std::floor(uz + 0.5));
      const bool bx = fx < param, by = fy < param, bz = fz < param;
      return (bx && by) || (by && bz) || (bx && bz);
    }
    case LatticeType::kCubicRound: {
      const double fx = ux - std::floor(ux + 0.5), fy = uy - std::floor(uy + 0.5),
                   fz = uz - std::floor(uz + 0.5);
      const double r2 = param * param;
      return fx * fx + fy * fy < r2 || fy * fy + fz * fz < r2 || fx * fx + fz * fz < r2;
    }
    case LatticeType::kGyroid:
      return gyroid_f(kTwoPi * ux, kTwoPi * uy, kTwoPi * uz) < param;
    case LatticeType::kSchwarzP:
      return std::cos(kTwoPi * ux) + std::cos(kTwoPi * uy) + std::cos(kTwoPi * uz) < param;
  }
  return false;
}

/// Evaluates the field of a prepared design point by point.
struct FieldEval {
  const SolvedDesign& s;
  const Design& d;
  double R, Ri, H, scale, cell, cfrac;
  bool cubic;

  explicit FieldEval(const SolvedDesign& sd)
      : s(sd), d(sd.design), R(0.5 * d.envelope.diameter_mm), Ri(0.5 * d.envelope.inner_diameter_mm),
        H(d.envelope.height_mm), scale(d.profile.scale), cell(d.lattice.cell_mm), cfrac(0.0),
        cubic(is_cubic(d.lattice.type)) {
    cfrac = cubic ? 1.0 - d.lattice.strut_ratio : s.tpms_pore_fraction;
  }

  double axial_part(double z) const {
    if (d.profile.family != ProfileFamily::kAxial && d.profile.family != ProfileFamily::kAxialRadial)
      return 1.0;
    return profile_value(d.profile.axial, axial_coordinate(d, z), d.profile.axial.start, d.profile.axial.end);
  }
  double radial_part(double r) const {
    if (d.profile.family != ProfileFamily::kRadial && d.profile.family != ProfileFamily::kAxialRadial)
      return 1.0;
    return interp(s.radial_table, Ri, R, std::clamp(r, Ri, R));
  }
  /// Solid at (x, y, z) given r and the slice's axial profile factor.
  bool solid(double x, double y, double z, double r, double axial) const {
    const double base = d.profile.family == ProfileFamily::kUniform ? d.profile.pore_mm : 1.0;
    const double pore = scale * base * axial * radial_part(r);
    const LatticeType type = d.lattice.type;
    if (d.lattice.grading == Grading::kStrut) {
      const double ux = x / cell, uy = y / cell, uz = (z - 0.5 * H) / cell;
      const double param = cubic                           ? 0.5 * (cell - pore) / cell
                           : type == LatticeType::kSchwarzP ? std::cos(M_PI * pore / cell)
                                                            : gyroid_level_from_pore_fraction(pore / cell);
      return solid_lattice(type, ux, uy, uz, param);
    }
    const double param = cubic ? 0.5 * d.lattice.strut_ratio : d.lattice.level;
    const double a = pore / cfrac;
    double ux, uy, uz;
    if (d.profile.family == ProfileFamily::kRadial) {
      const double rho_over_r = r > 1e-9 ? interp(s.phase_r, 0.0, R, std::min(r, R)) / r
                                         : 1.0 / a;
      ux = x * rho_over_r;
      uy = y * rho_over_r;
      uz = (z - 0.5 * H) / a;
    } else {
      ux = x / a;
      uy = y / a;
      uz = interp(s.phase_z, 0.0, H, std::clamp(z, 0.0, H));
    }
    return solid_lattice(type, ux, uy, uz, param);
  }
  /// The axial lattice coordinate u_z of solid() at radius r and height z (same expressions).
  double axial_phase(double r, double z) const {
    if (d.lattice.grading == Grading::kStrut) return (z - 0.5 * H) / cell;
    if (d.profile.family == ProfileFamily::kRadial) {
      const double a = scale * axial_part(z) * radial_part(r) / cfrac;  // solid()'s cell size
      return (z - 0.5 * H) / a;
    }
    return interp(s.phase_z, 0.0, H, std::clamp(z, 0.0, H));
  }
};

struct GyroidTable {
  std::vector<double> levels, fractions;
  GyroidTable() {
    for (int i = 0; i <= 96; ++i) {
      const double t = -1.2 + 0.025 * i;
      levels.push_back(t);
      fractions.push_back(2.0 * gyroid_room_radius(t) / kTwoPi);
    }
  }
};
const GyroidTable& gyroid_table() {
  static const GyroidTable table;
  return table;
}

}  // namespace

const std::vector<double>& gyroid_table_levels() { return gyroid_table().levels; }
const std::vector<double>& gyroid_table_pore_fractions() { return gyroid_table().fractions; }

double pore_fraction(LatticeType type, double v) {
  switch (type) {
    case LatticeType::kCubicSquare:
    case LatticeType::kCubicRound: return 1.0 - v;
    case LatticeType::kSchwarzP: return std::acos(std::clamp(v, -1.0, 1.0)) / M_PI;
    case LatticeType::kGyroid: return 2.0 * gyroid_room_radius(v) / kTwoPi;
  }
  return 0.0;
}

double strut_fraction(LatticeType type, double v) {
  switch (type) {
    case LatticeType::kCubicSquare:
    case LatticeType::kCubicRound: return v;
    case LatticeType::kSchwarzP: return std::acos(std::clamp(-v, -1.0, 1.0)) / M_PI;
    case LatticeType::kGyroid: return pore_fraction(type, -v);
  }
  return 0.0;
}

SolvedDesign prepare(const Design& design) {
  if (auto v = validate(design); !v.ok())
    throw std::invalid_argument("invalid design: " + v.key + " = " + v.value + ": " + v.rule);
  SolvedDesign s;
  s.design = design;
  const Design& d = s.design;
  const double R = 0.5 * d.envelope.diameter_mm, Ri = 0.5 * d.envelope.inner_diameter_mm;
  const double H = d.envelope.height_mm;
  const bool cubic = is_cubic(d.lattice.type);
  if (!cubic && d.lattice.grading == Grading::kCell) {
    s.tpms_pore_fraction = pore_fraction(d.lattice.type, d.lattice.level);
    s.tpms_strut_fraction = strut_fraction(d.lattice.type, d.lattice.level);
  }
  s.radial_table.resize(kTableSize);
  for (int i = 0; i < kTableSize; ++i) {
    const double sr = double(i) / (kTableSize - 1);
    const auto& rp = d.profile.radial;
    s.radial_table[i] = profile_value(rp, sr, rp.start, rp.end);
  }
  if (d.lattice.grading == Grading::kCell) {
    const Params<double> p = params_of<double>(d);
    auto cell_at = [&](double r, double z) {
      return local_state(d, p, r, z, s.tpms_pore_fraction, s.tpms_strut_fraction).cell_mm;
    };
    // Cumulative phase by the trapezoid rule on a fine table (piecewise profiles are continuous).
    s.phase_z.assign(kTableSize, 0.0);
    const double dz = H / (kTableSize - 1);
    for (int i = 1; i < kTableSize; ++i) {
      const double z0 = (i - 1) * dz, z1 = i * dz, zm = 0.5 * (z0 + z1);
      // Simpson on each interval.
      s.phase_z[i] = s.phase_z[i - 1] +
                     dz / 6.0 * (1.0 / cell_at(Ri, z0) + 4.0 / cell_at(Ri, zm) + 1.0 / cell_at(Ri, z1));
    }
    const double mid = interp(s.phase_z, 0.0, H, 0.5 * H);
    for (double& v : s.phase_z) v -= mid;
    s.phase_r.assign(kTableSize, 0.0);
    const double dr = R / (kTableSize - 1);
    for (int i = 1; i < kTableSize; ++i) {
      const double r0 = (i - 1) * dr, r1 = i * dr, rm = 0.5 * (r0 + r1);
      s.phase_r[i] = s.phase_r[i - 1] + dr / 6.0 *
                                            (1.0 / cell_at(r0, 0.5 * H) + 4.0 / cell_at(rm, 0.5 * H) +
                                             1.0 / cell_at(r1, 0.5 * H));
    }
  }
  return s;
}

double pore_size(const Design& design, double r_mm, double z_mm) {
  return pore_at(design, params_of<double>(design), r_mm, z_mm);
}

LatticeExtremes extremes(const SolvedDesign& solved, int n) {
  const Design& d = solved.design;
  const Params<double> p = params_of<double>(d);
  const double R = 0.5 * d.envelope.diameter_mm, Ri = 0.5 * d.envelope.inner_diameter_mm;
  const double H = d.envelope.height_mm;
  LatticeExtremes e;
  e.min_pore_mm = e.min_strut_mm = e.min_cell_mm = 1e300;
  e.max_pore_mm = e.max_strut_mm = e.max_cell_mm = -1e300;
  n = std::max(n, 3);
  for (int a = 0; a < n; ++a) {
    const double r = Ri + (R - Ri) * a / (n - 1);
    for (int b = 0; b < n; ++b) {
      const double z = H * b / (n - 1);
      const auto st = local_state(d, p, r, z, solved.tpms_pore_fraction, solved.tpms_strut_fraction);
      e.min_pore_mm = std::min(e.min_pore_mm, st.pore_mm);
      e.max_pore_mm = std::max(e.max_pore_mm, st.pore_mm);
      e.min_strut_mm = std::min(e.min_strut_mm, st.strut_mm);
      e.max_strut_mm = std::max(e.max_strut_mm, st.strut_mm);
      e.min_cell_mm = std::min(e.min_cell_mm, st.cell_mm);
      e.max_cell_mm = std::max(e.max_cell_mm, st.cell_mm);
    }
  }
  // Cell count: midpoint rule in r (weight 2 pi r) and z.
  const int m = 400;
  double count = 0.0;
  for (int a = 0; a < m; ++a) {
    const double r = Ri + (R - Ri) * (a + 0.5) / m;
    for (int b = 0; b < m; ++b) {
      const double z = H * (b + 0.5) / m;
      const double cell = local_state(d, p, r, z, solved.tpms_pore_fraction, solved.tpms_strut_fraction).cell_mm;
      count += 2.0 * M_PI * r / (cell * cell * cell);
    }
  }
  e.cell_count = count * (R - Ri) / m * H / m;
  return e;
}

bool solid_at(const SolvedDesign& solved, double x, double y, double z) {
  const FieldEval f(solved);
  return f.solid(x, y, z, std::hypot(x, y), f.axial_part(z));
}

double axial_phase(const SolvedDesign& solved, double r_mm, double z_mm) {
  return FieldEval(solved).axial_phase(r_mm, z_mm);
}

core::Grid3 scaffold_grid(const SolvedDesign& solved, double h_mm) {
  const auto& e = solved.design.envelope;
  core::Grid3 g;
  g.h = h_mm;
  g.nx = g.ny = int(std::ceil(e.diameter_mm / h_mm - 1e-9));
  g.nz = int(std::ceil(e.height_mm / h_mm - 1e-9));
  g.origin = {-0.5 * g.nx * h_mm, -0.5 * g.ny * h_mm, 0.0};
  return g;
}

void voxelize(const SolvedDesign& solved, const core::Grid3& grid, std::span<std::uint8_t> labels,
              std::array<double, 3> offset) {
  if (labels.size() != grid.size()) throw std::invalid_argument("voxelize: labels.size() != grid.size()");
  const FieldEval f(solved);
  const double R2 = f.R * f.R, Ri2 = f.Ri * f.Ri;
  const auto scaffold = std::uint8_t(core::Label::kScaffold), pore = std::uint8_t(core::Label::kPore);
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < grid.nz; ++k) {
    const double z = grid.origin[2] + (k + 0.5) * grid.h - offset[2];
    if (z < 0.0 || z > f.H) continue;
    const double axial = f.axial_part(z);
    for (int j = 0; j < grid.ny; ++j) {
      const double y = grid.origin[1] + (j + 0.5) * grid.h - offset[1];
      if (y * y > R2) continue;
      std::uint8_t* row = labels.data() + grid.index(0, j, k);
      for (int i = 0; i < grid.nx; ++i) {
        const double x = grid.origin[0] + (i + 0.5) * grid.h - offset[0];
        const double r2 = x * x + y * y;
        if (r2 > R2 || r2 < Ri2) continue;
        row[i] = f.solid(x, y, z, std::sqrt(r2), axial) ? scaffold : pore;
      }
    }
  }
}

VoxelCounts count_labels(std::span<const std::uint8_t> labels) {
  VoxelCounts c;
  for (std::uint8_t v : labels) {
    c.scaffold += v == std::uint8_t(core::Label::kScaffold);
    c.pore += v == std::uint8_t(core::Label::kPore);
  }
  return c;
}

}  // namespace fgs::geometry
