// The regeneration model on the project's own plated-defect lattice: bone ends and seeding found from
// the labels, then days per second and peak memory.
//
//   bench_abm_defect <design.toml> <defect.toml> [days=30] [fe_factor=5] [marrow_depth_mm=0]
//   (threads: OMP_NUM_THREADS; marrow_depth_mm > 0 sets AbmOptions::marrow_depth_mm)
//
// No FE is solved: the stimulus is a fixed field (S = 0.3, mature bone, in every element from day 6),
// so this measures the cells only. Prints the label counts, the bone ends, the seeded cells, per-day
// times every 10 days and the peak RSS.
#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "abm/regeneration_model.hpp"
#include "evaluate/scaffold_case.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_abm_defect <design.toml> <defect.toml> [days] [fe_factor] [marrow_depth_mm]\n");
    return 2;
  }
  const int days = argc > 3 ? std::atoi(argv[3]) : 30;
  const int k = argc > 4 ? std::atoi(argv[4]) : 5;
  const double marrow_depth = argc > 5 ? std::atof(argv[5]) : 0.0;
  using namespace fgs;
  auto t0 = std::chrono::steady_clock::now();
  const auto design = io::load_design(argv[1]);
  const auto spec = io::load_defect(argv[2]);
  const evaluate::ScaffoldCase c = evaluate::build_case(design, spec);
  if (!c.feasible) {
    std::fprintf(stderr, "infeasible design: %s\n", c.infeasible_reason.c_str());
    return 1;
  }
  const double t_case = seconds_since(t0);
  const auto& g = c.model.lattice;
  const auto counts = c.model.label_counts();
  std::printf("lattice %d x %d x %d = %.1f M sites (case built in %.1f s); labels void %zu pore %zu "
              "scaffold %zu callus %zu cortical %zu marrow %zu plate %zu screw %zu\n",
              g.nx, g.ny, g.nz, g.size() / 1e6, t_case, counts[0], counts[1], counts[2], counts[3],
              counts[4], counts[5], counts[6], counts[7]);

  t0 = std::chrono::steady_clock::now();
  abm::AbmOptions options;
  options.marrow_depth_mm = marrow_depth;
  abm::RegenerationModel model(g, c.model.labels, k, options);
  const abm::SeedSummary seeded = model.seed_initial_cells();
  std::printf("model + seeding %.2f s, threads %d; bone ends:", seconds_since(t0), omp_get_max_threads());
  for (const auto& e : seeded.ends) std::printf(" layer %d (dir %+d)", e.layer, e.direction);
  std::printf(" [defect layers %d..%d]; seeded %zu marrow + %zu periosteal MSCs\n", c.model.defect_k0,
              c.model.defect_k1 - 1, seeded.marrow_cells, seeded.periosteal_cells);

  const std::vector<float> stim(model.element_grid().size(), 0.3f);
  double t_step = 0;
  for (int day = 1; day <= days; ++day) {
    const auto t1 = std::chrono::steady_clock::now();
    model.step(day, day < 6 ? std::span<const float>() : std::span<const float>(stim));
    const double dt = seconds_since(t1);
    t_step += dt;
    if (day % 10 == 0 || day == 1) {
      const auto m = model.metrics();
      std::printf("day %3d  step %.3f s  MSC %9zu  mOB %9zu  ingrowth %5.2f %%  immature %5.2f %%\n", day, dt,
                  m.cell_counts[1], m.cell_counts[5], 100 * m.ingrowth, 100 * m.immature_fraction);
    }
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec);
  std::printf("mean step %.3f s/day over %d days; process user CPU %.1f s; peak RSS %.0f MiB\n",
              days > 0 ? t_step / days : 0.0, days, cpu, ru.ru_maxrss / 1024.0);
  return 0;
}
