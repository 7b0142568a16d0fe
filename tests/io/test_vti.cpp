#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <regex>

#include "io/vti.hpp"

using fgs::core::Grid3;
using fgs::io::VtiField;

namespace {
// A minimal reader of the files encode_vti writes: the XML header's attributes and the appended blocks.
struct ParsedArray {
  std::string type;
  int components = 0;
  std::string bytes;
};
struct ParsedVti {
  std::string whole_extent, origin, spacing, scalars;
  std::map<std::string, ParsedArray> arrays;
};

std::string attr(const std::string& tag, const std::string& name) {
  std::smatch m;
  const std::regex re(name + "=\"([^\"]*)\"");
  if (!std::regex_search(tag, m, re)) return "";
  return m[1];
}

ParsedVti parse(const std::string& file) {
  ParsedVti out;
  const std::size_t app = file.find("<AppendedData encoding=\"raw\">");
  EXPECT_NE(app, std::string::npos);
  const std::size_t underscore = file.find('_', app);
  const std::string head = file.substr(0, app);
  std::smatch m;
  const std::regex image_re("<ImageData[^>]*>");
  EXPECT_TRUE(std::regex_search(head, m, image_re));
  out.whole_extent = attr(m[0], "WholeExtent");
  out.origin = attr(m[0], "Origin");
  out.spacing = attr(m[0], "Spacing");
  const std::regex cell_re("<CellData[^>]*>");
  if (std::regex_search(head, m, cell_re)) out.scalars = attr(m[0], "Scalars");
  const std::regex array_re("<DataArray[^>]*/>");
  for (auto it = std::sregex_iterator(head.begin(), head.end(), array_re); it != std::sregex_iterator(); ++it) {
    const std::string tag = (*it)[0];
    EXPECT_EQ(attr(tag, "format"), "appended");
    ParsedArray a;
    a.type = attr(tag, "type");
    a.components = std::stoi(attr(tag, "NumberOfComponents"));
    const std::size_t offset = std::stoull(attr(tag, "offset"));
    std::uint64_t n = 0;
    std::memcpy(&n, file.data() + underscore + 1 + offset, sizeof n);
    a.bytes = file.substr(underscore + 1 + offset + sizeof n, n);
    EXPECT_EQ(a.bytes.size(), n);
    out.arrays[attr(tag, "Name")] = a;
  }
  EXPECT_NE(file.find("</AppendedData>\n</VTKFile>"), std::string::npos);
  return out;
}
}  // namespace

TEST(Vti, HeaderAndAppendedBlocksRoundTrip) {
  Grid3 g{4, 3, 2, 0.25, {-1.5, 2.0, 0.125}};
  std::vector<std::uint8_t> labels(g.size());
  std::vector<float> stress(g.size()), vec(g.size() * 3);
  for (std::size_t i = 0; i < g.size(); ++i) {
    labels[i] = std::uint8_t(i % 8);
    stress[i] = 0.5f * float(i) - 3.0f;
    for (int c = 0; c < 3; ++c) vec[3 * i + c] = float(i) + 0.1f * c;
  }
  const std::string file = fgs::io::encode_vti(
      g, {VtiField{"labels", &labels}, VtiField{"von_mises_MPa", &stress}, VtiField{"velocity", &vec, 3}});
  EXPECT_EQ(file.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\"", 0), 0u);
  EXPECT_NE(file.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(file.find("byte_order=\"LittleEndian\""), std::string::npos);
  const ParsedVti p = parse(file);
  EXPECT_EQ(p.whole_extent, "0 4 0 3 0 2");
  EXPECT_EQ(p.origin, "-1.5 2 0.125");
  EXPECT_EQ(p.spacing, "0.25 0.25 0.25");
  EXPECT_EQ(p.scalars, "labels");
  ASSERT_EQ(p.arrays.size(), 3u);
  const auto& l = p.arrays.at("labels");
  EXPECT_EQ(l.type, "UInt8");
  EXPECT_EQ(l.components, 1);
  EXPECT_EQ(l.bytes, std::string(labels.begin(), labels.end()));
  const auto& s = p.arrays.at("von_mises_MPa");
  EXPECT_EQ(s.type, "Float32");
  ASSERT_EQ(s.bytes.size(), g.size() * 4);
  std::vector<float> back(g.size());
  std::memcpy(back.data(), s.bytes.data(), s.bytes.size());
  EXPECT_EQ(back, stress);
  const auto& v = p.arrays.at("velocity");
  EXPECT_EQ(v.components, 3);
  std::vector<float> vback(g.size() * 3);
  ASSERT_EQ(v.bytes.size(), vback.size() * 4);
  std::memcpy(vback.data(), v.bytes.data(), v.bytes.size());
  EXPECT_EQ(vback, vec);
}

TEST(Vti, RejectsMismatchedAndDuplicateFields) {
  Grid3 g{2, 2, 2, 0.1, {0, 0, 0}};
  std::vector<std::uint8_t> ok(8), short_field(7);
  std::vector<float> vec(8);
  EXPECT_THROW(fgs::io::encode_vti(g, {VtiField{"a", &short_field}}), std::invalid_argument);
  EXPECT_THROW(fgs::io::encode_vti(g, {VtiField{"a", &ok}, VtiField{"a", &ok}}), std::invalid_argument);
  EXPECT_THROW(fgs::io::encode_vti(g, {VtiField{"v", &vec, 3}}), std::invalid_argument);
  EXPECT_THROW(fgs::io::encode_vti(g, {VtiField{"", &ok}}), std::invalid_argument);
  // No fields: still a valid, empty CellData block.
  const std::string empty = fgs::io::encode_vti(g, {});
  EXPECT_NE(empty.find("<CellData>"), std::string::npos);
}
