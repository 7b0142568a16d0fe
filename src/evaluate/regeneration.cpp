#include "evaluate/regeneration.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <algorithm>
#include <deque>
#include <sstream>

#include "abm/regeneration_model.hpp"
#include "abm/rules.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "defect/fe_problem.hpp"
#include "defect/materials.hpp"
#include "defect/stress_report.hpp"
#include "evaluate/stress_analysis.hpp"
#include "fem/fields.hpp"
#include "geometry/design.hpp"

namespace fgs::evaluate {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr std::uint8_t kTissueIdBase = 8;  // material table: 8 label materials, then the 5 tissues

/// Label materials followed by the tissues in abm::Tissue order.
std::vector<defect::SiteMaterial> material_table(const defect::Materials& m) {
  auto table = defect::label_materials(m);
  table.resize(kTissueIdBase);
  for (const auto* t : {&m.granulation, &m.fibrous, &m.cartilage, &m.immature_bone, &m.mature_bone})
    table.push_back(*t);
  return table;
}

/// Material id of a site: the label's material, or the tissue the cells laid down in cell space.
inline std::uint8_t site_material(std::uint8_t label, std::uint8_t tissue) {
  constexpr auto pore = std::uint8_t(core::Label::kPore), callus = std::uint8_t(core::Label::kCallus),
                 marrow = std::uint8_t(core::Label::kMarrow);
  constexpr auto granulation = std::uint8_t(abm::Tissue::kGranulation);
  if (label == pore || label == callus) return std::uint8_t(kTissueIdBase + tissue);
  if (label == marrow) return tissue == granulation ? marrow : std::uint8_t(kTissueIdBase + tissue);
  return label;
}

/// Per-site material ids of the whole lattice.
void site_materials(const std::vector<std::uint8_t>& labels, const std::vector<std::uint8_t>& tissue,
                    std::vector<std::uint8_t>& ids) {
  ids.resize(labels.size());
#pragma omp parallel for schedule(static)
  for (std::size_t s = 0; s < labels.size(); ++s) ids[s] = site_material(labels[s], tissue[s]);
}

/// Element-wise mean of the properties in `history` (matrix maturation).
defect::ElementProperties moving_average(const std::deque<defect::ElementProperties>& history) {
  defect::ElementProperties avg = history.back();
  const float w = 1.0f / float(history.size());
  auto out = defect::property_arrays(avg);
  for (auto* f : out) std::fill(f->begin(), f->end(), 0.0f);
  for (const auto& h : history) {
    const auto in = defect::property_arrays(h);
    for (std::size_t a = 0; a < out.size(); ++a)
      for (std::size_t e = 0; e < out[a]->size(); ++e) (*out[a])[e] += w * (*in[a])[e];
  }
  return avg;
}

/// Code of one site for the tissue maps (see kNumMapCodes).
std::uint8_t map_code(std::uint8_t label, std::uint8_t cell) {
  switch (core::Label(label)) {
    case core::Label::kVoid: return 8;
    case core::Label::kScaffold: return 1;
    case core::Label::kCortical: return 2;
    case core::Label::kPlate:
    case core::Label::kScrew: return 9;
    default: break;
  }
  switch (abm::Cell(cell)) {
    case abm::Cell::kMsc: return 3;
    case abm::Cell::kMatureOsteoblast: return 4;
    case abm::Cell::kImmatureOsteoblast: return 5;
    case abm::Cell::kChondrocyte: return 6;
    case abm::Cell::kFibroblast: return 7;
    default: break;
  }
  return core::Label(label) == core::Label::kMarrow ? 10 : 0;
}

/// The section plane through pore centres: of the lattice planes parallel to the axis with the
/// normal along `plane`, within 5 mm of the axis, the one that cuts the most pore sites of the
/// scaffold. The lattice's struts lie on the axis (geometry/lattice.hpp, placement rule), so the
/// plane through the axis runs inside a strut wall and hides the pores; a plane through a row of
/// pore centres cuts the longest pore chords. Counted on the labels, so it holds for any lattice
/// type and grading; ties keep the plane nearest the axis, on its positive side.
int section_index(const defect::DefectModel& model, SectionPlane plane) {
  const core::Grid3& g = model.lattice;
  const bool xz = plane == SectionPlane::kXZ;
  const int n = xz ? g.ny : g.nx;
  const double origin = g.origin[xz ? 1 : 0];
  auto centre = [&](int q) { return origin + (q + 0.5) * g.h; };
  const int axis = std::clamp(int(std::floor(-origin / g.h)), 0, n - 1);  // first site at coordinate > 0
  const int reach = int(std::lround(5.0 / g.h));
  int best = axis;
  std::size_t best_count = 0;
  const auto pore = std::uint8_t(core::Label::kPore);
  for (int step = 0; step <= 2 * reach; ++step) {
    // axis, axis - 1, axis + 1, axis - 2, ...: nearest first, positive side first at equal distance
    const int q = axis + (step % 2 == 0 ? step / 2 : -(step + 1) / 2);
    if (q < 0 || q >= n || std::abs(centre(q)) > 5.0 + g.h) continue;
    std::size_t count = 0;
    for (int k = model.defect_k0; k < model.defect_k1; ++k)
      for (int t = 0; t < (xz ? g.nx : g.ny); ++t)
        count += model.labels[xz ? g.index(t, q, k) : g.index(q, t, k)] == pore;
    if (count > best_count) best = q, best_count = count;
  }
  return best;
}

TissueSnapshot snapshot(const defect::DefectModel& model, const abm::RegenerationModel& abm, int day,
                        SectionPlane plane, int index) {
  const core::Grid3& g = model.lattice;
  const bool xz = plane == SectionPlane::kXZ;
  const int margin = int(std::lround(5.0 / g.h));
  const int k0 = std::max(0, model.defect_k0 - margin), k1 = std::min(g.nz, model.defect_k1 + margin);
  TissueSnapshot s;
  s.day = day;
  s.plane = plane;
  s.offset_mm = g.origin[xz ? 1 : 0] + (index + 0.5) * g.h;
  s.width = xz ? g.nx : g.ny;
  s.height = k1 - k0;
  s.codes.resize(std::size_t(s.width) * s.height);
  const auto& labels = model.labels;
  const auto& cells = abm.cells();
  for (int row = 0; row < s.height; ++row)
    for (int t = 0; t < s.width; ++t) {
      const int k = k1 - 1 - row;
      const std::size_t site = xz ? g.index(t, index, k) : g.index(index, t, k);
      s.codes[std::size_t(row) * s.width + t] = map_code(labels[site], cells[site]);
    }
  return s;
}

}  // namespace

void extrapolate_stimulus(const std::vector<float>& last, const std::vector<float>& before, float w,
                          std::vector<float>& out) {
  out.resize(last.size());
  for (std::size_t e = 0; e < last.size(); ++e) out[e] = std::max(0.0f, last[e] + w * (last[e] - before[e]));
}

double band_error(const std::vector<float>& predicted, const std::vector<float>& actual,
                  const std::vector<float>& pore_fraction) {
  double wrong = 0, total = 0;
  for (std::size_t e = 0; e < actual.size(); ++e) {
    if (pore_fraction[e] <= 0) continue;
    total += pore_fraction[e];
    if (abm::phenotype_for(predicted[e]) != abm::phenotype_for(actual[e])) wrong += pore_fraction[e];
  }
  return total > 0 ? wrong / total : 0.0;
}

int next_fe_interval(int last_days, double error, double tolerance, int order, int max_days) {
  const double scale = error > 0 ? std::min(2.0, std::pow(tolerance / error, 1.0 / order)) : 2.0;
  return std::clamp(int(std::floor(last_days * scale)), 1, max_days);
}

core::Violation Fidelity::validate() const {
  auto bad = [](const char* key, double v, std::string rule) {
    return core::Violation{key, core::format_number(v), std::move(rule)};
  };
  if (horizon_days < 0 || horizon_days > kMaxHorizonDays)
    return bad("horizon_days", horizon_days, "must be in [0, " + std::to_string(kMaxHorizonDays) + "]");
  if (!(lattice_mm > 0)) return bad("lattice_mm", lattice_mm, "must be > 0");
  if (!(fe_element_mm >= lattice_mm)) return bad("fe_element_mm", fe_element_mm, "must be >= lattice_mm");
  if (!(stress_element_mm == 0 || stress_element_mm >= lattice_mm))
    return bad("stress_element_mm", stress_element_mm, "must be 0 (fe_element_mm) or >= lattice_mm");
  if (fe_update_every_days < 1) return bad("fe_update_every_days", fe_update_every_days, "must be >= 1");
  if (first_fe_update_day < 1) return bad("first_fe_update_day", first_fe_update_day, "must be >= 1");
  if (!(fe_update_tolerance >= 0 && fe_update_tolerance < 1))
    return bad("fe_update_tolerance", fe_update_tolerance, "must be in [0, 1) (0: a fixed interval)");
  if (fe_update_max_days < fe_update_every_days)
    return bad("fe_update_max_days", fe_update_max_days,
               "must be >= fe_update_every_days (" + std::to_string(fe_update_every_days) + ")");
  return {};
}

TissueProperties::TissueProperties(const defect::DefectModel& model, int fe_factor)
    : model_(&model), k_(fe_factor), table_(material_table(model.spec.materials)) {}

const defect::ElementProperties& TissueProperties::reset(const abm::RegenerationModel& cells) {
  std::vector<std::uint8_t> ids;
  site_materials(model_->labels, cells.tissue(), ids);
  current_ = defect::block_average(model_->lattice, ids, table_, k_);
  return current_;
}

// The changed elements' sites are gathered element by element into a 1 x 1 x n element column, in the
// lattice's site order, and averaged by defect::block_average itself: every element gets the same sums
// in the same order as from a full average, so the same numbers.
const defect::ElementProperties& TissueProperties::update(const abm::RegenerationModel& cells) {
  if (current_.youngs_MPa.empty()) return reset(cells);
  const std::vector<std::uint8_t>& changed = cells.tissue_changed();
  std::vector<std::uint32_t> list;
  for (std::size_t e = 0; e < changed.size(); ++e)
    if (changed[e]) list.push_back(std::uint32_t(e));
  if (list.empty()) return current_;
  const core::Grid3& lat = model_->lattice;
  const core::Grid3& eg = current_.grid;
  const int k = k_;
  const std::size_t per = std::size_t(k) * k * k;
  std::vector<std::uint8_t> ids(list.size() * per);
  const auto& labels = model_->labels;
  const auto& tissue = cells.tissue();
#pragma omp parallel for schedule(static)
  for (std::size_t q = 0; q < list.size(); ++q) {
    const std::size_t e = list[q];
    const int ei = int(e % std::size_t(eg.nx)), ej = int((e / std::size_t(eg.nx)) % std::size_t(eg.ny)),
              ek = int(e / (std::size_t(eg.nx) * std::size_t(eg.ny)));
    std::uint8_t* out = ids.data() + q * per;
    for (int kk = 0; kk < k; ++kk)
      for (int jj = 0; jj < k; ++jj) {
        const std::size_t s0 = lat.index(ei * k, ej * k + jj, ek * k + kk);
        for (int ii = 0; ii < k; ++ii)
          *out++ = site_material(labels[s0 + std::size_t(ii)], tissue[s0 + std::size_t(ii)]);
      }
  }
  const core::Grid3 column{k, k, int(std::size_t(k) * list.size()), lat.h, lat.origin};
  const defect::ElementProperties part = defect::block_average(column, ids, table_, k);
  auto dst = defect::property_arrays(current_);
  const auto src = defect::property_arrays(part);
  for (std::size_t a = 0; a < dst.size(); ++a)
    for (std::size_t q = 0; q < list.size(); ++q) (*dst[a])[list[q]] = (*src[a])[q];
  return current_;
}

core::Violation RegenerationOptions::validate() const {
  if (const core::Violation v = fidelity.validate(); !v.ok()) return v;
  core::FirstViolation check;
  check.require(moving_average_days >= 1 && moving_average_days <= 100, "moving_average_days",
                moving_average_days, "must be in [1, 100]");
  check.require(ramp_time_s > 0, "ramp_time_s", ramp_time_s, "must be > 0");
  check.require(ramp_steps >= 1 && ramp_steps <= 100, "ramp_steps", ramp_steps, "must be in [1, 100]");
  check.add(abm.validate(), "abm");
  check.add(regional.validate(), "regional");
  check.add(poro.validate(), "poro");
  check.add(poro_reuse.validate(), "poro_reuse");
  check.add(elastic.validate(), "elastic");
  return check.result();
}

RegenerationRun run_regeneration(const ScaffoldCase& c, const RegenerationOptions& opt,
                                 const ProgressFn& progress, const CheckpointHooks& checkpoints) {
  core::throw_if_broken(opt.validate(), "evaluation options");
  if (!c.feasible) throw std::invalid_argument("run_regeneration: infeasible case");
  const defect::DefectModel& model = c.model;
  const Fidelity& fid = opt.fidelity;
  if (std::abs(fid.lattice_mm - model.lattice.h) > 1e-9)
    throw core::InputError("evaluation options", "lattice_mm", core::format_number(fid.lattice_mm),
                           "must equal the defect's mesh.lattice_mm (" + std::to_string(model.lattice.h) + ")");
  const defect::ElementFactor element = defect::element_factor(model.spec, fid.fe_element_mm);
  if (element.sites == 0)
    throw core::InputError("evaluation options", "fe_element_mm", core::format_number(fid.fe_element_mm),
                           element.rule);
  const int k = element.sites;
  const defect::ElementFactor stress_element = defect::element_factor(model.spec, fid.stress_mm());
  if (stress_element.sites == 0)
    throw core::InputError("evaluation options", "stress_element_mm", core::format_number(fid.stress_mm()),
                           stress_element.rule);

  RegenerationRun run;
  Evaluation& ev = run.evaluation;
  ev.horizon_days = fid.horizon_days;
  ev.porosity_target = c.closure.target_porosity;
  ev.porosity_model = c.closure.model_porosity;
  ev.porosity_voxel = c.voxel_porosity;
  const auto t_start = Clock::now();

  auto failed = [&](const std::string& why) {
    run.status = core::SolveStatus::kNotConverged;
    run.failure = why;
    run.evaluation.feasible = false;
    run.evaluation.infeasible_reason = why;
    run.evaluation.wall_time_s = since(t_start);
    return run;
  };
  // Day 0: the scaffold's stress in granulation tissue (elastic, as the paper's stress results).
  auto t0 = Clock::now();
  const auto props0 = day0_properties(model, k);
  const StressAnalysis day0 = analyse_stress(model, props0, k, opt.elastic);
  if (day0.solution.status != core::SolveStatus::kConverged) return failed("day-0 stress solve did not converge");
  // The reported stress on its own, finer mesh when asked (the day loop keeps the FE grid's).
  defect::StressReport stress = day0.report;
  if (stress_element.sites != k) {
    const StressAnalysis fine =
        analyse_stress(model, day0_properties(model, stress_element.sites), stress_element.sites, opt.elastic);
    if (fine.solution.status != core::SolveStatus::kConverged)
      return failed("day-0 stress solve on the " + core::format_number(fid.stress_mm()) +
                    " mm mesh did not converge");
    stress = fine.report;
  }
  ev.peak_von_mises_MPa = stress.max_MPa;
  ev.p99_von_mises_MPa = stress.p99_MPa;
  ev.p999_von_mises_MPa = stress.p999_MPa;
  run.fe_s += since(t0);

  // The cells.
  t0 = Clock::now();
  abm::AbmOptions ao = opt.abm;
  ao.seed = fid.seed;
  abm::RegenerationModel cells(model.lattice, model.labels, k, ao, model.spec.cells);
  run.seeded = cells.seed_initial_cells();
  std::deque<defect::ElementProperties> history{props0};
  // Properties of the lattice's tissue after each day: averaged in full on the loop's first day, then
  // updated on the elements the cells changed.
  TissueProperties tissue_props(model, k);
  const RegionalLayout regional(model, axial_phase_of(c.closure.solved), opt.regional);
  run.regional = regional.series();
  run.setup_s = since(t0);

  auto record = [&](int day) {
    const abm::Metrics m = cells.metrics();
    DayRecord r;
    r.day = day;
    r.ingrowth_percent = 100.0 * m.ingrowth;
    r.immature_percent = 100.0 * m.immature_fraction;
    for (int i = 0; i < 6; ++i) r.cells[i] = m.cell_counts[i];
    for (int i = 0; i < 5; ++i) r.scaffold_tissue[i] = m.scaffold_tissue_fractions[i];
    ev.ingrowth_percent.push_back(r.ingrowth_percent);
    ev.immature_percent.push_back(r.immature_percent);
    run.days.push_back(r);
    regional.record(cells.tissue(), run.regional);
  };
  const std::array<SectionPlane, 2> planes{SectionPlane::kXZ, SectionPlane::kYZ};
  std::array<int, 2> section{};
  if (!opt.snapshot_days.empty())
    for (std::size_t p = 0; p < planes.size(); ++p) section[p] = section_index(model, planes[p]);
  auto keep_snapshot = [&](int day) {
    for (int d : opt.snapshot_days)
      if (d == day)
        for (std::size_t p = 0; p < planes.size(); ++p)
          run.snapshots.push_back(snapshot(model, cells, day, planes[p], section[p]));
  };
  record(0);
  run.days[0].peak_von_mises_MPa = stress.max_MPa;
  run.days[0].p99_von_mises_MPa = stress.p99_MPa;
  keep_snapshot(0);

  std::vector<float> stimulus;  // per element, of the last FE update; empty until the first
  // The update before it and the two updates' days (kExtrapolate); previous_stimulus empty until then.
  std::vector<float> previous_stimulus;
  int stimulus_day = 0, previous_stimulus_day = 0;
  int next_fe_day = fid.first_fe_update_day;
  std::vector<float> applied;   // what the cells act on today
  // The between-updates rule extrapolates once two updates lie behind (kExtrapolate); else it holds.
  auto extrapolating = [&] {
    return fid.between_updates == StimulusBetweenUpdates::kExtrapolate && !previous_stimulus.empty();
  };
  // What the between-updates rule gives the cells on `day` from the updates so far.
  auto between = [&](int day) -> const std::vector<float>& {
    if (!extrapolating()) return stimulus;
    extrapolate_stimulus(stimulus, previous_stimulus,
                         float(day - stimulus_day) / float(stimulus_day - previous_stimulus_day), applied);
    return applied;
  };
  fem::PoroelasticSolution last;
  bool have_last = false;
  // The poroelastic updates: one grid, slowly changing properties (PoroelasticReuse).
  fem::PoroelasticSequence poro(opt.poro, opt.poro_reuse);
  const auto scaffold_fraction = day0.scaffold_fraction;
  const auto pore_fraction =
      defect::label_fraction(model.lattice, model.labels, k, std::uint8_t(core::Label::kPore));

  int first_day = 1;
  if (const RegenerationState* r = checkpoints.resume) {
    if (r->day > fid.horizon_days)
      throw std::invalid_argument("run_regeneration: checkpoint day beyond the horizon");
    cells.restore_state(r->cells);
    history.assign(r->history.begin(), r->history.end());
    stimulus = r->stimulus;
    previous_stimulus = r->previous_stimulus;
    stimulus_day = r->stimulus_day;
    previous_stimulus_day = r->previous_stimulus_day;
    next_fe_day = r->next_fe_day;
    // The iterative solves stop at a tolerance, so their result depends on the warm start: restore it
    // whole, or a resumed run would part from the uninterrupted one at the next update.
    last.displacement_mm = r->last_displacement_mm;
    last.pressure_MPa = r->last_pressure_MPa;
    have_last = r->have_last;
    if (have_last && fid.stimulus == StimulusModel::kPoroelastic) poro.set_warm_start(last);
    const double setup_s = run.setup_s;
    const auto& rb = r->run.regional.bins;
    bool same_bins = rb.size() == run.regional.bins.size() &&
                     r->run.regional.mature.size() == r->run.days.size() * rb.size();
    for (std::size_t b = 0; same_bins && b < rb.size(); ++b)
      same_bins = rb[b].kind == run.regional.bins[b].kind && rb[b].pore_sites == run.regional.bins[b].pore_sites;
    if (!same_bins)
      throw std::invalid_argument("run_regeneration: the checkpoint's regional records are not this case's");
    run = r->run;
    run.setup_s += setup_s;
    run.evaluation.horizon_days = fid.horizon_days;
    first_day = r->day + 1;
  }
  auto save_checkpoint = [&](int day) {
    RegenerationState st;
    st.day = day;
    st.cells = cells.save_state();
    st.history.assign(history.begin(), history.end());
    st.stimulus = stimulus;
    st.previous_stimulus = previous_stimulus;
    st.stimulus_day = stimulus_day;
    st.previous_stimulus_day = previous_stimulus_day;
    st.next_fe_day = next_fe_day;
    st.last_displacement_mm = last.displacement_mm;
    st.last_pressure_MPa = last.pressure_MPa;
    st.have_last = have_last;
    st.run = run;
    checkpoints.save(st);
  };

  for (int day = first_day; day <= fid.horizon_days; ++day) {
    // 1. FE update: moving-average properties -> poroelastic solve -> stimulus.
    const bool fe_update = day >= next_fe_day;
    defect::StressReport update_report;
    double mean_s = 0, error = 0;
    std::array<double, 5> bands{};
    if (fe_update) {
      t0 = Clock::now();
      const auto avg = moving_average(history);
      std::vector<float> gamma, velocity;
      std::vector<double> displacement;
      fem::ElasticProblem solid;
      if (fid.stimulus == StimulusModel::kPoroelastic) {
        const fem::PoroelasticProblem problem =
            defect::make_poroelastic_problem(model, k, avg, opt.ramp_time_s, opt.ramp_steps);
        if (opt.on_poroelastic_problem) opt.on_poroelastic_problem(day, problem);
        fem::PoroelasticSolution sol = poro.solve(problem);
        if (sol.status != core::SolveStatus::kConverged)
          return failed("poroelastic solve did not converge on day " + std::to_string(day) +
                        " (relative residual " + core::format_number(sol.relative_residual) + ")");
        gamma = sol.octahedral_shear_strain;
        velocity = sol.fluid_velocity_mm_per_s;
        displacement = sol.displacement_mm;
        solid = problem.solid;
        last = std::move(sol);
      } else {
        solid = defect::make_elastic_problem(model, k, avg);
        const auto sol = fem::ElasticSolver(solid, opt.elastic)
                             .solve(have_last ? &last.displacement_mm : &day0.solution.displacement_mm);
        if (sol.status != core::SolveStatus::kConverged)
          return failed("elastic stimulus solve did not converge on day " + std::to_string(day));
        gamma = fem::element_fields(solid, sol.displacement_mm, opt.poro.strain).octahedral_shear_strain;
        velocity.assign(gamma.size(), 0.0f);
        displacement = sol.displacement_mm;
        last.displacement_mm = sol.displacement_mm;
      }
      std::vector<float> fresh(gamma.size());
      double sum = 0, n = 0;
      bands.fill(0.0);
      for (std::size_t e = 0; e < fresh.size(); ++e) {
        fresh[e] = float(abm::stimulus(gamma[e], velocity[e]));
        if (pore_fraction[e] > 0) {
          sum += fresh[e], n += 1;
          bands[std::size_t(abm::phenotype_for(fresh[e]))] += 1;
        }
      }
      mean_s = n > 0 ? sum / n : 0;
      for (double& b : bands) b = n > 0 ? b / n : 0;
      int interval = fid.fe_update_every_days;
      if (!stimulus.empty()) {
        error = band_error(between(day), fresh, pore_fraction);
        if (fid.fe_update_tolerance > 0)
          interval = next_fe_interval(day - stimulus_day, error, fid.fe_update_tolerance, extrapolating() ? 2 : 1,
                                      fid.fe_update_max_days);
      }
      next_fe_day = day + interval;
      if (fid.between_updates == StimulusBetweenUpdates::kExtrapolate && !stimulus.empty()) {
        previous_stimulus.swap(stimulus);
        previous_stimulus_day = stimulus_day;
      }
      stimulus_day = day;
      stimulus.swap(fresh);
      const auto vm = scaffold_von_mises(solid, displacement, model.spec.materials.titanium, scaffold_fraction);
      update_report = defect::scaffold_stress_report(solid.grid, vm, scaffold_fraction);
      have_last = true;
      run.fe_solves++;
      run.fe_s += since(t0);
    }

    // 2. The cells' day, then the new matrix into the property history.
    t0 = Clock::now();
    cells.step(day, fe_update ? stimulus : between(day));
    history.push_back(day == first_day ? tissue_props.reset(cells) : tissue_props.update(cells));
    while (int(history.size()) > opt.moving_average_days) history.pop_front();
    record(day);
    keep_snapshot(day);
    run.abm_s += since(t0);
    if (fe_update) {
      run.days.back().fe_update = true;
      run.days.back().peak_von_mises_MPa = update_report.max_MPa;
      run.days.back().p99_von_mises_MPa = update_report.p99_MPa;
      run.days.back().mean_stimulus_pores = mean_s;
      run.days.back().pore_band_fractions = bands;
      run.days.back().band_error = error;
    }
    if (checkpoints.lattice)
      for (int d : checkpoints.lattice_days)
        if (d == day) checkpoints.lattice(day, cells.cells());
    if (checkpoints.save && checkpoints.every_days > 0 && day % checkpoints.every_days == 0 &&
        day < fid.horizon_days)
      save_checkpoint(day);
    if (checkpoints.should_stop && day < fid.horizon_days && checkpoints.should_stop()) {
      const bool saved = checkpoints.every_days > 0 && day % checkpoints.every_days == 0;
      if (checkpoints.save && !saved) save_checkpoint(day);
      throw core::Interrupted("day " + std::to_string(day) + (checkpoints.save ? ", checkpoint written" : ""));
    }
    if (progress) {
      const double elapsed = since(t_start);
      const double left = elapsed / (day - first_day + 1) * (fid.horizon_days - day);
      std::ostringstream line;
      line.setf(std::ios::fixed);
      line.precision(1);
      line << "day " << day << "/" << fid.horizon_days << "  ingrowth " << run.days.back().ingrowth_percent
           << " %  elapsed " << elapsed << " s  left ~" << left << " s";
      progress(line.str());
    }
  }
  run.evaluation.wall_time_s = since(t_start);
  return run;
}

const char* to_string(StimulusModel model) {
  return model == StimulusModel::kPoroelastic ? "poroelastic" : "elastic";
}

const char* to_string(StimulusBetweenUpdates rule) {
  return rule == StimulusBetweenUpdates::kExtrapolate ? "extrapolate" : "hold";
}

}  // namespace fgs::evaluate
