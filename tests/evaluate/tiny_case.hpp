#pragma once
// The tiny coupled case of the evaluate tests: a Ø10 × 6 mm scaffold (uniform 1 mm pores, 2 mm cells)
// in the project's defect file shrunk to a few millimetres.
#include "defect/defect_spec.hpp"
#include "evaluate/regeneration.hpp"
#include "evaluate/scaffold_case.hpp"
#include "fem/poroelastic.hpp"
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

// A 9-day run of the tiny case: 1 mm FE elements, FE updates on days 3, 6 and 9, snapshots on days 0
// and 9.
inline evaluate::RegenerationOptions tiny_options(std::uint64_t seed) {
  evaluate::RegenerationOptions o;
  o.fidelity.horizon_days = 9;
  o.fidelity.fe_element_mm = 1.0;
  o.fidelity.first_fe_update_day = 3;
  o.fidelity.fe_update_every_days = 3;
  o.fidelity.seed = seed;
  o.snapshot_days = {0, 9};
  // The iterative poroelastic solver of full-size runs (its result depends on the warm start, which
  // the checkpoint test relies on), not the direct one the tiny size would get by default.
  o.poro.linear_solver = fem::PoroLinearSolver::kMinres;
  return o;
}

}  // namespace fgs::test
