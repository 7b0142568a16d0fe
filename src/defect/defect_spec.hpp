#pragma once
/// The plated-defect case as data: bone segments, defect, scaffold placement, callus, marrow, plate,
/// screws, materials, load and mesh settings. Read from a defect file by io::load_defect; every field
/// carries its unit in its name. Model frame: bone axis along z through x = y = 0, distal bone end
/// face at z = 0, proximal end face at z = distal + defect + proximal lengths; the plate on the -x side.
#include <array>
#include <string>
#include <vector>

#include "abm/options.hpp"
#include "core/violation.hpp"

namespace fgs::defect {

/// Constitutive data of one material at a lattice site (poroelastic tissue or linear elastic solid).
/// A solid without fluid phase has porosity 0 and permeability 0 (then Biot alpha = 0, storage = 0).
struct SiteMaterial {
  double youngs_MPa = 0.0;               ///< drained Young's modulus [MPa]; 0 = void (no material)
  double poisson = 0.3;                  ///< drained Poisson's ratio, in [0, 0.5)
  double permeability_mm4_per_Ns = 0.0;  ///< k/mu [mm^4/(N s)] (1e-14 m^4/(N s) = 1e-2 mm^4/(N s))
  double porosity = 0.0;                 ///< void (fluid) fraction n, in [0, 1)
  double grain_bulk_MPa = 0.0;           ///< bulk modulus of the solid grains K_s [MPa] (> 0 if n > 0)
  double fluid_bulk_MPa = 0.0;           ///< bulk modulus of the pore fluid K_f [MPa] (> 0 if n > 0)
};

/// Materials of the model: tissues of the paper's Table 1, marrow, Ti-6Al-4V and 316L.
struct Materials {
  SiteMaterial granulation, fibrous, cartilage, immature_bone, mature_bone, cortical_bone, marrow;
  SiteMaterial titanium;  ///< scaffold, Ti-6Al-4V
  SiteMaterial steel;     ///< plate and screws, 316L
};

/// Fixation plate: a rectangular bar on the -x side of the bone, centred on the defect along z and on
/// y = 0. Inner face at x = -(outer radius + gap), outer face at x = -(outer radius + gap + thickness).
struct PlateSpec {
  double width_mm = 12.0;      ///< along y
  double thickness_mm = 4.0;   ///< along x
  double length_mm = 60.0;     ///< along z, centred on the defect centre
  double gap_mm = 1.0;         ///< between the bone's outer surface and the plate's inner face
};

/// Screws: cylinders along x at y = 0 from the plate's outer face through both cortices (to
/// x = +outer radius). The same axial positions in both segments, measured from the defect edge into
/// the segment.
struct ScrewSpec {
  int count_per_segment = 2;
  double diameter_mm = 3.5;
  std::vector<double> positions_mm{4.0, 11.0};  ///< count_per_segment entries, distance from defect edge
};

/// Gait load on the proximal bone end face: axial compression (force along -z) and a bending moment
/// about the face centroid, moment vector = moment_Nmm * moment_axis (normalised; no z component).
struct LoadSpec {
  double axial_N = 1372.0;                          ///< compressive axial force [N], >= 0
  double moment_Nmm = 17125.0;                      ///< bending moment magnitude [N mm], >= 0
  std::array<double, 3> moment_axis{-1.0, 0.0, 0.0};  ///< direction of the moment vector (x, y only)
};

/// Lattice and FE grid. The lattice holds the model's labels; FE elements are fe_factor^3 sites.
struct MeshSpec {
  double lattice_mm = 0.1;   ///< site edge [mm]
  int fe_factor = 5;         ///< default FE element edge in sites (element = fe_factor * lattice_mm)
  double margin_mm = 1.0;    ///< void margin around the model in x and y [mm]
  int grid_multiple = 20;    ///< lattice dimensions are multiples of this (so factors dividing it fit)
};

/// The whole defect case.
struct DefectSpec {
  std::string name = "defect";
  std::string description;
  double bone_outer_diameter_mm = 21.0;  ///< cortical outer diameter
  double bone_inner_diameter_mm = 15.0;  ///< cortical inner diameter (medullary canal)
  double distal_segment_mm = 20.0;       ///< bone length on the distal side of the defect (from z = 0)
  double proximal_segment_mm = 20.0;     ///< bone length on the proximal side
  double defect_length_mm = 30.0;        ///< gap between the bone segments
  double scaffold_diameter_mm = 21.0;    ///< scaffold envelope diameter (centred on the axis)
  double scaffold_height_mm = 30.0;      ///< scaffold envelope height
  double scaffold_offset_mm = 0.0;       ///< distal defect edge to the scaffold's bottom face
  double callus_thickness_mm = 2.0;      ///< radial thickness of the callus around the scaffold
  double callus_overlap_mm = 0.0;        ///< the callus sleeve extends this far over each bone end
  bool marrow = true;                    ///< fill the canal of both segments with marrow (else void)
  abm::CellSources cells;                ///< where the initial MSCs come from (the [cells] table)
  PlateSpec plate;
  ScrewSpec screws;
  Materials materials;
  LoadSpec load;
  MeshSpec mesh;

  /// Checks ranges and the consistency of the parts (scaffold inside the defect, screws inside
  /// segments and plate, ...); the first rule broken, keys as in a defect file ("plate.width_mm").
  core::Violation validate() const;
  /// Total bone length distal + defect + proximal [mm].
  double total_length_mm() const { return distal_segment_mm + defect_length_mm + proximal_segment_mm; }
};

/// The FE element edge `element_mm` [mm] in lattice sites, or the rule it breaks: it must be an
/// integer multiple k of mesh.lattice_mm with k dividing mesh.grid_multiple, so elements tile the lattice exactly (the one
/// owner of that rule; the CLI, study files and the day loop all ask here).
struct ElementFactor {
  int sites = 0;     ///< sites per element edge (0 when the rule is broken)
  std::string rule;  ///< empty when the size is valid
};
ElementFactor element_factor(const DefectSpec& spec, double element_mm);

/// Canonical text of every field that changes the model (not the name or description), for cache
/// keys: equal fingerprints mean equal defect models.
std::string fingerprint(const DefectSpec& spec);

}  // namespace fgs::defect
