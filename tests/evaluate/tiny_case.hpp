#pragma once
// The tiny coupled case of the evaluate tests: a Ø10 × 6 mm scaffold (uniform 1 mm pores, 2 mm cells)
// in the project's defect file shrunk to a few millimetres.
#include "defect/defect_spec.hpp"
#include "evaluate/scaffold_case.hpp"
#include "geometry/design.hpp"
#include "io/defect_io.hpp"

namespace fgs::test {

// The project's defect file (its materials and load sense), shrunk to a few millimetres.
inline defect::DefectSpec tiny_defect() {
  defect::DefectSpec s = io::load_defect(FGS_SOURCE_DIR "/designs/defects/ovine_femur_30mm.toml");
  s.bone_outer_diameter_mm = 10.0;
  s.bone_inner_diameter_mm = 6.0;
  s.distal_segment_mm = 4.0;
  s.proximal_segment_mm = 4.0;
  s.defect_length_mm = 6.0;
  s.scaffold_diameter_mm = 10.0;
  s.scaffold_height_mm = 6.0;
  s.callus_thickness_mm = 1.0;
  s.callus_overlap_mm = 2.0;
  s.plate.width_mm = 4.0;
  s.plate.thickness_mm = 2.0;
  s.plate.length_mm = 12.0;
  s.plate.gap_mm = 0.5;
  s.screws.count_per_segment = 1;
  s.screws.diameter_mm = 1.5;
  s.screws.positions_mm = {2.0};
  s.load.axial_N = 300.0;
  s.load.moment_Nmm = 1000.0;
  s.mesh.fe_factor = 10;
  return s;
}

inline geometry::Design tiny_design() {
  geometry::Design d;
  d.name = "tiny";
  d.envelope.diameter_mm = 10.0;
  d.envelope.height_mm = 6.0;
  d.profile.family = geometry::ProfileFamily::kUniform;
  d.profile.pore_mm = 1.0;
  d.lattice.cell_mm = 2.0;
  return d;
}

inline const evaluate::ScaffoldCase& tiny_case() {
  static const evaluate::ScaffoldCase c = evaluate::build_case(tiny_design(), tiny_defect());
  return c;
}

}  // namespace fgs::test
