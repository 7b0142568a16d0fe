#pragma once
/// Design files (TOML, schema_version = 1): strict reading into geometry::Design and writing back.
///
///   schema_version = 1
///   name = "axial_type1"            description = "..." (optional)
///   [envelope]  diameter_mm, height_mm, inner_diameter_mm (optional, 0 = solid cylinder)
///   [lattice]   type = cubic_square | cubic_round | gyroid | schwarz_p,  grading = strut | cell,
///               cell_mm (grading = strut) | strut_ratio (cell, cubic) | level (cell, TPMS)
///   [profile]   family = uniform | axial | radial | axial_radial, scale (optional, 1),
///               pore_mm (uniform)
///   [profile.axial]   mode = symmetric | monotone, shape = linear | cosine | power | piecewise,
///                     pore_start_mm, pore_end_mm, exponent (power), s + pore_mm arrays (piecewise)
///   [profile.radial]  shape, pore_start_mm / pore_end_mm (radial) or factor_start / factor_end
///                     (axial_radial), exponent, s + pore_mm / factor arrays (piecewise)
///   [closure]   variable = cell_size | strut_ratio | level | pore_scale | pore_start | pore_end,
///               target_porosity (0.45), min_pore_mm (0.3), min_strut_mm (0.3), model_offset (0;
///               written into solved designs by the voxel check of porosity::close)
#include <string>

#include "geometry/design.hpp"
#include "io/strict_toml.hpp"

namespace fgs::io {

/// Read and validate a design file; any problem throws one core::InputError naming file, key, value
/// and rule (unknown keys included).
geometry::Design load_design(const std::string& path);
/// The same from TOML text; `name` is the file name used in messages.
geometry::Design parse_design(const std::string& text, const std::string& name);
/// Read a design from a table of an open strict document (e.g. inside a study file); the caller
/// calls finish(). Validates.
geometry::Design read_design(const StrictTable& root);

/// TOML text of a design (all values at round-trip precision): parse_design(design_to_toml(d))
/// reproduces d exactly.
std::string design_to_toml(const geometry::Design& design);

}  // namespace fgs::io
