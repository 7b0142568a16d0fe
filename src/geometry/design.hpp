#pragma once
/// A graded scaffold design as plain data: envelope, pore-size profile p(r, z), lattice and the porosity
/// closure. Lengths in mm. Scaffold frame: cylinder axis along z, centred on x = y = 0, z from 0 to
/// height. Validation lives in validate(), so designs can be built programmatically (search) or read
/// from TOML (io::load_design) and checked the same way.
#include <string>
#include <vector>

#include "core/violation.hpp"

namespace fgs::geometry {

/// Lattice families, each an implicit field in "lattice coordinates" u (one unit = one local cell).
/// Pore size definitions (what p(r, z) means for each):
///  - kCubicSquare: struts of square section (side t) along x, y, z through the cell corners;
///    pore = window width a - t.
///  - kCubicRound: round struts of diameter d; pore = window width a - d.
///  - kGyroid: solid where sin X cos Y + sin Y cos Z + sin Z cos X < level (X = 2 pi u_x, ...);
///    pore = diameter of the largest sphere inscribed in a void room (numerical, pore_fraction()).
///  - kSchwarzP: solid where cos X + cos Y + cos Z < level; pore = width of the window (throat)
///    between rooms along a cell axis, a * acos(level) / pi. Strut (solid throat) = a - pore.
enum class LatticeType { kCubicSquare, kCubicRound, kGyroid, kSchwarzP };

/// How the pore size is graded.
///  - kStrut: fixed cell size; the local strut thickness (cubic) or level (TPMS: Schwarz-P from the
///    window width, gyroid from the tabulated inscribed sphere) follows p(r, z), so local porosity
///    varies with p.
///  - kCell: fixed strut ratio / level; the local cell size follows p(r, z) through the integrated
///    phase (u_z = integral dz / a(z); radially u = x * integral dr / a(r) / r), so cells are not
///    distorted along the gradient and local porosity is constant.
enum class Grading { kStrut, kCell };

/// Families of the pore-size profile p(r, z).
enum class ProfileFamily { kUniform, kAxial, kRadial, kAxialRadial };
/// Axial coordinate: kSymmetric s = 1 - |2 z / H - 1| (0 at both ends, 1 at mid-height);
/// kMonotone s = z / H (0 at the bottom, 1 at the top).
enum class AxialMode { kSymmetric, kMonotone };
/// Blend g(s) from start (s = 0) to end (s = 1): linear s, cosine (1 - cos pi s) / 2, power s^n,
/// or piecewise-linear control points.
enum class Shape { kLinear, kCosine, kPower, kPiecewise };

/// The variable that the porosity closure solves (its value in the design is the initial guess).
///  - kCellSize: lattice.cell_mm (kStrut grading).
///  - kStrutRatio: lattice.strut_ratio (kCell grading; cubic).
///  - kLevel: lattice.level (kCell grading; gyroid or Schwarz-P).
///  - kPoreScale: profile.scale, a factor on the whole profile (kStrut grading).
///  - kPoreStart / kPoreEnd: the start / end value of the graded profile (axial profile for the
///    axial and axial_radial families, radial profile for the radial family; kStrut grading;
///    not for piecewise shapes).
enum class ClosureVariable { kCellSize, kStrutRatio, kLevel, kPoreScale, kPoreStart, kPoreEnd };

/// Cylinder envelope [mm]; inner_diameter_mm > 0 makes it hollow.
struct Envelope {
  double diameter_mm = 21.0;
  double height_mm = 30.0;
  double inner_diameter_mm = 0.0;
};

/// One-dimensional profile value(s) for s in [0, 1].
struct Profile1D {
  Shape shape = Shape::kLinear;
  double start = 1.0;      ///< value at s = 0 (pore [mm], or a factor for the radial part of axial_radial)
  double end = 1.0;        ///< value at s = 1
  double exponent = 2.0;   ///< kPower only, > 0
  std::vector<double> s;       ///< kPiecewise: control coordinates, 0 = s[0] < ... < s[n-1] = 1
  std::vector<double> values;  ///< kPiecewise: values at s (same length, >= 2)
};

/// Pore-size profile p(r, z) [mm]:
///  kUniform: scale * pore_mm;  kAxial: scale * axial(s_z);  kRadial: scale * radial(s_r) with
///  s_r = (r - r_inner) / (R - r_inner) (0 at the inner wall or axis, 1 at the outer surface);
///  kAxialRadial: scale * axial(s_z) * radial(s_r), the radial part a dimensionless factor.
struct Profile {
  ProfileFamily family = ProfileFamily::kUniform;
  double pore_mm = 1.6;  ///< kUniform only
  double scale = 1.0;    ///< factor on the whole profile (closure variable kPoreScale)
  AxialMode axial_mode = AxialMode::kSymmetric;
  Profile1D axial;
  Profile1D radial;
};

/// Lattice parameters.
struct Lattice {
  LatticeType type = LatticeType::kCubicSquare;
  Grading grading = Grading::kStrut;
  double cell_mm = 3.4;       ///< cell size a [mm] (kStrut grading)
  double strut_ratio = 0.53;  ///< strut side (square) or diameter (round) over cell size (kCell, cubic)
  double level = 0.15;        ///< TPMS level (kCell grading)
};

/// The porosity closure: target and manufacturing / biological limits.
struct Closure {
  ClosureVariable variable = ClosureVariable::kCellSize;
  double target_porosity = 0.45;  ///< void fraction of the envelope, in (0, 1)
  double min_pore_mm = 0.3;       ///< smallest admissible pore anywhere [mm]
  double min_strut_mm = 0.3;      ///< thinnest admissible strut / wall anywhere [mm]
  /// Offset added to the smooth model's target by the voxel check (porosity::ClosureOptions::
  /// voxel_mm): the model is solved to target_porosity + model_offset so that the voxelised
  /// porosity meets the target. 0 unless a solved design records it; |offset| <= 0.05.
  double model_offset = 0.0;
};

/// A complete design.
struct Design {
  std::string name = "design";
  std::string description;
  Envelope envelope;
  Profile profile;
  Lattice lattice;
  Closure closure;
};

/// The first rule a design breaks (empty when valid; keys are the design-file keys, e.g.
/// "lattice.cell_mm"), in the project's one validation convention.
core::Violation validate(const Design& design);

/// Names used in design files.
/// Canonical text of every field that shapes the scaffold (not the name or description), for cache
/// keys: equal fingerprints mean equal geometry inputs.
std::string fingerprint(const Design& design);

const char* to_string(LatticeType v);
const char* to_string(Grading v);
const char* to_string(ProfileFamily v);
const char* to_string(AxialMode v);
const char* to_string(Shape v);
const char* to_string(ClosureVariable v);
/// Allowed names, in enum order.
std::vector<std::string> names_lattice_type();
std::vector<std::string> names_grading();
std::vector<std::string> names_profile_family();
std::vector<std::string> names_axial_mode();
std::vector<std::string> names_shape();
std::vector<std::string> names_closure_variable();

}  // namespace fgs::geometry
