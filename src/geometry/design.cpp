#include "geometry/design.hpp"

#include <cmath>

#include "core/fingerprint.hpp"
#include "core/format.hpp"

namespace fgs::geometry {

namespace {

using core::format_number;

// Control points of a piecewise profile: 2 at least; at most enough for any measured gradient.
constexpr std::size_t kMaxControlPoints = 1000;

core::Violation check_profile1d(const Profile1D& p, const std::string& key, bool pores) {
  const std::string unit = pores ? "_mm" : "";
  const std::string what = pores ? "pore_" : "factor_";
  if (p.shape == Shape::kPiecewise) {
    if (p.s.size() < 2 || p.s.size() > kMaxControlPoints)
      return {key + ".s", std::to_string(p.s.size()) + " entries",
              "must have between 2 and " + std::to_string(kMaxControlPoints) + " entries"};
    if (p.values.size() != p.s.size())
      return {key + (pores ? ".pore_mm" : ".factor"), std::to_string(p.values.size()) + " values",
              "must have as many values as s (" + std::to_string(p.s.size()) + ")"};
    if (p.s.front() != 0.0 || p.s.back() != 1.0)
      return {key + ".s", format_number(p.s.front()) + " .. " + format_number(p.s.back()), "must start at 0 and end at 1"};
    for (std::size_t i = 1; i < p.s.size(); ++i)
      if (!(p.s[i] > p.s[i - 1])) return {key + ".s", format_number(p.s[i]), "must be strictly increasing"};
    for (double v : p.values)
      if (!(v > 0.0) || !std::isfinite(v)) return {key + (pores ? ".pore_mm" : ".factor"), format_number(v), "must be > 0"};
    return {};
  }
  if (!(p.start > 0.0) || !std::isfinite(p.start)) return {key + "." + what + "start" + unit, format_number(p.start), "must be > 0"};
  if (!(p.end > 0.0) || !std::isfinite(p.end)) return {key + "." + what + "end" + unit, format_number(p.end), "must be > 0"};
  if (p.shape == Shape::kPower && !(p.exponent > 0.0 && p.exponent <= 20.0))
    return {key + ".exponent", format_number(p.exponent), "must be in (0, 20]"};
  return {};
}

}  // namespace

core::Violation validate(const Design& d) {
  const auto& e = d.envelope;
  if (!(e.diameter_mm > 0.0 && e.diameter_mm <= 1000.0))
    return {"envelope.diameter_mm", format_number(e.diameter_mm), "must be in (0, 1000]"};
  if (!(e.height_mm > 0.0 && e.height_mm <= 1000.0))
    return {"envelope.height_mm", format_number(e.height_mm), "must be in (0, 1000]"};
  if (!(e.inner_diameter_mm >= 0.0 && e.inner_diameter_mm < e.diameter_mm))
    return {"envelope.inner_diameter_mm", format_number(e.inner_diameter_mm),
            "must be in [0, diameter_mm = " + format_number(e.diameter_mm) + ")"};

  const auto& p = d.profile;
  if (!(p.scale > 0.0 && p.scale <= 100.0)) return {"profile.scale", format_number(p.scale), "must be in (0, 100]"};
  const bool axial = p.family == ProfileFamily::kAxial || p.family == ProfileFamily::kAxialRadial;
  const bool radial = p.family == ProfileFamily::kRadial || p.family == ProfileFamily::kAxialRadial;
  if (p.family == ProfileFamily::kUniform && !(p.pore_mm > 0.0 && p.pore_mm <= 100.0))
    return {"profile.pore_mm", format_number(p.pore_mm), "must be in (0, 100]"};
  if (axial) {
    if (auto v = check_profile1d(p.axial, "profile.axial", true); !v.ok()) return v;
  }
  if (radial) {
    const bool pores = p.family == ProfileFamily::kRadial;
    if (auto v = check_profile1d(p.radial, "profile.radial", pores); !v.ok()) return v;
  }

  const auto& l = d.lattice;
  const bool cubic = l.type == LatticeType::kCubicSquare || l.type == LatticeType::kCubicRound;
  if (l.grading == Grading::kStrut) {
    if (!(l.cell_mm > 0.0 && l.cell_mm <= 100.0)) return {"lattice.cell_mm", format_number(l.cell_mm), "must be in (0, 100]"};
  } else {
    if (p.family == ProfileFamily::kAxialRadial)
      return {"lattice.grading", "\"cell\"",
              "graded cell size supports the uniform, axial and radial families (use \"strut\")"};
    if (cubic && !(l.strut_ratio > 0.0 && l.strut_ratio < 1.0))
      return {"lattice.strut_ratio", format_number(l.strut_ratio), "must be in (0, 1)"};
    if (l.type == LatticeType::kGyroid && !(l.level > -1.2 && l.level < 1.2))
      return {"lattice.level", format_number(l.level), "must be in (-1.2, 1.2) for the gyroid"};
    if (l.type == LatticeType::kSchwarzP && !(l.level > -1.0 && l.level < 1.0))
      return {"lattice.level", format_number(l.level), "must be in (-1, 1) for Schwarz-P (bicontinuous)"};
  }

  const auto& c = d.closure;
  if (!(c.target_porosity > 0.0 && c.target_porosity < 1.0))
    return {"closure.target_porosity", format_number(c.target_porosity), "must be in (0, 1)"};
  if (!(c.min_pore_mm >= 0.0 && c.min_pore_mm <= 100.0))
    return {"closure.min_pore_mm", format_number(c.min_pore_mm), "must be in [0, 100]"};
  if (!(c.min_strut_mm >= 0.0 && c.min_strut_mm <= 100.0))
    return {"closure.min_strut_mm", format_number(c.min_strut_mm), "must be in [0, 100]"};
  if (!(std::abs(c.model_offset) <= 0.05))
    return {"closure.model_offset", format_number(c.model_offset), "must be in [-0.05, 0.05]"};
  if (!(c.target_porosity + c.model_offset > 0.0 && c.target_porosity + c.model_offset < 1.0))
    return {"closure.model_offset", format_number(c.model_offset), "target_porosity + model_offset must be in (0, 1)"};
  const std::string var = std::string("\"") + to_string(c.variable) + "\"";
  switch (c.variable) {
    case ClosureVariable::kCellSize:
      if (l.grading != Grading::kStrut) return {"closure.variable", var, "needs lattice.grading = \"strut\""};
      break;
    case ClosureVariable::kStrutRatio:
      if (l.grading != Grading::kCell || !cubic)
        return {"closure.variable", var, "needs a cubic lattice with grading = \"cell\""};
      break;
    case ClosureVariable::kLevel:
      if (l.grading != Grading::kCell || cubic)
        return {"closure.variable", var, "needs a gyroid or Schwarz-P lattice with grading = \"cell\""};
      break;
    case ClosureVariable::kPoreScale:
      if (l.grading != Grading::kStrut) return {"closure.variable", var, "needs lattice.grading = \"strut\""};
      break;
    case ClosureVariable::kPoreStart:
    case ClosureVariable::kPoreEnd: {
      if (l.grading != Grading::kStrut) return {"closure.variable", var, "needs lattice.grading = \"strut\""};
      if (p.family == ProfileFamily::kUniform)
        return {"closure.variable", var, "needs a graded profile (use \"pore_scale\" or \"cell_size\")"};
      const Profile1D& prof = p.family == ProfileFamily::kRadial ? p.radial : p.axial;
      if (prof.shape == Shape::kPiecewise)
        return {"closure.variable", var, "not available for a piecewise profile (use \"pore_scale\")"};
      break;
    }
  }
  return {};
}

const char* to_string(LatticeType v) {
  switch (v) {
    case LatticeType::kCubicSquare: return "cubic_square";
    case LatticeType::kCubicRound: return "cubic_round";
    case LatticeType::kGyroid: return "gyroid";
    case LatticeType::kSchwarzP: return "schwarz_p";
  }
  return "?";
}
const char* to_string(Grading v) { return v == Grading::kStrut ? "strut" : "cell"; }
const char* to_string(ProfileFamily v) {
  switch (v) {
    case ProfileFamily::kUniform: return "uniform";
    case ProfileFamily::kAxial: return "axial";
    case ProfileFamily::kRadial: return "radial";
    case ProfileFamily::kAxialRadial: return "axial_radial";
  }
  return "?";
}
const char* to_string(AxialMode v) { return v == AxialMode::kSymmetric ? "symmetric" : "monotone"; }
const char* to_string(Shape v) {
  switch (v) {
    case Shape::kLinear: return "linear";
    case Shape::kCosine: return "cosine";
    case Shape::kPower: return "power";
    case Shape::kPiecewise: return "piecewise";
  }
  return "?";
}
const char* to_string(ClosureVariable v) {
  switch (v) {
    case ClosureVariable::kCellSize: return "cell_size";
    case ClosureVariable::kStrutRatio: return "strut_ratio";
    case ClosureVariable::kLevel: return "level";
    case ClosureVariable::kPoreScale: return "pore_scale";
    case ClosureVariable::kPoreStart: return "pore_start";
    case ClosureVariable::kPoreEnd: return "pore_end";
  }
  return "?";
}

std::vector<std::string> names_lattice_type() { return {"cubic_square", "cubic_round", "gyroid", "schwarz_p"}; }
std::vector<std::string> names_grading() { return {"strut", "cell"}; }
std::vector<std::string> names_profile_family() { return {"uniform", "axial", "radial", "axial_radial"}; }
std::vector<std::string> names_axial_mode() { return {"symmetric", "monotone"}; }
std::vector<std::string> names_shape() { return {"linear", "cosine", "power", "piecewise"}; }
std::vector<std::string> names_closure_variable() {
  return {"cell_size", "strut_ratio", "level", "pore_scale", "pore_start", "pore_end"};
}

std::string fingerprint(const Design& d) {
  core::Fingerprint f;
  auto profile_1d = [&f](const char* key, const Profile1D& p) {
    const std::string k = key;
    f.add(k + ".shape", to_string(p.shape)).add(k + ".start", p.start).add(k + ".end", p.end);
    f.add(k + ".exponent", p.exponent).add(k + ".s", p.s).add(k + ".values", p.values);
  };
  f.add("envelope.diameter_mm", d.envelope.diameter_mm)
      .add("envelope.height_mm", d.envelope.height_mm)
      .add("envelope.inner_diameter_mm", d.envelope.inner_diameter_mm);
  f.add("profile.family", to_string(d.profile.family))
      .add("profile.pore_mm", d.profile.pore_mm)
      .add("profile.scale", d.profile.scale)
      .add("profile.axial_mode", to_string(d.profile.axial_mode));
  profile_1d("profile.axial", d.profile.axial);
  profile_1d("profile.radial", d.profile.radial);
  f.add("lattice.type", to_string(d.lattice.type))
      .add("lattice.grading", to_string(d.lattice.grading))
      .add("lattice.cell_mm", d.lattice.cell_mm)
      .add("lattice.strut_ratio", d.lattice.strut_ratio)
      .add("lattice.level", d.lattice.level);
  f.add("closure.variable", to_string(d.closure.variable))
      .add("closure.target_porosity", d.closure.target_porosity)
      .add("closure.min_pore_mm", d.closure.min_pore_mm)
      .add("closure.min_strut_mm", d.closure.min_strut_mm)
      .add("closure.model_offset", d.closure.model_offset);
  return f.text();
}

}  // namespace fgs::geometry
