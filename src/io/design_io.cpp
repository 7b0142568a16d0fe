#include "io/design_io.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace fgs::io {

using namespace fgs::geometry;

namespace {

template <class E>
E enum_of(const std::string& s, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == s) return E(i);
  return E(0);
}

void reject_if(const StrictTable& t, const std::string& key, const std::string& rule) {
  if (t.has(key)) t.fail(key, "", rule);
}

Profile1D read_profile1d(const StrictTable& t, bool pores, bool axial_mode_key, AxialMode* mode) {
  Profile1D p;
  if (axial_mode_key) *mode = enum_of<AxialMode>(t.string_or("mode", "symmetric", names_axial_mode()), names_axial_mode());
  p.shape = enum_of<Shape>(t.string("shape", names_shape()), names_shape());
  const std::string start = pores ? "pore_start_mm" : "factor_start";
  const std::string end = pores ? "pore_end_mm" : "factor_end";
  const std::string arr = pores ? "pore_mm" : "factor";
  if (p.shape == Shape::kPiecewise) {
    reject_if(t, start, "not used with shape = \"piecewise\" (give s and " + arr + ")");
    reject_if(t, end, "not used with shape = \"piecewise\" (give s and " + arr + ")");
    // Any length here; geometry::validate owns the count rule.
    p.s = t.numbers("s", 0, std::numeric_limits<std::size_t>::max());
    p.values = t.numbers(arr, 0, std::numeric_limits<std::size_t>::max());
    p.start = p.values.empty() ? 0.0 : p.values.front();
    p.end = p.values.empty() ? 0.0 : p.values.back();
  } else {
    reject_if(t, "s", "only used with shape = \"piecewise\"");
    reject_if(t, arr, "only used with shape = \"piecewise\"");
    p.start = t.number(start);
    p.end = t.number(end);
  }
  if (p.shape == Shape::kPower) p.exponent = t.number("exponent");
  else reject_if(t, "exponent", "only used with shape = \"power\"");
  return p;
}

}  // namespace

Design read_design(const StrictTable& root) {
  Design d;
  d.name = root.string_or("name", "design");
  // The name becomes file names in run folders (<name>.stl): it must not reach outside them.
  const bool safe = !d.name.empty() && d.name.size() <= 120 && d.name != "." && d.name != ".." &&
                    std::none_of(d.name.begin(), d.name.end(), [](char c) {
                      return c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
                    });
  if (!safe)
    root.fail("name", "\"" + d.name + "\"",
              "must be a file name: 1 to 120 characters, no '/', '\\' or control characters, not \".\" or \"..\"");
  d.description = root.string_or("description", "");

  const StrictTable env = root.table("envelope");
  d.envelope.diameter_mm = env.number("diameter_mm");
  d.envelope.height_mm = env.number("height_mm");
  d.envelope.inner_diameter_mm = env.number_or("inner_diameter_mm", d.envelope.inner_diameter_mm);

  const StrictTable lat = root.table("lattice");
  d.lattice.type = enum_of<LatticeType>(lat.string("type", names_lattice_type()), names_lattice_type());
  d.lattice.grading = enum_of<Grading>(lat.string("grading", names_grading()), names_grading());
  const bool cubic = d.lattice.type == LatticeType::kCubicSquare || d.lattice.type == LatticeType::kCubicRound;
  if (d.lattice.grading == Grading::kStrut) {
    d.lattice.cell_mm = lat.number("cell_mm");
    reject_if(lat, "strut_ratio", "only used with grading = \"cell\"");
    reject_if(lat, "level", "only used with grading = \"cell\"");
  } else {
    reject_if(lat, "cell_mm", "only used with grading = \"strut\" (the cell size follows the profile)");
    if (cubic) {
      d.lattice.strut_ratio = lat.number("strut_ratio");
      reject_if(lat, "level", "only used with the gyroid and Schwarz-P lattices");
    } else {
      d.lattice.level = lat.number("level");
      reject_if(lat, "strut_ratio", "only used with the cubic lattices");
    }
  }

  const StrictTable prof = root.table("profile");
  d.profile.family = enum_of<ProfileFamily>(prof.string("family", names_profile_family()), names_profile_family());
  d.profile.scale = prof.number_or("scale", d.profile.scale);
  const auto fam = d.profile.family;
  if (fam == ProfileFamily::kUniform) d.profile.pore_mm = prof.number("pore_mm");
  else reject_if(prof, "pore_mm", "only used with family = \"uniform\"");
  const bool axial = fam == ProfileFamily::kAxial || fam == ProfileFamily::kAxialRadial;
  const bool radial = fam == ProfileFamily::kRadial || fam == ProfileFamily::kAxialRadial;
  if (axial) d.profile.axial = read_profile1d(prof.table("axial"), true, true, &d.profile.axial_mode);
  else reject_if(prof, "axial", "only used with family = \"axial\" or \"axial_radial\"");
  if (radial) d.profile.radial = read_profile1d(prof.table("radial"), fam == ProfileFamily::kRadial, false, nullptr);
  else reject_if(prof, "radial", "only used with family = \"radial\" or \"axial_radial\"");

  const StrictTable clo = root.table("closure");
  d.closure.variable = enum_of<ClosureVariable>(clo.string("variable", names_closure_variable()), names_closure_variable());
  d.closure.target_porosity = clo.number_or("target_porosity", d.closure.target_porosity);
  d.closure.min_pore_mm = clo.number_or("min_pore_mm", d.closure.min_pore_mm);
  d.closure.min_strut_mm = clo.number_or("min_strut_mm", d.closure.min_strut_mm);
  d.closure.model_offset = clo.number_or("model_offset", d.closure.model_offset);

  // Defaults and rules are geometry::Design's and geometry::validate's; the reader checks types.
  if (const auto v = validate(d); !v.ok()) root.fail(v.key, v.value, v.rule);
  return d;
}

Design parse_design(const std::string& text, const std::string& name) {
  const StrictDocument doc = StrictDocument::from_string(text, name);
  doc.require_schema(1);
  Design d = read_design(doc.root());
  doc.finish();
  return d;
}

Design load_design(const std::string& path) {
  const StrictDocument doc = StrictDocument::from_file(path);
  doc.require_schema(1);
  Design d = read_design(doc.root());
  doc.finish();
  return d;
}

namespace {

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') { out += '\\'; out += c; }
    else if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {  // TOML takes neither raw
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += c;
  }
  return out + "\"";
}

std::string num(double v) {
  std::string s = format_number(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep it a float
  return s;
}

std::string array(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

void write_profile1d(std::ostringstream& out, const Profile1D& p, bool pores) {
  out << "shape = " << quote(to_string(p.shape)) << "\n";
  if (p.shape == Shape::kPiecewise) {
    out << "s = " << array(p.s) << "\n";
    out << (pores ? "pore_mm = " : "factor = ") << array(p.values) << "\n";
  } else {
    out << (pores ? "pore_start_mm = " : "factor_start = ") << num(p.start) << "\n";
    out << (pores ? "pore_end_mm = " : "factor_end = ") << num(p.end) << "\n";
  }
  if (p.shape == Shape::kPower) out << "exponent = " << num(p.exponent) << "\n";
}

}  // namespace

std::string design_to_toml(const Design& d) {
  std::ostringstream out;
  out << "schema_version = 1\n";
  out << "name = " << quote(d.name) << "\n";
  if (!d.description.empty()) out << "description = " << quote(d.description) << "\n";
  out << "\n[envelope]\n";
  out << "diameter_mm = " << num(d.envelope.diameter_mm) << "\n";
  out << "height_mm = " << num(d.envelope.height_mm) << "\n";
  if (d.envelope.inner_diameter_mm != 0.0) out << "inner_diameter_mm = " << num(d.envelope.inner_diameter_mm) << "\n";
  out << "\n[lattice]\n";
  out << "type = " << quote(to_string(d.lattice.type)) << "\n";
  out << "grading = " << quote(to_string(d.lattice.grading)) << "\n";
  const bool cubic = d.lattice.type == LatticeType::kCubicSquare || d.lattice.type == LatticeType::kCubicRound;
  if (d.lattice.grading == Grading::kStrut) out << "cell_mm = " << num(d.lattice.cell_mm) << "\n";
  else if (cubic) out << "strut_ratio = " << num(d.lattice.strut_ratio) << "\n";
  else out << "level = " << num(d.lattice.level) << "\n";
  out << "\n[profile]\n";
  out << "family = " << quote(to_string(d.profile.family)) << "\n";
  if (d.profile.scale != 1.0) out << "scale = " << num(d.profile.scale) << "\n";
  const auto fam = d.profile.family;
  if (fam == ProfileFamily::kUniform) out << "pore_mm = " << num(d.profile.pore_mm) << "\n";
  if (fam == ProfileFamily::kAxial || fam == ProfileFamily::kAxialRadial) {
    out << "\n[profile.axial]\n";
    out << "mode = " << quote(to_string(d.profile.axial_mode)) << "\n";
    write_profile1d(out, d.profile.axial, true);
  }
  if (fam == ProfileFamily::kRadial || fam == ProfileFamily::kAxialRadial) {
    out << "\n[profile.radial]\n";
    write_profile1d(out, d.profile.radial, fam == ProfileFamily::kRadial);
  }
  out << "\n[closure]\n";
  out << "variable = " << quote(to_string(d.closure.variable)) << "\n";
  out << "target_porosity = " << num(d.closure.target_porosity) << "\n";
  out << "min_pore_mm = " << num(d.closure.min_pore_mm) << "\n";
  out << "min_strut_mm = " << num(d.closure.min_strut_mm) << "\n";
  if (d.closure.model_offset != 0.0)
    out << "model_offset = " << num(d.closure.model_offset) << "  # set by the voxel check\n";
  return out.str();
}

}  // namespace fgs::io
