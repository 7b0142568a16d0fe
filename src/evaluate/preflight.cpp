#include "evaluate/preflight.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/memory.hpp"

namespace fgs::evaluate {

namespace {

// Coefficients of the estimates [bytes], fitted to the peak RSS of real runs (docs/reliability.md)
// and rounded up. A lattice site of `evaluate` holds its label, the cell, age, mark and tissue bytes,
// neighbour flags, the site lists of the cell space and a checkpoint copy of the cell state; an FE
// element the operator, multigrid levels and solver vectors, and in `evaluate` the 10-day history of
// element properties too.
constexpr double kBase = 40e6;                // process, libraries, closure, small tables
constexpr double kGenerateVoxel = 19;         // labels, their copy, .vti and PNG encoding, STL mesh
constexpr double kClosureVoxel = 2;           // the closure's voxel check at the lattice spacing
constexpr double kStressSite = 1.5;           // labels of the defect lattice, element averaging
constexpr double kElasticElement = 600;       // elastic multigrid PCG
constexpr double kEvaluateSite = 10.5;        // cell state, labels, site lists (see above)
constexpr double kCheckpointSite = 5.5;       // a checkpoint of the cell state being encoded
constexpr double kEvaluateElastic = 850;      // history, stimulus, elastic solves
constexpr double kEvaluatePoroelastic = 2000; // history, stimulus, MINRES with the factored pressure block
constexpr double kVtiSite = 2.5;              // one lattice .vti (labels and cells of the window)

double round_out(double x_mm, double h, double m, bool up) {
  const double s = x_mm / h / m;
  return m * (up ? std::ceil(s - 1e-9) : std::floor(s + 1e-9));
}

std::string millions(double n) {
  char buf[48];
  if (n >= 1e9) std::snprintf(buf, sizeof buf, "%.3g", n);
  else if (n >= 1e5) std::snprintf(buf, sizeof buf, "%.3g M", n / 1e6);
  else std::snprintf(buf, sizeof buf, "%.0f", n);
  return buf;
}

/// The key to name for a large defect lattice: the margin when it holds most of the sites, else the
/// lattice spacing.
void name_lattice_key(const defect::DefectSpec& spec, double scaffold_diameter_mm, MemoryTerm& t) {
  defect::DefectSpec tight = spec;
  tight.mesh.margin_mm = 0.0;
  if (defect_lattice_sites(tight, scaffold_diameter_mm) < 0.5 * defect_lattice_sites(spec, scaffold_diameter_mm)) {
    t.key = "mesh.margin_mm";
    t.value = core::format_number(spec.mesh.margin_mm);
  } else {
    t.key = "mesh.lattice_mm";
    t.value = core::format_number(spec.mesh.lattice_mm);
  }
  t.source = KeySource::kDefect;
}

/// FE elements that carry material: those of the lattice without its void margin (the margin adds
/// only void elements, which the solvers leave out).
double material_elements(const defect::DefectSpec& spec, double scaffold_diameter_mm, double k) {
  defect::DefectSpec tight = spec;
  tight.mesh.margin_mm = 0.0;
  return defect_lattice_sites(tight, scaffold_diameter_mm) / (k * k * k);
}

double envelope_voxels(const geometry::Design& d, double h) {
  const double n = std::ceil(d.envelope.diameter_mm / h - 1e-9);
  return n * n * std::ceil(d.envelope.height_mm / h - 1e-9);
}

}  // namespace

double defect_lattice_sites(const defect::DefectSpec& spec, double scaffold_diameter_mm) {
  // The arithmetic of defect::build_defect, in double.
  const double h = spec.mesh.lattice_mm, mult = spec.mesh.grid_multiple;
  if (!(h > 0) || !(mult >= 1)) return 0;
  const double ro = 0.5 * spec.bone_outer_diameter_mm;
  const double rc = 0.5 * scaffold_diameter_mm + spec.callus_thickness_mm;
  const double plate_out = ro + spec.plate.gap_mm + spec.plate.thickness_mm;
  const double reach = std::max(ro, rc), margin = spec.mesh.margin_mm;
  const double i_lo = round_out(-(std::max(plate_out, reach) + margin), h, mult, false);
  const double i_hi = round_out(reach + margin, h, mult, true);
  const double j_hi = round_out(std::max(reach, 0.5 * spec.plate.width_mm) + margin, h, mult, true);
  const double layers = std::round(spec.distal_segment_mm / h) + std::round(spec.defect_length_mm / h) +
                        std::round(spec.proximal_segment_mm / h);
  const double nz = round_out(layers * h, h, mult, true);
  return (i_hi - i_lo) * (2 * j_hi) * nz;
}

MemoryEstimate estimate_generate(const geometry::Design& design, double voxel_mm, double stl_voxel_mm) {
  MemoryEstimate e;
  const double voxels = envelope_voxels(design, voxel_mm);
  const double stl = stl_voxel_mm > 0 && std::abs(stl_voxel_mm - voxel_mm) > 1e-12 ? envelope_voxels(design, stl_voxel_mm) : 0;
  e.lattice.bytes = kGenerateVoxel * (voxels + stl);
  e.bytes = kBase + e.lattice.bytes;
  e.sizes = millions(voxels) + " voxels of " + core::format_number(voxel_mm) + " mm" +
            (stl > 0 ? ", " + millions(stl) + " STL voxels" : "");
  MemoryTerm& t = e.lattice;
  if (stl > voxels) {
    t.key = "--stl-voxel-mm";
    t.value = core::format_number(stl_voxel_mm);
    t.source = KeySource::kCommandLine;
  } else if (voxel_mm < 0.1) {
    t.key = "--voxel-mm";
    t.value = core::format_number(voxel_mm);
    t.source = KeySource::kCommandLine;
  } else {
    const bool tall = design.envelope.height_mm > design.envelope.diameter_mm;
    t.key = tall ? "envelope.height_mm" : "envelope.diameter_mm";
    t.value = core::format_number(tall ? design.envelope.height_mm : design.envelope.diameter_mm);
    t.source = KeySource::kDesign;
  }
  return e;
}

MemoryEstimate estimate_stress(const geometry::Design& design, const defect::DefectSpec& spec, int fe_factor) {
  MemoryEstimate e;
  const double d = design.envelope.diameter_mm;
  const double sites = defect_lattice_sites(spec, d);
  const double k = std::max(1, fe_factor), elements = material_elements(spec, d, k);
  e.lattice.bytes = kStressSite * sites + kClosureVoxel * envelope_voxels(design, spec.mesh.lattice_mm);
  name_lattice_key(spec, d, e.lattice);
  e.fe = {kElasticElement * elements, "--element-mm", core::format_number(k * spec.mesh.lattice_mm),
          KeySource::kCommandLine};
  e.bytes = kBase + e.lattice.bytes + e.fe.bytes;
  e.sizes = millions(sites) + " lattice sites, " + millions(elements) + " FE elements";
  return e;
}

MemoryEstimate estimate_evaluation(const geometry::Design& design, const defect::DefectSpec& spec,
                                   const Fidelity& fidelity, bool checkpoints, int lattice_snapshots) {
  MemoryEstimate e;
  const double d = design.envelope.diameter_mm;
  const double sites = defect_lattice_sites(spec, d);
  const double k = std::max(1.0, std::round(fidelity.fe_element_mm / spec.mesh.lattice_mm));
  const double elements = material_elements(spec, d, k);
  const double per_site =
      kEvaluateSite + (checkpoints ? kCheckpointSite : 0.0) + kVtiSite * std::max(0, lattice_snapshots);
  e.lattice.bytes = per_site * sites + kClosureVoxel * envelope_voxels(design, spec.mesh.lattice_mm);
  name_lattice_key(spec, d, e.lattice);
  const double per_element =
      fidelity.stimulus == StimulusModel::kPoroelastic ? kEvaluatePoroelastic : kEvaluateElastic;
  e.fe = {per_element * elements, "--element-mm", core::format_number(fidelity.fe_element_mm),
          KeySource::kCommandLine};
  e.bytes = kBase + e.lattice.bytes + e.fe.bytes;
  e.sizes = millions(sites) + " lattice sites, " + millions(elements) + " FE elements";
  return e;
}

void check_memory(const MemoryEstimate& estimate, double limit_bytes, const InputFiles& files, int concurrent) {
  const double n = std::max(1, concurrent);
  const double need = estimate.bytes * n;
  const auto available = core::available_memory_bytes();
  const bool over_limit = limit_bytes > 0 && need > limit_bytes;
  const bool over_machine = available && need > double(*available);
  if (!over_limit && !over_machine) return;
  const bool by_limit = over_limit && (!over_machine || limit_bytes <= double(*available));
  const double cap = by_limit ? limit_bytes : double(*available);
  // Name the part that must shrink: the lattice when it alone is too much, else the FE mesh.
  const bool lattice = estimate.fe.key.empty() || (kBase + estimate.lattice.bytes) * n > cap ||
                       estimate.lattice.bytes > estimate.fe.bytes * 4;
  const MemoryTerm& t = lattice ? estimate.lattice : estimate.fe;
  std::string file;
  switch (t.source) {
    case KeySource::kDesign: file = files.design; break;
    case KeySource::kDefect: file = files.defect; break;
    case KeySource::kStudy: file = files.study; break;
    case KeySource::kCommandLine: break;
  }
  std::string rule = "needs about " + core::format_gigabytes(need) + " of memory (" + estimate.sizes +
                     (concurrent > 1 ? ", " + std::to_string(concurrent) + " at once" : "") + "), ";
  if (by_limit)
    rule += "more than the --max-memory-gb limit of " + core::format_gigabytes(limit_bytes);
  else
    rule += "this machine has " + core::format_gigabytes(double(*available)) + " available";
  rule += ": change " + t.key + " (a coarser size) or use a machine with more memory";
  throw core::InputError(file, t.key, t.value, rule);
}

void check_design_fits_defect(const geometry::Design& design, const defect::DefectSpec& spec,
                              const InputFiles& files) {
  const double room = spec.defect_length_mm - spec.scaffold_offset_mm;
  if (design.envelope.height_mm > room + 1e-9)
    throw core::InputError(files.design, "envelope.height_mm", core::format_number(design.envelope.height_mm),
                           "the scaffold must fit the defect gap: at most defect.length_mm - scaffold.offset_mm = " +
                               core::format_number(room) + " mm of " + files.defect);
  // The rest of the defect's rules with this design's envelope in it (as evaluate::build_case does).
  defect::DefectSpec placed = spec;
  placed.scaffold_diameter_mm = design.envelope.diameter_mm;
  placed.scaffold_height_mm = design.envelope.height_mm;
  if (const core::Violation v = placed.validate(); !v.ok()) {
    if (v.rule.find("lattice site") != std::string::npos && design.envelope.height_mm / spec.mesh.lattice_mm < 2.0)
      throw core::InputError(files.design, "envelope.height_mm", core::format_number(design.envelope.height_mm),
                             "must span at least 2 lattice sites of mesh.lattice_mm = " +
                                 core::format_number(spec.mesh.lattice_mm) + " in " + files.defect);
    if (v.key.rfind("scaffold.", 0) == 0)
      throw core::InputError(files.design, "envelope." + v.key.substr(9), v.value, v.rule);
    throw core::InputError(files.defect, v.key, v.value, v.rule);
  }
}

}  // namespace fgs::evaluate
