#pragma once
/// A poroelastic problem of the evaluator stored to a file, for solver studies outside the evaluation
/// loop: bench_defect --write-poro writes it, PoroBench.DISABLED_StoredModelStudy
/// (tests/fem/test_poro_bench.cpp) reads it. One definition of the format for both:
/// nx ny nz (int32), h and origin (double), then the arrays of PoroelasticProblem in declaration order,
/// each as a uint64 count and the raw values, the ramp time (double), the steps (int32), and per
/// element the fraction of pore sites (float). Native byte order: a scratch file, not an exchange format.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "fem/poroelastic.hpp"

namespace fgs::bench {

struct StoredPoroModel {
  fem::PoroelasticProblem problem;
  std::vector<float> pore_fraction;
};

namespace detail {
template <class T>
void write_array(std::ofstream& f, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  f.write(reinterpret_cast<const char*>(&n), 8);
  f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(n * sizeof(T)));
}

template <class T>
bool read_array(std::ifstream& f, std::vector<T>& v) {
  std::uint64_t n = 0;
  if (!f.read(reinterpret_cast<char*>(&n), 8)) return false;
  v.resize(n);
  return bool(f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T))));
}
}  // namespace detail

/// Writes m to path through a temporary file renamed into place; false (and no file) on failure.
inline bool write_poro_model(const std::string& path, const StoredPoroModel& m) {
  using detail::write_array;
  const fem::PoroelasticProblem& p = m.problem;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    const auto& g = p.solid.grid;
    const int dims[3] = {g.nx, g.ny, g.nz};
    const double hv[4] = {g.h, g.origin[0], g.origin[1], g.origin[2]};
    f.write(reinterpret_cast<const char*>(dims), sizeof dims);
    f.write(reinterpret_cast<const char*>(hv), sizeof hv);
    write_array(f, p.solid.youngs_MPa), write_array(f, p.solid.poisson), write_array(f, p.solid.fixed);
    write_array(f, p.solid.force_N), write_array(f, p.permeability_mm4_per_Ns), write_array(f, p.biot_alpha);
    write_array(f, p.storage_per_MPa), write_array(f, p.porosity), write_array(f, p.drained);
    const int steps = p.time_steps;
    f.write(reinterpret_cast<const char*>(&p.ramp_time_s), 8);
    f.write(reinterpret_cast<const char*>(&steps), 4);
    write_array(f, m.pore_fraction);
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) == 0) return true;
  std::remove(tmp.c_str());
  return false;
}

/// Reads a file written by write_poro_model; false if it is missing or short.
inline bool read_poro_model(const std::string& path, StoredPoroModel& out) {
  using detail::read_array;
  std::ifstream f(path, std::ios::binary);
  int dims[3];
  double hv[4];
  if (!f.read(reinterpret_cast<char*>(dims), sizeof dims) || !f.read(reinterpret_cast<char*>(hv), sizeof hv))
    return false;
  auto& p = out.problem;
  p.solid.grid = core::Grid3{dims[0], dims[1], dims[2], hv[0], {hv[1], hv[2], hv[3]}};
  bool ok = read_array(f, p.solid.youngs_MPa) && read_array(f, p.solid.poisson) && read_array(f, p.solid.fixed) &&
            read_array(f, p.solid.force_N) && read_array(f, p.permeability_mm4_per_Ns) &&
            read_array(f, p.biot_alpha) && read_array(f, p.storage_per_MPa) && read_array(f, p.porosity) &&
            read_array(f, p.drained);
  int steps = 0;
  ok = ok && f.read(reinterpret_cast<char*>(&p.ramp_time_s), 8) && f.read(reinterpret_cast<char*>(&steps), 4);
  p.time_steps = steps;
  return ok && read_array(f, out.pore_fraction);
}

}  // namespace fgs::bench
