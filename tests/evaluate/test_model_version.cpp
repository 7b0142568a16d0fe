// The model version guards every evaluation cache: a key carries evaluate::kModelVersion, so a value
// computed by an older model is never served for a newer one, but only if every commit that changes
// the numbers also changes the version. Two commits did not (their changes were within the solver
// tolerance). This test pins the numbers of a short production-path run of the tiny case to the
// version they were recorded under, so a change of the numbers without a new version fails here.
//
// After a deliberate change of the numbers: change kModelVersion (src/evaluate/model_version.hpp),
// then rewrite the record with
//   FGS_RECORD_MODEL_NUMBERS=1 build/tests/evaluate/test_evaluate --gtest_filter='ModelVersion.*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "evaluate/model_version.hpp"
#include "evaluate/regeneration.hpp"
#include "io/run_folder.hpp"
#include "tiny_case.hpp"

namespace {

using namespace fgs;

const char* const kRecord = FGS_SOURCE_DIR "/tests/evaluate/model_numbers.json";

// What a default evaluation computes, on the tiny case: the closure, the day-0 stress, and a 9-day
// poroelastic day loop with FE updates on days 3, 6, 9. The solver is MINRES at the production
// tolerance, as in full-size runs (the tiny size would otherwise get the direct solver). FE elements
// of 0.5 mm give the displacement block more than the 10 000 dofs below which its multigrid has no
// coarse level, so the coarse levels' arithmetic is in the numbers too.
std::vector<std::pair<std::string, double>> tiny_run_numbers() {
  evaluate::RegenerationOptions o;
  o.fidelity.horizon_days = 9;
  o.fidelity.fe_element_mm = 0.5;
  o.fidelity.first_fe_update_day = 3;
  o.fidelity.seed = 1;
  o.poro.linear_solver = fem::PoroLinearSolver::kMinres;
  std::size_t displacement_dofs = 0;
  o.on_poroelastic_problem = [&](int, const fem::PoroelasticProblem& p) { displacement_dofs = p.solid.force_N.size(); };
  const auto& c = test::tiny_case();
  const auto run = evaluate::run_regeneration(c, o);
  EXPECT_GT(displacement_dofs, 2u * std::size_t(fem::PoroelasticOptions{}.multigrid.coarse_max_dofs))
      << "the case no longer has a coarse multigrid level";
  const auto& ev = run.evaluation;
  std::vector<std::pair<std::string, double>> v = {
      {"porosity_model", ev.porosity_model},
      {"porosity_voxel", ev.porosity_voxel},
      {"day0_peak_von_mises_MPa", ev.peak_von_mises_MPa},
      {"day0_p99_von_mises_MPa", ev.p99_von_mises_MPa},
      {"day0_p999_von_mises_MPa", ev.p999_von_mises_MPa},
      {"displacement_dofs", double(displacement_dofs)},
  };
  for (const auto& d : run.days) {
    const std::string day = "day" + std::to_string(d.day) + "_";
    if (d.fe_update) {
      v.emplace_back(day + "mean_stimulus_pores", d.mean_stimulus_pores);
      v.emplace_back(day + "p99_von_mises_MPa", d.p99_von_mises_MPa);
      for (std::size_t b = 0; b < d.pore_band_fractions.size(); ++b)
        v.emplace_back(day + "pore_band_" + std::to_string(b), d.pore_band_fractions[b]);
    }
    if (d.day == ev.horizon_days) {
      v.emplace_back(day + "ingrowth_percent", d.ingrowth_percent);
      v.emplace_back(day + "immature_percent", d.immature_percent);
      for (std::size_t k = 0; k < d.cells.size(); ++k) v.emplace_back(day + "cells_" + std::to_string(k), double(d.cells[k]));
    }
  }
  return v;
}

bool same_number(double a, double b) {
  // Last-bit differences (another BLAS kernel on another CPU) stay far inside 1e-9 relative; a change
  // of the iterate within the MINRES tolerance moves these values by 1e-6 or more.
  return a == b || std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

}  // namespace

TEST(ModelVersion, TheNumbersOfATinyRunArePinnedToTheModelVersion) {
  const auto numbers = tiny_run_numbers();
  ASSERT_FALSE(numbers.empty());

  if (std::getenv("FGS_RECORD_MODEL_NUMBERS") != nullptr) {
    nlohmann::ordered_json j;
    j["model_version"] = evaluate::kModelVersion;
    for (const auto& [name, value] : numbers) j["numbers"][name] = value;
    io::write_file_atomic(kRecord, j.dump(2) + "\n");
    GTEST_SKIP() << "recorded " << numbers.size() << " numbers for model version " << evaluate::kModelVersion
                 << " in " << kRecord;
  }

  std::ifstream in(kRecord);
  ASSERT_TRUE(in) << kRecord << " is missing";
  const auto record = nlohmann::json::parse(in);
  const std::string recorded_version = record.at("model_version");
  const auto& recorded = record.at("numbers");

  std::ostringstream diff;
  int differing = 0;
  for (const auto& [name, value] : numbers) {
    const bool known = recorded.contains(name);
    if (known && same_number(recorded.at(name).get<double>(), value)) continue;
    if (++differing <= 8)
      diff << "\n  " << name << ": recorded " << (known ? recorded.at(name).dump() : "(none)") << ", now "
           << nlohmann::json(value).dump();
  }
  for (const auto& [name, value] : recorded.items()) {
    if (std::any_of(numbers.begin(), numbers.end(), [&](const auto& n) { return n.first == name; })) continue;
    if (++differing <= 8) diff << "\n  " << name << ": recorded " << value.dump() << ", now (none)";
  }

  if (recorded_version == evaluate::kModelVersion) {
    EXPECT_EQ(differing, 0) << differing << " numbers of the tiny run differ from those recorded for model version "
                            << recorded_version << ":" << diff.str()
                            << "\nA commit that changes an evaluation's numbers must change kModelVersion "
                               "(src/evaluate/model_version.hpp), or caches from older builds serve stale "
                               "values; then record the new numbers (see this test's header).";
  } else {
    ADD_FAILURE() << kRecord << " holds the numbers of model version " << recorded_version << ", this build is "
                  << evaluate::kModelVersion << " (" << differing
                  << " numbers differ): record them for the new version (see this test's header).";
  }
}
