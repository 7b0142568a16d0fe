#include "io/vti.hpp"

#include <bit>
#include <cstring>
#include <set>
#include <sstream>
#include <stdexcept>

#include "io/strict_toml.hpp"
#include "io/xml.hpp"

namespace fgs::io {

static_assert(std::endian::native == std::endian::little, "encode_vti writes host byte order");

std::string encode_vti(const core::Grid3& grid, const std::vector<VtiField>& cell_fields) {
  struct Block {
    const void* bytes;
    std::uint64_t size;
  };
  std::vector<Block> blocks;
  std::set<std::string> names;
  std::ostringstream xml;
  const std::string extent =
      "0 " + std::to_string(grid.nx) + " 0 " + std::to_string(grid.ny) + " 0 " + std::to_string(grid.nz);
  xml << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      << "  <ImageData WholeExtent=\"" << extent << "\" Origin=\"" << format_number(grid.origin[0]) << ' '
      << format_number(grid.origin[1]) << ' ' << format_number(grid.origin[2]) << "\" Spacing=\""
      << format_number(grid.h) << ' ' << format_number(grid.h) << ' ' << format_number(grid.h) << "\">\n"
      << "    <Piece Extent=\"" << extent << "\">\n"
      << "      <CellData";
  if (!cell_fields.empty()) xml << " Scalars=\"" << xml_escape(cell_fields.front().name) << "\"";
  xml << ">\n";
  std::uint64_t offset = 0;
  for (const VtiField& f : cell_fields) {
    if (f.name.empty() || !names.insert(f.name).second)
      throw std::invalid_argument("encode_vti: field names must be non-empty and distinct ('" + f.name + "')");
    if (f.components < 1) throw std::invalid_argument("encode_vti: field '" + f.name + "' needs components >= 1");
    const std::size_t expected = grid.size() * std::size_t(f.components);
    const char* type = nullptr;
    Block b{nullptr, 0};
    if (auto p = std::get_if<const std::vector<std::uint8_t>*>(&f.data)) {
      if (!*p || (*p)->size() != expected)
        throw std::invalid_argument("encode_vti: field '" + f.name + "' does not match the grid");
      type = "UInt8";
      b = {(*p)->data(), std::uint64_t((*p)->size())};
    } else {
      auto q = std::get<const std::vector<float>*>(f.data);
      if (!q || q->size() != expected)
        throw std::invalid_argument("encode_vti: field '" + f.name + "' does not match the grid");
      type = "Float32";
      b = {q->data(), std::uint64_t(q->size() * sizeof(float))};
    }
    xml << "        <DataArray type=\"" << type << "\" Name=\"" << xml_escape(f.name)
        << "\" NumberOfComponents=\"" << f.components << "\" format=\"appended\" offset=\"" << offset
        << "\"/>\n";
    offset += sizeof(std::uint64_t) + b.size;
    blocks.push_back(b);
  }
  xml << "      </CellData>\n"
      << "    </Piece>\n"
      << "  </ImageData>\n"
      << "  <AppendedData encoding=\"raw\">\n   _";
  std::string out = xml.str();
  out.reserve(out.size() + offset + 64);
  for (const Block& b : blocks) {
    char header[sizeof(std::uint64_t)];
    std::memcpy(header, &b.size, sizeof header);
    out.append(header, sizeof header);
    out.append(static_cast<const char*>(b.bytes), std::size_t(b.size));
  }
  out += "\n  </AppendedData>\n</VTKFile>\n";
  return out;
}

}  // namespace fgs::io
