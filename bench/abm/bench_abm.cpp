// Days per second and peak memory of the lattice regeneration model on a lattice shaped like the
// paper's case: an ovine femoral defect at 0.1 mm with a 21 x 30 mm scaffold.
//
//   bench_abm [days=60] [fe_factor=5]       (threads: OMP_NUM_THREADS)
//
// Lattice 25 x 25 x 45 mm (250 x 250 x 450 sites): cortical tubes OD 21 / ID 15 mm over 7.5 mm at
// each end with marrow inside, a cubic strut scaffold (1.6 mm cells, 0.8 mm struts) of diameter
// 21 mm over the 30 mm gap, a 1 mm callus ring around everything, void outside. The stimulus favours
// mature bone except a cartilage band across the middle third and fibrous tissue in the callus ring,
// so every rule and cell type is exercised. Prints per-day times, cell counts and peak RSS.
#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "abm/regeneration_model.hpp"

namespace {

using fgs::core::Grid3;
using fgs::core::Label;

std::vector<std::uint8_t> paper_like_lattice(const Grid3& g, int bone_layers) {
  std::vector<std::uint8_t> lab(g.size(), std::uint8_t(Label::kVoid));
  const double cx = g.nx / 2.0, cy = g.ny / 2.0;
  const double r_marrow = 75, r_bone = 105, r_callus = 115;  // in sites
  const int period = 16, strut = 8;
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double r = std::hypot(i + 0.5 - cx, j + 0.5 - cy);
        const bool bone = k < bone_layers || k >= g.nz - bone_layers;
        Label l = Label::kVoid;
        if (r < r_callus && r >= r_bone) l = Label::kCallus;
        else if (r < r_bone && bone) l = r >= r_marrow ? Label::kCortical : Label::kMarrow;
        else if (r < r_bone) {
          const int a = i % period < strut, b = j % period < strut, c = (k - bone_layers) % period < strut;
          l = (a + b + c >= 2) ? Label::kScaffold : Label::kPore;
        }
        lab[g.index(i, j, k)] = std::uint8_t(l);
      }
  return lab;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  const int days = argc > 1 ? std::atoi(argv[1]) : 60;
  const int k = argc > 2 ? std::atoi(argv[2]) : 5;
  const Grid3 g{250, 250, 450, 0.1};
  const int bone_layers = 75;
  auto t0 = std::chrono::steady_clock::now();
  auto labels = paper_like_lattice(g, bone_layers);
  std::size_t cell_space = 0;
  for (auto l : labels)
    cell_space += l == std::uint8_t(Label::kPore) || l == std::uint8_t(Label::kCallus) ||
                  l == std::uint8_t(Label::kMarrow);
  fgs::abm::RegenerationModel model(g, std::move(labels), k);
  const auto seeded = model.seed_initial_cells();
  const double t_setup = seconds_since(t0);
  std::printf("lattice %d x %d x %d = %.1f M sites, %.2f M cell-space sites, fe_factor %d, threads %d\n",
              g.nx, g.ny, g.nz, g.size() / 1e6, cell_space / 1e6, k, omp_get_max_threads());
  std::printf("setup %.2f s; seeded %zu marrow + %zu periosteal MSCs\n", t_setup, seeded.marrow_cells,
              seeded.periosteal_cells);

  const Grid3& e = model.element_grid();
  std::vector<float> stim(e.size());
  const double r_bone = 10.5;
  for (int kk = 0; kk < e.nz; ++kk)
    for (int j = 0; j < e.ny; ++j)
      for (int i = 0; i < e.nx; ++i) {
        const auto c = e.center(i, j, kk);
        const double r = std::hypot(c[0] - 12.5, c[1] - 12.5);
        float s = 0.2f;
        if (r > r_bone) s = 4.0f;
        else if (c[2] > 15.0 + 7.5 && c[2] < 15.0 + 22.5) s = 2.0f;
        stim[e.index(i, j, kk)] = s;
      }

  double t_step = 0, t_metrics = 0, t_max = 0;
  for (int day = 1; day <= days; ++day) {
    auto t1 = std::chrono::steady_clock::now();
    model.step(day, day < 6 ? std::span<const float>() : std::span<const float>(stim));
    const double dt = seconds_since(t1);
    t_step += dt;
    t_max = std::max(t_max, dt);
    auto t2 = std::chrono::steady_clock::now();
    const auto m = model.metrics();
    t_metrics += seconds_since(t2);
    if (day % 10 == 0 || day == 1)
      std::printf("day %3d  step %.3f s  MSC %9zu  fib %8zu  chon %8zu  iOB %8zu  mOB %8zu  ingrowth %5.2f %%\n",
                  day, dt, m.cell_counts[1], m.cell_counts[2], m.cell_counts[3], m.cell_counts[4],
                  m.cell_counts[5], 100 * m.ingrowth);
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec) +
                     double(ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_stime.tv_usec);
  std::printf("mean step %.3f s/day (max %.3f), metrics %.3f s/day, %.2f days/s; peak RSS %.0f MiB\n",
              t_step / days, t_max, t_metrics / days, days / t_step, ru.ru_maxrss / 1024.0);
  std::printf("process CPU time %.1f s over %.1f s wall (setup included)\n", cpu, seconds_since(t0));
  return 0;
}
