// fgscaffold evaluate <design.toml>: coupled FE + agent-based bone regeneration in the plated defect.
//
//   fgscaffold evaluate designs/axial_type2.toml --days 150
//   fgscaffold evaluate designs/axial_type2.toml --days 60 --replicates 3 --element-mm 1.0
//
// Steps: 1 read design and defect (strict), 2 porosity closure and defect lattice, 3 day-0 stress,
// 4 the day loop (FE every 3 days from day 6, cells every day), 5 replicates with seeds S, S+1, ...,
// 6 evaluation.json, timeseries.csv, tissue maps at the snapshot days, ingrowth curve, manifest.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

#include "abm/rules.hpp"
#include "cli/command.hpp"
#include "cli/fe_resolution.hpp"
#include "cli/option_checks.hpp"
#include "cli/progress.hpp"
#include "core/error.hpp"
#include "core/fault.hpp"
#include "core/memory.hpp"
#include "core/stop.hpp"
#include "evaluate/preflight.hpp"
#include "evaluate/regeneration.hpp"
#include "evaluate/checkpoint.hpp"
#include "evaluate/model_version.hpp"
#include "io/csv.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"
#include "io/report.hpp"
#include "io/run_folder.hpp"
#include "io/strict_toml.hpp"
#include "io/vti.hpp"
#include "plot/line_plot.hpp"
#include "plot/map.hpp"

namespace fgs::cli {
namespace {

// The fidelity's defaults are evaluate::Fidelity's; the options below only name them on the command line.
struct EvaluateOptions {
  std::string defect = kDefaultDefect;
  int days = evaluate::Fidelity{}.horizon_days;
  int replicates = 1;
  double element_mm = evaluate::Fidelity{}.fe_element_mm;
  int fe_every_days = evaluate::Fidelity{}.fe_update_every_days;
  int first_fe_day = evaluate::Fidelity{}.first_fe_update_day;
  double fe_tolerance = evaluate::Fidelity{}.fe_update_tolerance;
  int fe_max_days = evaluate::Fidelity{}.fe_update_max_days;
  std::string between_updates = evaluate::to_string(evaluate::Fidelity{}.between_updates);
  int ramp_steps = evaluate::RegenerationOptions{}.ramp_steps;
  std::string ramp_scheme = fem::to_string(evaluate::RegenerationOptions{}.poro.time_scheme);
  double minres_tolerance = evaluate::RegenerationOptions{}.poro.relative_tolerance;
  std::vector<int> snapshot_days{30, 60, 90, 120, 150};
  std::string strain = "tensor";
  std::string velocity = "darcy";
  std::string stimulus = evaluate::to_string(evaluate::Fidelity{}.stimulus);
  int checkpoint_every = 10;
  std::vector<int> vti_days;
  bool fresh = false;
  const CLI::Option* snapshot_option = nullptr;  // to tell explicit day lists from the defaults
  const CLI::Option* vti_option = nullptr;
};

// Tissue-map colours of the paper (Figures 4–5), by evaluate::map code.
const std::vector<plot::Rgb> kPalette{
    {255, 255, 255},  // empty pore / callus space
    {0, 0, 0},        // scaffold
    {80, 80, 80},     // bone (cortical)
    {40, 170, 60},    // MSC
    {230, 190, 30},   // mature osteoblast
    {200, 200, 200},  // immature osteoblast
    {220, 40, 40},    // chondrocyte
    {40, 80, 220},    // fibroblast
    {238, 242, 246},  // outside the model
    {140, 140, 160},  // plate / screw
    {252, 236, 236},  // marrow without cells
};
const std::vector<std::string> kLegend{"empty",        "scaffold",  "bone",        "MSC",
                                       "mature OB",    "immature OB", "chondrocyte", "fibroblast",
                                       "",             "plate/screw", "marrow"};

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}
double sd_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

/// The lattice around the defect (defect layers +- 5 mm) as a .vti: labels and cells per site.
std::string lattice_window_vti(const defect::DefectModel& model, const std::vector<std::uint8_t>& cells) {
  const core::Grid3& g = model.lattice;
  const int margin = int(std::lround(5.0 / g.h));
  const int k0 = std::max(0, model.defect_k0 - margin), k1 = std::min(g.nz, model.defect_k1 + margin);
  core::Grid3 w = g;
  w.nz = k1 - k0;
  w.origin[2] = g.origin[2] + k0 * g.h;
  const std::size_t layer = std::size_t(g.nx) * g.ny;
  std::vector<std::uint8_t> labels(model.labels.begin() + k0 * layer, model.labels.begin() + k1 * layer);
  std::vector<std::uint8_t> window(cells.begin() + k0 * layer, cells.begin() + k1 * layer);
  return io::encode_vti(w, {{"label", &labels, 1}, {"cell", &window, 1}});
}

/// evaluation.json's "regional": the bins (first replicate's; every replicate has the same) and, on
/// the days of "ingrowth" (every 30th and the last), each bin's ingrowth and the front depths, means
/// over the replicates.
nlohmann::json regional_json(const std::vector<evaluate::RegenerationRun>& runs, int horizon) {
  using evaluate::RegionKind;
  const auto& first = runs.front().regional;
  nlohmann::json out;
  out["definition"] =
      "mature-bone pore sites / pore sites of each region, percent (the global ingrowth restricted to "
      "it); end: distance of the site from the nearest bone end face, end_distal / end_proximal: the "
      "same for the sites nearer that face, row: unit-cell rows along the axis from the distal end, "
      "ring: radius from the scaffold axis (docs/model.md)";
  out["front_depth_definition"] =
      "far edge of the farthest end_distal / end_proximal bin (from that face) whose ingrowth is >= "
      "front_threshold_percent; 0 if none";
  out["front_threshold_percent"] = 100.0 * first.front_threshold;
  out["mean_over_replicates"] = runs.size();
  nlohmann::json bins = nlohmann::json::object();
  for (int kind = 0; kind < evaluate::kNumRegionKinds; ++kind) bins[evaluate::to_string(RegionKind(kind))] = nlohmann::json::array();
  for (const auto& b : first.bins)
    bins[evaluate::to_string(b.kind)].push_back({{"lo_mm", b.lo_mm}, {"hi_mm", b.hi_mm}, {"pore_sites", b.pore_sites}});
  out["bins"] = std::move(bins);
  nlohmann::json days = nlohmann::json::array();
  const double n = double(runs.size());
  for (int d = 0; d <= horizon; ++d) {
    if (!(d % 30 == 0 || d == horizon)) continue;
    nlohmann::json values = nlohmann::json::object();
    for (int kind = 0; kind < evaluate::kNumRegionKinds; ++kind) values[evaluate::to_string(RegionKind(kind))] = nlohmann::json::array();
    for (std::size_t b = 0; b < first.bins.size(); ++b) {
      double sum = 0;
      for (const auto& r : runs) sum += r.regional.ingrowth_percent(std::size_t(d), b);
      values[evaluate::to_string(first.bins[b].kind)].push_back(sum / n);
    }
    double distal = 0, proximal = 0;
    for (const auto& r : runs) {
      distal += r.regional.front_depth_mm(std::size_t(d), RegionKind::kDistal) / n;
      proximal += r.regional.front_depth_mm(std::size_t(d), RegionKind::kProximal) / n;
    }
    days.push_back({{"day", d}, {"ingrowth_percent", std::move(values)},
                    {"front_depth_mm", {{"distal", distal}, {"proximal", proximal}}}});
  }
  out["days"] = std::move(days);
  return out;
}

int run_evaluate(const CommonOptions& common, const EvaluateOptions& opt) {
  // 1. Inputs.
  const geometry::Design design = io::load_design(common.input);
  const defect::DefectSpec spec = io::load_defect(opt.defect);
  // --days and --replicates are checked by their flags; the element size by the lattice it must tile.
  fe_factor_for(spec, opt.element_mm);
  for (auto [option, list] : {std::pair{opt.snapshot_option, &opt.snapshot_days}, std::pair{opt.vti_option, &opt.vti_days}})
    if (option && option->count() > 0)
      for (int d : *list)
        if (d > opt.days)
          throw core::InputError("", option->get_name(), std::to_string(d),
                                 "must be a day of the run, <= --days (" + std::to_string(opt.days) + ")");
  evaluate::RegenerationOptions ro;
  ro.fidelity.horizon_days = opt.days;
  ro.fidelity.fe_element_mm = opt.element_mm;
  ro.fidelity.lattice_mm = spec.mesh.lattice_mm;
  ro.fidelity.fe_update_every_days = opt.fe_every_days;
  ro.fidelity.first_fe_update_day = opt.first_fe_day;
  ro.fidelity.fe_update_tolerance = opt.fe_tolerance;
  ro.fidelity.fe_update_max_days = opt.fe_max_days;
  ro.fidelity.between_updates = opt.between_updates == evaluate::to_string(evaluate::StimulusBetweenUpdates::kExtrapolate)
                                    ? evaluate::StimulusBetweenUpdates::kExtrapolate
                                    : evaluate::StimulusBetweenUpdates::kHold;
  ro.ramp_steps = opt.ramp_steps;
  ro.poro.relative_tolerance = opt.minres_tolerance;
  ro.poro.time_scheme = opt.ramp_scheme == fem::to_string(fem::PoroTimeScheme::kBdf2) ? fem::PoroTimeScheme::kBdf2
                                                                                    : fem::PoroTimeScheme::kBackwardEuler;
  ro.elastic.threads = common.threads;
  ro.poro.strain = opt.strain == "engineering" ? fem::ShearStrainDefinition::kEngineering
                                               : fem::ShearStrainDefinition::kTensor;
  ro.fidelity.stimulus = opt.stimulus == "poroelastic" ? evaluate::StimulusModel::kPoroelastic
                                                       : evaluate::StimulusModel::kElasticDrained;
  ro.poro.velocity = opt.velocity == "seepage" ? fem::FluidVelocity::kSeepage : fem::FluidVelocity::kDarcyFlux;
  for (int d : opt.snapshot_days)
    if (d >= 0 && d <= opt.days) ro.snapshot_days.push_back(d);
  // The options own their rules; a broken one is named by the flag that set it.
  throw_as_flag(ro.validate(), {{"horizon_days", "--days"},
                                {"fe_element_mm", "--element-mm"},
                                {"fe_update_every_days", "--fe-every-days"},
                                {"first_fe_update_day", "--first-fe-day"},
                                {"fe_update_tolerance", "--fe-tolerance"},
                                {"fe_update_max_days", "--fe-max-days"},
                                {"ramp_steps", "--ramp-steps"},
                                {"poro.relative_tolerance", "--minres-tolerance"}});
  const evaluate::InputFiles files{common.input, opt.defect, ""};
  evaluate::check_design_fits_defect(design, spec, files);
  evaluate::check_memory(evaluate::estimate_evaluation(design, spec, ro.fidelity, opt.checkpoint_every > 0,
                                                       int(opt.vti_days.size())),
                         core::memory_limit_bytes(), files);
  // Held to the end: a second process on this run folder or its checkpoints is refused.
  const io::RunLock lock(common.run_dir());

  // 2. Closure and lattice.
  progress(common, "evaluate " + design.name + ": porosity closure and defect lattice");
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  const auto t_case = Clock::now();
  const evaluate::ScaffoldCase c = evaluate::build_case(design, spec);
  const double case_s = seconds_since(t_case);
  double io_s = 0;  // checkpoints, lattice snapshots and the run folder's files
  if (!c.feasible) throw core::InputError(common.input, "", "", "design infeasible: " + c.infeasible_reason);

  // 3–5. Day loop per replicate, checkpointed beside the run folder: an interrupted run started again
  // with the same inputs and model version resumes from its last checkpoint (the key covers everything
  // but the horizon).
  const std::filesystem::path checkpoint_dir = common.run_dir().string() + ".checkpoint";
  std::ostringstream key_text;
  key_text << evaluate::kModelVersion << '|' << io::design_to_toml(design) << io::defect_to_json(spec).dump() << opt.element_mm << '|'
           << opt.fe_every_days << '|' << opt.first_fe_day << '|' << opt.fe_tolerance << '|' << opt.fe_max_days << '|' << opt.ramp_steps << '|' << opt.ramp_scheme << '|' << opt.minres_tolerance << '|' << opt.between_updates << '|' << opt.stimulus << '|' << opt.strain << '|' << opt.velocity << '|';
  for (int d : ro.snapshot_days) key_text << d << ',';
  std::vector<evaluate::RegenerationRun> runs;
  std::vector<std::pair<int, std::string>> lattice_vti;  // (day, .vti bytes) of the first replicate
  Progress bar(common, "evaluate " + design.name, double(opt.days) * opt.replicates, "days");
  for (int r = 0; r < opt.replicates; ++r) {
    ro.fidelity.seed = common.seed + std::uint64_t(r);
    const std::string tag = opt.replicates > 1 ? " [replicate " + std::to_string(r + 1) + "/" +
                                                     std::to_string(opt.replicates) + "]"
                                               : "";
    const std::string key = evaluate::stable_hash(key_text.str() + "seed=" + std::to_string(ro.fidelity.seed));
    const std::filesystem::path file = checkpoint_dir / ("seed_" + std::to_string(ro.fidelity.seed) + ".bin");
    std::optional<evaluate::RegenerationState> state;
    if (!opt.fresh && std::filesystem::exists(file)) {
      state = evaluate::decode_checkpoint(io::read_file(file), key);
      if (state && state->day > opt.days) state.reset();
      if (state) bar.message("evaluate " + design.name + tag + ": resuming from day " + std::to_string(state->day));
    }
    evaluate::CheckpointHooks hooks;
    hooks.every_days = opt.checkpoint_every;
    hooks.resume = state ? &*state : nullptr;
    hooks.save = [&](const evaluate::RegenerationState& st) {
      const auto t = Clock::now();
      io::write_file_atomic(file, evaluate::encode_checkpoint(st, key));
      io_s += seconds_since(t);
      core::fault_point("checkpoint.saved");
    };
    hooks.should_stop = [] { return core::stop_requested(); };
    if (r == 0) {
      hooks.lattice_days = opt.vti_days;
      hooks.lattice = [&](int day, const std::vector<std::uint8_t>& cells) {
        const auto t = Clock::now();
        lattice_vti.emplace_back(day, lattice_window_vti(c.model, cells));
        io_s += seconds_since(t);
      };
    }
    runs.push_back(evaluate::run_regeneration(
        c, ro,
        [&](const std::string& line) {
          int day = 0;  // the day loop's lines start "day D/H"
          if (std::sscanf(line.c_str(), "day %d/", &day) == 1) bar.update(double(r) * opt.days + day, line + tag);
          else bar.note(line + tag);
        },
        hooks));
    if (runs.back().status != core::SolveStatus::kConverged)
      throw std::runtime_error(common.input + ": replicate " + std::to_string(r) + ": " + runs.back().failure);
  }
  bar.finish();
  progress(common, "evaluate " + design.name + ": done", true);

  // 6. Outputs.
  const auto t_out = Clock::now();
  io::RunFolder run(common.run_dir());
  const auto& first = runs.front();
  io::CsvWriter ts({"day", "replicate", "ingrowth_percent", "immature_percent", "msc", "fibroblast",
                    "chondrocyte", "immature_osteoblast", "mature_osteoblast", "pore_granulation",
                    "pore_fibrous", "pore_cartilage", "pore_immature_bone", "pore_mature_bone", "fe_update",
                    "scaffold_peak_von_mises_MPa", "scaffold_p99_von_mises_MPa", "mean_stimulus_pores", "pore_band_resorption",
                    "pore_band_mature_bone", "pore_band_immature_bone", "pore_band_cartilage",
                    "pore_band_fibrous", "front_depth_distal_mm", "front_depth_proximal_mm",
                    "stimulus_band_error"});
  for (std::size_t r = 0; r < runs.size(); ++r)
    for (std::size_t i = 0; i < runs[r].days.size(); ++i) {
      const auto& d = runs[r].days[i];
      const auto& reg = runs[r].regional;
      ts.add_row({std::int64_t(d.day), std::int64_t(r), d.ingrowth_percent, d.immature_percent,
                  std::int64_t(d.cells[1]), std::int64_t(d.cells[2]), std::int64_t(d.cells[3]),
                  std::int64_t(d.cells[4]), std::int64_t(d.cells[5]), d.scaffold_tissue[0],
                  d.scaffold_tissue[1], d.scaffold_tissue[2], d.scaffold_tissue[3], d.scaffold_tissue[4],
                  std::int64_t(d.fe_update), d.peak_von_mises_MPa, d.p99_von_mises_MPa, d.mean_stimulus_pores,
                  d.pore_band_fractions[0], d.pore_band_fractions[1], d.pore_band_fractions[2],
                  d.pore_band_fractions[3], d.pore_band_fractions[4],
                  reg.front_depth_mm(i, evaluate::RegionKind::kDistal),
                  reg.front_depth_mm(i, evaluate::RegionKind::kProximal), d.band_error});
    }
  run.write("timeseries.csv", ts.str());
  // Where bone grows, in long format (one row per day, replicate and region): the number of bins
  // depends on the design (rows) and the defect, so wide columns would differ between designs.
  io::CsvWriter regional_csv({"day", "replicate", "kind", "bin", "lo_mm", "hi_mm", "pore_sites",
                              "mature_sites", "ingrowth_percent"});
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto& reg = runs[r].regional;
    for (std::size_t i = 0; i < reg.days(); ++i)
      for (std::size_t b = 0; b < reg.bins.size(); ++b) {
        const auto& bin = reg.bins[b];
        regional_csv.add_row({std::int64_t(runs[r].days[i].day), std::int64_t(r), std::string(evaluate::to_string(bin.kind)),
                              std::int64_t(bin.index), bin.lo_mm, bin.hi_mm, std::int64_t(bin.pore_sites),
                              std::int64_t(reg.mature[i * reg.bins.size() + b]), reg.ingrowth_percent(i, b)});
      }
  }
  run.write("regional.csv", regional_csv.str());

  // Ingrowth curve (mean over replicates) and tissue maps of the first replicate.
  std::vector<double> days, mean_ing, mean_imm;
  nlohmann::json per_day = nlohmann::json::array();
  for (int d = 0; d <= opt.days; ++d) {
    std::vector<double> ing, imm;
    for (const auto& rr : runs) {
      ing.push_back(rr.evaluation.ingrowth_percent[d]);
      imm.push_back(rr.evaluation.immature_percent[d]);
    }
    days.push_back(d);
    mean_ing.push_back(mean_of(ing));
    mean_imm.push_back(mean_of(imm));
    if (d % 30 == 0 || d == opt.days)
      per_day.push_back({{"day", d}, {"ingrowth_percent_mean", mean_of(ing)}, {"ingrowth_percent_sd", sd_of(ing)},
                         {"immature_percent_mean", mean_of(imm)}, {"immature_percent_sd", sd_of(imm)}});
  }
  nlohmann::json regional = regional_json(runs, opt.days);
  plot::PlotSpec ps;
  ps.title = design.name + ": bone ingrowth";
  ps.x_label = "day";
  ps.y_label = "% of scaffold pore volume";
  ps.x_min = 0;
  ps.y_min = 0;
  const std::vector<plot::Series> series{{"mature bone", days, mean_ing, {200, 150, 0}, false, true},
                                         {"immature bone", days, mean_imm, {120, 120, 120}, false, true}};
  for (plot::Format f : {plot::Format::kPng, plot::Format::kSvg, plot::Format::kPdf})
    run.write(std::string("ingrowth.") + plot::extension(f), plot::line_plot(series, ps, f));
  for (const auto& s : first.snapshots) {
    const bool xz = s.plane == evaluate::SectionPlane::kXZ;
    char name[64];
    std::snprintf(name, sizeof name, "tissue_%s_day%03d.png", xz ? "xz" : "yz", s.day);
    char at[32];
    std::snprintf(at, sizeof at, "%.2f", s.offset_mm);  // a site centre: to 0.01 mm
    const std::string where = std::string(xz ? "x-z plane at y = " : "y-z plane at x = ") + at +
                              " mm (through pore centres), " + (xz ? "+x right (lateral)" : "+y right") +
                              ", proximal up";
    run.write(name, plot::category_map(s.codes, s.width, s.height, kPalette, kLegend,
                                       {design.name + ", day " + std::to_string(s.day), 2, spec.mesh.lattice_mm,
                                        where},
                                       plot::Format::kPng));
  }

  for (const auto& [day, bytes] : lattice_vti) {
    char name[64];
    std::snprintf(name, sizeof name, "lattice_day%03d.vti", day);
    run.write(name, bytes);
  }

  nlohmann::json out;
  out["design"] = design.name;
  out["defect"] = spec.name;
  out["horizon_days"] = opt.days;
  out["replicates"] = opt.replicates;
  out["seeds"] = nlohmann::json::array();
  for (int r = 0; r < opt.replicates; ++r) out["seeds"].push_back(common.seed + std::uint64_t(r));
  out["fe_element_mm"] = opt.element_mm;
  out["lattice_mm"] = spec.mesh.lattice_mm;
  out["ingrowth"] = per_day;
  out["ingrowth_definition"] = "mature-bone pore sites / scaffold pore sites, percent";
  out["regional"] = std::move(regional);
  out["porosity"] = {{"target", first.evaluation.porosity_target}, {"model", first.evaluation.porosity_model},
                     {"voxel_in_defect", first.evaluation.porosity_voxel}};
  out["day0_scaffold_von_mises"] = {{"max_MPa", first.evaluation.peak_von_mises_MPa},
                                    {"p99_MPa", first.evaluation.p99_von_mises_MPa},
                                    {"p999_MPa", first.evaluation.p999_von_mises_MPa}};
  out["options"] = {{"strain", opt.strain}, {"fluid_velocity", opt.velocity}, {"stimulus", opt.stimulus}};
  io_s += seconds_since(t_out);
  // FE, ABM and setup (day-0 stress) of the first replicate; closure + lattice and I/O of the whole run.
  out["timing_s"] = {{"fe", first.fe_s}, {"abm", first.abm_s}, {"setup", first.setup_s},
                     {"total_per_replicate", first.evaluation.wall_time_s}, {"case_build", case_s}, {"io", io_s}};
  out["fe_solves"] = first.fe_solves;
  out["seeded_msc"] = {{"marrow", first.seeded.marrow_cells},
                       {"periosteum", first.seeded.periosteal_cells},
                       {"cortical_end_faces", first.seeded.end_face_cells}};
  out["units"] = {{"stress", "MPa"}, {"length", "mm"}, {"time", "day"}};
  run.write_json("evaluation.json", out);
  run.write_manifest("evaluate", {{"design", common.input}, {"defect", opt.defect}, {"days", opt.days},
                                  {"replicates", opt.replicates}, {"element_mm", opt.element_mm},
                                  {"fe_every_days", opt.fe_every_days}, {"first_fe_day", opt.first_fe_day},
                                  {"fe_tolerance", opt.fe_tolerance}, {"fe_max_days", opt.fe_max_days},
                                  {"ramp_steps", opt.ramp_steps}, {"ramp_scheme", opt.ramp_scheme},
                                  {"minres_tolerance", opt.minres_tolerance},
                                  {"stimulus_between_updates", opt.between_updates},
                                  {"seed", common.seed}, {"threads", common.threads}});
  if (const std::string e = io::write_report_or_error(run.staging_dir()); !e.empty())
    std::fprintf(stderr, "warning: %s\n", e.c_str());
  run.commit();
  std::error_code ec;
  std::filesystem::remove_all(checkpoint_dir, ec);  // the finished run supersedes its checkpoints
  if (!common.quiet) std::printf("%s\n", run.final_dir().string().c_str());
  return 0;
}

const bool registered = register_command(
    {"evaluate", "coupled FE + agent-based bone regeneration of a design in the plated defect",
     [](CLI::App& app) -> Runner {
       auto opt = std::make_shared<EvaluateOptions>();
       app.add_option("--defect", opt->defect, "defect file")->capture_default_str();
       app.add_option("--days", opt->days, "days to simulate")
           ->check(integer_in("--days", 0, evaluate::Fidelity::kMaxHorizonDays))->capture_default_str();
       app.add_option("--replicates", opt->replicates, "seeds to run (seed, seed+1, ...)")
           ->check(integer_in("--replicates", 1, 100))->capture_default_str();
       app.add_option("--element-mm", opt->element_mm, "FE element edge [mm] (lattice multiple)")
           ->check(finite_number("--element-mm"))->capture_default_str();
       app.add_option("--fe-every-days", opt->fe_every_days, "days between FE updates (the paper: 1; the group's public code: 3)")
           ->capture_default_str();
       app.add_option("--first-fe-day", opt->first_fe_day, "day of the first FE update")->capture_default_str();
       app.add_option("--fe-tolerance", opt->fe_tolerance,
                      "adaptive FE interval: the band error to hold (fraction of pore sites in a wrong stimulus band; 0: every --fe-every-days)")
           ->check(finite_number("--fe-tolerance"))->capture_default_str();
       app.add_option("--fe-max-days", opt->fe_max_days, "longest adaptive FE interval [days]")->capture_default_str();
       app.add_option("--between-updates", opt->between_updates,
                      "stimulus between FE updates: hold (the last update's) or extrapolate (along the last two updates)")
           ->check(one_of("--between-updates", {evaluate::to_string(evaluate::StimulusBetweenUpdates::kHold),
                                                evaluate::to_string(evaluate::StimulusBetweenUpdates::kExtrapolate)}))
           ->capture_default_str();
       app.add_option("--ramp-steps", opt->ramp_steps, "time steps over the 1 s load ramp of each poroelastic update")
           ->capture_default_str();
       app.add_option("--ramp-scheme", opt->ramp_scheme, "time scheme of the ramp steps: euler (backward, first order) or bdf2 (second order)")
           ->check(one_of("--ramp-scheme", {fem::to_string(fem::PoroTimeScheme::kBackwardEuler),
                                             fem::to_string(fem::PoroTimeScheme::kBdf2)}))->capture_default_str();
       app.add_option("--minres-tolerance", opt->minres_tolerance,
                      "relative tolerance of the poroelastic MINRES solves (day-150 values resolve to ~0.5 points at the default, ~0.1 at 1e-5)")
           ->check(finite_number("--minres-tolerance"))->capture_default_str();
       opt->snapshot_option = app.add_option("--snapshot-days", opt->snapshot_days, "days of the tissue maps")
                               ->delimiter(',')->check(integer_in("--snapshot-days", 0, evaluate::Fidelity::kMaxHorizonDays))->capture_default_str();
       app.add_option("--strain", opt->strain, "octahedral shear strain definition")
           ->check(one_of("--strain", {"tensor", "engineering"}))->capture_default_str();
       app.add_option("--fluid-velocity", opt->velocity, "fluid velocity definition")
           ->check(one_of("--fluid-velocity", {"darcy", "seepage"}))->capture_default_str();
       app.add_option("--stimulus", opt->stimulus, "FE model of the stimulus: poroelastic (the paper's) or elastic (drained, v = 0; FE updates ~5x cheaper)")
           ->check(one_of("--stimulus", {"elastic", "poroelastic"}))->capture_default_str();
       app.add_option("--checkpoint-every", opt->checkpoint_every, "days between checkpoints (0: none)")
           ->check(integer_in("--checkpoint-every", 0, 10000))->capture_default_str();
       opt->vti_option = app.add_option("--vti-days", opt->vti_days, "days whose lattice (labels, cells) is written as .vti")
                          ->delimiter(',')->check(integer_in("--vti-days", 0, evaluate::Fidelity::kMaxHorizonDays));
       app.add_flag("--fresh", opt->fresh, "ignore an existing checkpoint and start from day 0");
       return [opt](const CommonOptions& common) { return run_evaluate(common, *opt); };
     }});

}  // namespace
}  // namespace fgs::cli
