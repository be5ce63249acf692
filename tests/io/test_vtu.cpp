// Mixed-cell .vtu frames (include/vbd/io/vtu.hpp): the XML parsed back (counts, positions and
// velocities bit for bit, connectivity, offsets, cell types, time), tag balance, and errors.
#include "vbd/io/vtu.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "vbd/core/error.hpp"

namespace vbd::io {
namespace {

// The numbers inside the <DataArray ... Name="name" ...> element.
std::vector<double> array_of(const std::string& xml, const std::string& name) {
  const std::size_t tag = xml.find("Name=\"" + name + "\"");
  EXPECT_NE(tag, std::string::npos) << name;
  if (tag == std::string::npos) return {};
  EXPECT_EQ(xml.rfind("<DataArray", tag), xml.rfind('<', tag)) << name << " is not a DataArray";
  const std::size_t begin = xml.find('>', tag) + 1;
  const std::size_t end = xml.find("</DataArray>", begin);
  std::istringstream in(xml.substr(begin, end - begin));
  std::vector<double> out;
  double v;
  while (in >> v) out.push_back(v);
  EXPECT_TRUE(in.eof()) << name << ": non-number in array";
  return out;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

std::string attribute(const std::string& xml, const std::string& key) {
  const std::size_t at = xml.find(key + "=\"");
  if (at == std::string::npos) return "";
  const std::size_t b = at + key.size() + 2;
  return xml.substr(b, xml.find('"', b) - b);
}

struct Mixed {
  std::vector<Vec3d> x, v;
  std::vector<std::array<Index, 4>> tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  std::vector<std::array<Index, 3>> tris = {{4, 5, 6}, {0, 5, 6}, {1, 2, 6}};
  std::vector<std::array<Index, 2>> lines = {{6, 7}};
  Mixed() {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (int i = 0; i < 8; ++i) {
      x.push_back(Vec3d{{u(rng), u(rng) * 1e-7, u(rng) * 1e5}});
      v.push_back(Vec3d{{u(rng), 1.0 / 3.0, -double(i)}});
    }
  }
  VtuCells cells() const { return {x, tets, tris, lines, v, 0.125}; }
};

TEST(Vtu, MixedCellsParseBack) {
  const Mixed m;
  const std::string xml = vtu_cells_text(m.cells());
  EXPECT_EQ(xml.rfind("<?xml", 0), 0U);
  EXPECT_EQ(attribute(xml, "type"), "UnstructuredGrid");
  EXPECT_EQ(attribute(xml, "NumberOfPoints"), "8");
  EXPECT_EQ(attribute(xml, "NumberOfCells"), "6");
  EXPECT_EQ(count(xml, "<DataArray"), count(xml, "</DataArray>"));
  for (const char* tag : {"VTKFile", "UnstructuredGrid", "Piece", "PointData", "CellData",
                          "Points", "Cells", "FieldData"})
    EXPECT_EQ(count(xml, std::string("<") + tag + ">") + count(xml, std::string("<") + tag + " "),
              count(xml, std::string("</") + tag + ">"))
        << tag;

  const auto pts = array_of(xml, "Points");
  const auto vel = array_of(xml, "velocity");
  ASSERT_EQ(pts.size(), 24U);
  ASSERT_EQ(vel.size(), 24U);
  for (std::size_t i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(pts[3 * i + std::size_t(k)], m.x[i][k]);  // shortest form reads back exactly
      EXPECT_EQ(vel[3 * i + std::size_t(k)], m.v[i][k]);
    }
  const std::vector<double> con = array_of(xml, "connectivity");
  const std::vector<double> expected_con = {0, 1, 2, 3, 1, 2, 3, 4, 4, 5, 6, 0, 5, 6, 1, 2, 6, 6, 7};
  EXPECT_EQ(con, expected_con);
  EXPECT_EQ(array_of(xml, "offsets"), (std::vector<double>{4, 8, 11, 14, 17, 19}));
  EXPECT_EQ(array_of(xml, "types"), (std::vector<double>{10, 10, 5, 5, 5, 3}));
  EXPECT_EQ(array_of(xml, "cell_kind"), (std::vector<double>{3, 3, 2, 2, 2, 1}));
  EXPECT_EQ(array_of(xml, "TimeValue"), (std::vector<double>{0.125}));
}

TEST(Vtu, OptionalPartsAreLeftOut) {
  const Mixed m;
  VtuCells c;
  c.x = m.x;
  c.lines = m.lines;
  const std::string xml = vtu_cells_text(c);
  EXPECT_EQ(xml.find("velocity"), std::string::npos);
  EXPECT_EQ(xml.find("TimeValue"), std::string::npos);
  EXPECT_EQ(attribute(xml, "NumberOfCells"), "1");
  EXPECT_EQ(array_of(xml, "types"), (std::vector<double>{3}));
}

TEST(Vtu, WritesFile) {
  const Mixed m;
  const auto path = (std::filesystem::temp_directory_path() /
                     ("vbd_vtu_" + std::to_string(std::random_device{}()) + ".vtu")).string();
  write_vtu_cells(path, m.cells());
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::filesystem::remove(path);
  EXPECT_EQ(ss.str(), vtu_cells_text(m.cells()));
}

TEST(Vtu, BadFramesAreRejected) {
  auto expect_error = [](const VtuCells& c, const std::string& part) {
    try {
      vtu_cells_text(c, "f.vtu");
      ADD_FAILURE() << "no InvalidInput for " << part;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("f.vtu", 0), 0U) << e.what();
    }
  };
  Mixed m;
  VtuCells c = m.cells();
  c.velocity = std::span<const Vec3d>(m.v.data(), 3);
  expect_error(c, "3 velocities for 8 vertices");
  auto tris = m.tris;
  tris[2][1] = 8;
  c = m.cells();
  c.triangles = tris;
  expect_error(c, "triangle 2: vertex index 8 out of range [0, 8)");
  m.x[5][1] = std::nan("");
  expect_error(m.cells(), "vertex 5: non-finite position");
  try {
    write_vtu_cells("/nonexistent_dir_vbd/f.vtu", Mixed().cells());
    ADD_FAILURE() << "no InvalidInput for an unwritable path";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_vbd/f.vtu: cannot open"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vbd::io
