#include "io/stl.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace fgs::io {

namespace {
void put_float(char*& p, float v) {
  std::memcpy(p, &v, 4);  // little-endian hosts only (checked below)
  p += 4;
}
}  // namespace

std::string encode_stl(const geometry::VoxelMesh& mesh, const std::string& header) {
  static_assert(sizeof(float) == 4);
  {
    const std::uint16_t probe = 1;
    if (*reinterpret_cast<const unsigned char*>(&probe) != 1)
      throw std::runtime_error("encode_stl: big-endian hosts are not supported");
  }
  if (header.size() > 80) throw std::invalid_argument("encode_stl: header longer than 80 bytes");
  if (header.rfind("solid", 0) == 0) throw std::invalid_argument("encode_stl: header must not start with 'solid'");
  const std::size_t n = mesh.triangles.size();
  if (n > 0xFFFFFFFFull) throw std::runtime_error("encode_stl: too many triangles");
  std::string out(84 + 50 * n, '\0');
  std::memset(out.data(), ' ', 80);
  std::memcpy(out.data(), header.data(), header.size());
  const auto count = std::uint32_t(n);
  std::memcpy(out.data() + 80, &count, 4);
  const auto& g = mesh.grid;
  char* p = out.data() + 84;
  for (const auto& t : mesh.triangles) {
    double v[3][3];
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) v[c][a] = g.origin[a] + g.h * t[3 * c + a];
    const double e1[3] = {v[1][0] - v[0][0], v[1][1] - v[0][1], v[1][2] - v[0][2]};
    const double e2[3] = {v[2][0] - v[0][0], v[2][1] - v[0][1], v[2][2] - v[0][2]};
    double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    for (double& x : nrm) x = len > 0 ? x / len : 0.0;
    for (double x : nrm) put_float(p, float(x));
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) put_float(p, float(v[c][a]));
    p += 2;  // attribute byte count = 0
  }
  return out;
}

}  // namespace fgs::io
