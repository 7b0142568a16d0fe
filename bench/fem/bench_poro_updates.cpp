// The regeneration loop's sequence of poroelastic FE updates, recorded once and replayed with solver
// variants (what PoroelasticReuse carries from one update to the next), so the variants meet exactly
// the same problems and their stimuli can be compared element by element.
//
//   bench_poro_updates --record DIR [--design designs/axial_type2.toml] [--defect FILE] [--days 60]
//       [--element-mm 1.0]
//       runs the coupled loop (evaluate::run_regeneration, defaults of `fgscaffold evaluate`) and writes
//       each update's problem to DIR/day_NNN.bin (bench/fem/poro_model_file.hpp).
//   bench_poro_updates --replay DIR [--variants fresh,symbolic,numeric,...] [--threads 2]
//       solves the stored sequence once per variant, in order; the first variant is the reference.
//
// Variants (joined with '+', e.g. numeric+same):
//   fresh      a new preconditioner and symbolic analysis for every update (the loop before reuse)
//   symbolic   CHOLMOD's symbolic analysis kept (the default of PoroelasticReuse)
//   numeric    the whole preconditioner kept until the iterations grow by 25 % (numeric:G for growth G)
//   same       initial guesses: the previous update's state after the same ramp step
//   extrap     initial guesses: linear extrapolation over the last two updates
//   vcycle     V-cycle in the displacement block (default W)
//   serial     the pressure block's solve after the multigrid cycle, not beside it
//   tol:T      MINRES tolerance T (default 1e-4)
//   ic         incomplete Cholesky of the sparse pressure Schur approximation (default: CHOLMOD's factor)
//   scale:C    Schur scale c in A + c G^T diag(K')^-1 G (default 4)
//   deg:N      Chebyshev smoother degree of the multigrid block (default 2)
//   coarse:N   most dofs of the coarsest multigrid level (default: PoroelasticOptions::multigrid)
//   range:R    Chebyshev smoother range (default: PoroelasticOptions::multigrid)
//   poisson:P  preconditioner_max_poisson (default 0.45)
//   bdf2       BDF2 time steps (the loop's default, evaluate::RegenerationOptions::poro); euler: backward Euler
//   steps:N    N steps of the variant's time scheme over the load ramp instead of the recorded count (the time
//              discretisation of the stimulus; the loop's default is evaluate::RegenerationOptions::ramp_steps)
// One JSON object per update and variant, then one per variant with the totals:
//   {"variant":..,"day":..,"iterations":..,"wall_s":..,"builds":..,"analyses":..,
//    "max_abs_dS":..,"band_change_points":..}
// max_abs_dS: largest |S - S_ref| over the elements with pore sites; band_change_points: the percentage
// of those elements whose stimulus band differs from the reference's.
// Sample (from the repository root):
//   OMP_WAIT_POLICY=passive build/bench/fem/bench_poro_updates --record /tmp/poro60 --days 60
//   OMP_WAIT_POLICY=passive build/bench/fem/bench_poro_updates --replay /tmp/poro60 --variants fresh,symbolic,numeric
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "abm/rules.hpp"
#include "bench/fem/poro_model_file.hpp"
#include "core/grid.hpp"
#include "defect/materials.hpp"
#include "evaluate/regeneration.hpp"
#include "evaluate/scaffold_case.hpp"
#include "fem/poroelastic.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"

namespace {

using namespace fgs;

struct Variant {
  std::string name;
  bool fresh = false;
  fem::PoroelasticReuse reuse;
  fem::PoroelasticOptions opt = evaluate::RegenerationOptions{}.poro;  // the loop's solver options
  int ramp_steps = 0;  ///< 0: as recorded
};

Variant parse_variant(const std::string& name) {
  Variant v;
  v.name = name;
  std::stringstream ss(name);
  std::string part;
  while (std::getline(ss, part, '+')) {
    if (part == "fresh") v.fresh = true;
    else if (part == "symbolic") v.reuse.symbolic = true;
    else if (part.rfind("numeric", 0) == 0) {
      v.reuse.numeric = true;
      if (part.size() > 8 && part[7] == ':') v.reuse.rebuild_growth = std::atof(part.c_str() + 8);
    } else if (part == "same") v.reuse.guess = fem::PoroGuess::kSameStep;
    else if (part == "extrap") v.reuse.guess = fem::PoroGuess::kExtrapolated;
    else if (part == "vcycle") v.opt.multigrid.cycle = fem::Cycle::kV;
    else if (part == "serial") v.opt.overlap_pressure_solve = false;
    else if (part.rfind("tol:", 0) == 0) v.opt.relative_tolerance = std::atof(part.c_str() + 4);
    else if (part == "ic") v.opt.schur = fem::PoroSchurApproximation::kSparseIncomplete;
    else if (part.rfind("scale:", 0) == 0) v.opt.schur_scale = std::atof(part.c_str() + 6);
    else if (part.rfind("deg:", 0) == 0) v.opt.multigrid.smoother_degree = std::atoi(part.c_str() + 4);
    else if (part.rfind("coarse:", 0) == 0) v.opt.multigrid.coarse_max_dofs = std::atoi(part.c_str() + 7);
    else if (part.rfind("range:", 0) == 0) v.opt.multigrid.smoother_range = std::atof(part.c_str() + 6);
    else if (part.rfind("poisson:", 0) == 0) v.opt.preconditioner_max_poisson = std::atof(part.c_str() + 8);
    else if (part == "bdf2") v.opt.time_scheme = fem::PoroTimeScheme::kBdf2;
    else if (part == "euler") v.opt.time_scheme = fem::PoroTimeScheme::kBackwardEuler;
    else if (part.rfind("steps:", 0) == 0) v.ramp_steps = std::atoi(part.c_str() + 6);
    else {
      std::fprintf(stderr, "unknown variant part %s\n", part.c_str());
      std::exit(2);
    }
  }
  return v;
}

std::vector<float> stimulus_of(const fem::PoroelasticSolution& s) {
  std::vector<float> out(s.octahedral_shear_strain.size());
  for (std::size_t e = 0; e < out.size(); ++e)
    out[e] = float(abm::stimulus(s.octahedral_shear_strain[e], s.fluid_velocity_mm_per_s[e]));
  return out;
}

int record(const std::string& dir, const std::string& design_path, const std::string& defect_path, int days,
           double element_mm) {
  std::filesystem::create_directories(dir);
  const auto design = io::load_design(design_path);
  const auto spec = io::load_defect(defect_path);
  const evaluate::ScaffoldCase c = evaluate::build_case(design, spec);
  if (!c.feasible) {
    std::fprintf(stderr, "design infeasible: %s\n", c.infeasible_reason.c_str());
    return 1;
  }
  evaluate::RegenerationOptions ro;
  ro.fidelity.horizon_days = days;
  ro.fidelity.fe_element_mm = element_mm;
  ro.fidelity.lattice_mm = spec.mesh.lattice_mm;
  const int k = int(std::lround(ro.fidelity.fe_element_mm / spec.mesh.lattice_mm));
  const auto pore = defect::label_fraction(c.model.lattice, c.model.labels, k, std::uint8_t(core::Label::kPore));
  ro.on_poroelastic_problem = [&](int day, const fem::PoroelasticProblem& p) {
    char name[32];
    std::snprintf(name, sizeof name, "day_%03d.bin", day);
    if (!bench::write_poro_model((std::filesystem::path(dir) / name).string(), {p, pore}))
      std::fprintf(stderr, "could not write %s\n", name);
  };
  const auto run = evaluate::run_regeneration(c, ro);
  std::printf("{\"recorded\":%d,\"days\":%d,\"ingrowth_percent\":%.4f}\n", run.fe_solves, days,
              run.evaluation.ingrowth_percent.back());
  return 0;
}

int replay(const std::string& dir, const std::vector<Variant>& variants) {
  std::vector<std::filesystem::path> files;
  for (const auto& f : std::filesystem::directory_iterator(dir))
    if (f.path().extension() == ".bin") files.push_back(f.path());
  std::sort(files.begin(), files.end());
  std::vector<bench::StoredPoroModel> models(files.size());
  std::vector<int> days;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!bench::read_poro_model(files[i].string(), models[i])) {
      std::fprintf(stderr, "cannot read %s\n", files[i].c_str());
      return 1;
    }
    days.push_back(std::atoi(files[i].stem().string().c_str() + 4));
  }
  std::vector<std::vector<float>> reference;
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const Variant& v = variants[vi];
    const fem::PoroelasticOptions& opt = v.opt;
    fem::PoroelasticSequence seq(opt, v.reuse);
    fem::PoroelasticSolution last;
    int total_it = 0, builds = 0, analyses = 0;
    double total_s = 0, worst_ds = 0, worst_band = 0;
    for (std::size_t i = 0; i < models.size(); ++i) {
      const auto before = seq.stats();
      fem::PoroelasticSolution sol;
      fem::PoroelasticProblem problem = models[i].problem;
      if (v.ramp_steps > 0) problem.time_steps = v.ramp_steps;
      if (v.fresh) {
        sol = fem::solve_poroelastic(problem, opt, i > 0 ? &last : nullptr);
      } else {
        sol = seq.solve(problem);
      }
      const auto after = seq.stats();
      const int b = v.fresh ? 1 : after.preconditioner_builds - before.preconditioner_builds;
      const int a = v.fresh ? 1 : after.symbolic_analyses - before.symbolic_analyses;
      const auto st = stimulus_of(sol);
      double ds = 0, n = 0, changed = 0;
      if (vi == 0) reference.push_back(st);
      const auto& ref = reference[i];
      for (std::size_t e = 0; e < st.size(); ++e) {
        if (!(models[i].pore_fraction[e] > 0)) continue;
        n += 1;
        ds = std::max(ds, double(std::abs(st[e] - ref[e])));
        changed += abm::phenotype_for(st[e]) != abm::phenotype_for(ref[e]);
      }
      const double band = n > 0 ? 100.0 * changed / n : 0.0;
      std::printf("{\"variant\":\"%s\",\"day\":%d,\"iterations\":%d,\"wall_s\":%.3f,\"builds\":%d,\"analyses\":%d,"
                  "\"max_abs_dS\":%.3g,\"band_change_points\":%.3f}\n",
                  v.name.c_str(), days[i], sol.iterations, sol.wall_s, b, a, ds, band);
      std::fflush(stdout);
      total_it += sol.iterations, total_s += sol.wall_s, builds += b, analyses += a;
      worst_ds = std::max(worst_ds, ds), worst_band = std::max(worst_band, band);
      last = std::move(sol);
    }
    std::printf("{\"variant\":\"%s\",\"updates\":%zu,\"iterations\":%d,\"wall_s\":%.2f,\"builds\":%d,\"analyses\":%d,"
                "\"max_abs_dS\":%.3g,\"max_band_change_points\":%.3f,\"threads\":%d}\n",
                v.name.c_str(), models.size(), total_it, total_s, builds, analyses, worst_ds, worst_band,
                omp_get_max_threads());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string record_dir, replay_dir, design = "designs/axial_type2.toml",
                                      defect = "designs/defects/ovine_femur_30mm.toml";
  std::string variant_list = "fresh,symbolic";
  int days = 60, threads = 2;
  double element_mm = 1.0;  // as `fgscaffold evaluate`
  for (int i = 1; i < argc; ++i) {
    const bool has = i + 1 < argc;
    if (!std::strcmp(argv[i], "--record") && has) record_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--replay") && has) replay_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--design") && has) design = argv[++i];
    else if (!std::strcmp(argv[i], "--defect") && has) defect = argv[++i];
    else if (!std::strcmp(argv[i], "--days") && has) days = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--element-mm") && has) element_mm = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && has) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--variants") && has) variant_list = argv[++i];
    else {
      std::fprintf(stderr, "unknown or incomplete option %s\n", argv[i]);
      return 2;
    }
  }
  omp_set_num_threads(threads);
  if (!record_dir.empty()) return record(record_dir, design, defect, days, element_mm);
  if (replay_dir.empty()) {
    std::fprintf(stderr, "need --record DIR or --replay DIR\n");
    return 2;
  }
  std::vector<Variant> variants;
  std::stringstream ss(variant_list);
  std::string item;
  while (std::getline(ss, item, ',')) variants.push_back(parse_variant(item));
  return replay(replay_dir, variants);
}
