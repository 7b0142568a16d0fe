// Benchmark: load + porosity closure (with its voxel check) + voxelisation of the six paper designs
// at 0.1 mm, and the STL mesh apart. Median of --repeat runs per design; cpu_s is the process CPU
// time (all threads) of close + voxelise, a load-independent figure.
//
//   build/bench/generate/bench_generate [--threads N] [--repeat R] [--voxel-mm H] [design.toml ...]
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "geometry/lattice.hpp"
#include "geometry/voxel_mesh.hpp"
#include "io/design_io.hpp"
#include "porosity/closure.hpp"

using namespace fgs;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  int threads = 2, repeat = 3;
  double h = 0.1;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--voxel-mm" && i + 1 < argc) h = std::atof(argv[++i]);
    else files.push_back(a);
  }
  if (files.empty())
    for (const char* n : {"axial_uniform", "axial_type1", "axial_type2", "radial_uniform", "radial_type1", "radial_type2"})
      files.push_back(std::string(FGS_SOURCE_DIR) + "/designs/" + n + ".toml");
  omp_set_num_threads(threads);
  std::printf("threads %d, voxel %.3f mm, median of %d\n", threads, h, repeat);
  std::printf("%-20s %9s %9s %9s %9s %9s %9s %11s %8s %9s\n", "design", "close_s", "voxel_s", "total_s", "cpu_s", "model",
              "voxel", "voxels", "MB", "stl_s");
  for (const auto& f : files) {
    std::vector<double> tc, tv, tt, ts, cpu;
    double model = 0, voxel = 0;
    std::size_t n = 0;
    for (int r = 0; r < repeat; ++r) {
      const auto t0 = Clock::now();
      const std::clock_t c0 = std::clock();
      const geometry::Design d = io::load_design(f);
      porosity::ClosureOptions opt;
      opt.voxel_mm = h;
      auto res = porosity::close(d, opt);
      tc.push_back(since(t0));
      if (res.status != core::SolveStatus::kConverged) {
        std::printf("%s: %s %s\n", d.name.c_str(), core::to_string(res.status), res.infeasible_rule.c_str());
        return 1;
      }
      // The generate command voxelises once more for its outputs: time that too.
      const auto t1 = Clock::now();
      const auto grid = geometry::scaffold_grid(res.solved, h);
      std::vector<std::uint8_t> labels(grid.size(), 0);
      geometry::voxelize(res.solved, grid, labels);
      tv.push_back(since(t1));
      tt.push_back(since(t0));
      cpu.push_back(double(std::clock() - c0) / CLOCKS_PER_SEC);
      model = res.model_porosity;
      voxel = geometry::count_labels(labels).porosity();
      n = labels.size();
      if (r == 0) {
        const auto t2 = Clock::now();
        const auto mesh = geometry::mesh_voxels(grid, labels, std::uint8_t(core::Label::kScaffold));
        ts.push_back(since(t2));
      }
    }
    const std::string name = f.substr(f.find_last_of('/') + 1);
    std::printf("%-20s %9.3f %9.3f %9.3f %9.3f %9.5f %9.5f %11zu %8.1f %9.3f\n", name.c_str(), median(tc), median(tv),
                median(tt), median(cpu), model, voxel, n, double(n) / (1 << 20), ts.empty() ? 0.0 : ts[0]);
  }
  return 0;
}
