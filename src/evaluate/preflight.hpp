#pragma once
/// Checks made before anything large is allocated: the peak memory a run will need, estimated from
/// the sizes in its inputs alone, and whether the design fits the defect it is placed in.
///
/// The estimates are linear in the lattice sites, the FE elements and the scaffold voxels, with
/// coefficients fitted to the peak resident memory of real runs (/usr/bin/time -v; figures in
/// docs/reliability.md) and rounded up, so that they err on the high side by 10-30 %.
#include <cstdint>
#include <string>

#include "defect/defect_spec.hpp"
#include "evaluate/evaluator.hpp"
#include "geometry/design.hpp"

namespace fgs::evaluate {

/// Where the key that sets an estimate's largest term lives.
enum class KeySource { kDesign, kDefect, kCommandLine, kStudy };

/// One part of an estimate and the input that sets its size.
struct MemoryTerm {
  double bytes = 0;
  std::string key;    ///< the input to change to need less, e.g. "mesh.lattice_mm", "--element-mm"
  std::string value;  ///< its value, as text
  KeySource source = KeySource::kDefect;
};

struct MemoryEstimate {
  double bytes = 0;   ///< estimated peak resident memory of the run (base + lattice + fe)
  MemoryTerm lattice; ///< what scales with the lattice sites or voxels
  MemoryTerm fe;      ///< what scales with the FE elements (none for generate); a study runner may
                      ///< rename its key to "fidelity.fe_element_mm" with source kStudy
  std::string sizes;  ///< what the estimate counts, e.g. "64.5 M lattice sites, 0.52 M FE elements"
};

/// Sites of the defect lattice defect::build_defect makes for `spec` with a scaffold of the given
/// diameter, counted in floating point (an absurd size cannot overflow).
double defect_lattice_sites(const defect::DefectSpec& spec, double scaffold_diameter_mm);

/// `fgscaffold generate`: the voxel grid of the envelope at `voxel_mm` (and the STL grid at
/// `stl_voxel_mm` when it differs; 0: no STL).
MemoryEstimate estimate_generate(const geometry::Design& design, double voxel_mm, double stl_voxel_mm);
/// `fgscaffold stress`: the defect lattice and one elastic FE solve with `fe_factor` sites an element.
MemoryEstimate estimate_stress(const geometry::Design& design, const defect::DefectSpec& spec, int fe_factor);
/// One coupled evaluation (`fgscaffold evaluate`, one candidate of a study): lattice, cell state,
/// property history, FE solves at `fidelity` (its lattice is the defect's), plus a checkpoint being
/// encoded when `checkpoints` and one lattice .vti per `lattice_snapshots`. Candidates run
/// concurrently need the sum of theirs.
MemoryEstimate estimate_evaluation(const geometry::Design& design, const defect::DefectSpec& spec,
                                   const Fidelity& fidelity, bool checkpoints = true, int lattice_snapshots = 0);

/// The files the keys of an estimate live in (empty: not used).
struct InputFiles {
  std::string design, defect, study;
};

/// Throws core::InputError when `estimate` exceeds the memory this machine has available now
/// (core::available_memory_bytes) or `limit_bytes` (when > 0, e.g. --max-memory-gb): one line naming
/// the file and key to change (the lattice's when its part alone is too much, else the FE's), both
/// figures and what was counted. `concurrent` runs at once multiply the estimate.
void check_memory(const MemoryEstimate& estimate, double limit_bytes, const InputFiles& files, int concurrent = 1);

/// Throws core::InputError naming the design file's envelope.* key (or the defect file's key) when
/// the design cannot be placed in the defect (taller than the defect gap from scaffold.offset_mm,
/// shorter than two lattice sites, ...): checked before the closure and the lattice are built.
void check_design_fits_defect(const geometry::Design& design, const defect::DefectSpec& spec,
                              const InputFiles& files);

}  // namespace fgs::evaluate
