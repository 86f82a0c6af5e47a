// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/obj.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <cstring>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/ply.h"

namespace sherd {
namespace {

class LineParser {
 public:
  LineParser(std::string_view line, const std::string& name, int line_no)
      : s_(line), name_(name), line_no_(line_no) {}
  bool AtEnd() {
    SkipSpace();
    return i_ >= s_.size();
  }
  std::string_view Word() {
    SkipSpace();
    const std::size_t b = i_;
    while (i_ < s_.size() && s_[i_] != ' ' && s_[i_] != '\t') ++i_;
    return s_.substr(b, i_ - b);
  }
  double Number() {
    const std::string_view w = Word();
    double v = 0;
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (w.empty() || r.ec != std::errc() || r.ptr != w.data() + w.size())
      Fail("'", w, "' is not a number");
    if (!std::isfinite(v)) Fail("non-finite number '", w, "'");
    return v;
  }
  // Three numbers, read in order (argument evaluation order is unspecified).
  Eigen::Vector3d Vector3() {
    const double x = Number(), y = Number(), z = Number();
    return {x, y, z};
  }
  template <typename... A>
  [[noreturn]] void Fail(const A&... what) const {
    throw InputError(Cat(name_, ": line ", line_no_, ": ", what...));
  }

 private:
  void SkipSpace() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t')) ++i_;
  }
  std::string_view s_;
  std::size_t i_ = 0;
  const std::string& name_;
  int line_no_;
};

// Resolves an OBJ index (1-based, or negative relative to the end) to 0-based.
int ResolveIndex(std::string_view w, std::size_t count, const LineParser& p) {
  long long i = 0;
  const auto r = std::from_chars(w.data(), w.data() + w.size(), i);
  if (w.empty() || r.ec != std::errc() || r.ptr != w.data() + w.size())
    p.Fail("'", w, "' is not a vertex index");
  const long long n = static_cast<long long>(count);
  const long long resolved = i > 0 ? i - 1 : n + i;
  if (i == 0 || resolved < 0 || resolved >= n)
    p.Fail("vertex index ", i, " is out of range for ", n, " vertices so far");
  return static_cast<int>(resolved);
}

}  // namespace

TriangleMesh ParseObj(const char* data, std::size_t size, const std::string& name) {
  TriangleMesh m;
  std::vector<Eigen::Vector3f> vn;
  std::vector<int> normal_of_vertex;
  bool colors = false;
  std::size_t pos = 0;
  int line_no = 0;
  std::vector<int> poly, poly_n;
  while (pos < size) {
    const char* nl = static_cast<const char*>(std::memchr(data + pos, '\n', size - pos));
    const std::size_t end = nl ? static_cast<std::size_t>(nl - data) : size;
    std::string_view line(data + pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    // Control bytes only: UTF-8 in names and comments (bytes >= 128) is text. As unsigned,
    // since char is unsigned on the rig's arm64 and signed here.
    for (const unsigned char ch : line)
      if (ch < 9 || (ch > 13 && ch < 32) || ch == 127)
        throw InputError(Cat(name, ": line ", line_no, ": binary data: not a PLY or OBJ file"));
    LineParser p(line, name, line_no);
    const std::string_view kw = p.Word();
    if (kw == "v") {
      m.vertices.push_back(p.Vector3().cast<float>());
      if (!p.AtEnd()) {  // "v x y z r g b", colours in 0..1
        if (m.vertices.size() == 1) colors = true;
        const Eigen::Vector3d c = p.Vector3();
        if (colors) {
          Rgb rgb;
          for (int k = 0; k < 3; ++k)
            rgb[k] = static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.0, 1.0) * 255));
          m.colors.push_back(rgb);
        }
      }
      if (colors && m.colors.size() != m.vertices.size()) p.Fail("vertex without a colour among coloured vertices");
    } else if (kw == "vn") {
      vn.push_back(p.Vector3().cast<float>());
    } else if (kw == "f") {
      poly.clear();
      poly_n.clear();
      while (!p.AtEnd()) {
        const std::string_view w = p.Word();
        const std::size_t s1 = w.find('/');
        poly.push_back(ResolveIndex(w.substr(0, s1), m.vertices.size(), p));
        if (s1 != std::string_view::npos) {
          const std::size_t s2 = w.find('/', s1 + 1);
          if (s2 != std::string_view::npos && s2 + 1 < w.size())
            poly_n.push_back(ResolveIndex(w.substr(s2 + 1), vn.size(), p));
        }
      }
      if (poly.size() < 3) p.Fail("face with ", poly.size(), " vertices (needs 3 or more)");
      if (poly_n.size() == poly.size()) {
        normal_of_vertex.resize(m.vertices.size(), -1);
        for (std::size_t k = 0; k < poly.size(); ++k) normal_of_vertex[poly[k]] = poly_n[k];
      }
      for (std::size_t k = 1; k + 1 < poly.size(); ++k) m.triangles.emplace_back(poly[0], poly[k], poly[k + 1]);
    }
    // Other statements (vt, o, g, s, usemtl, mtllib, l, comments) carry nothing we use.
  }
  // Per-vertex normals only when every vertex got one from the faces.
  normal_of_vertex.resize(m.vertices.size(), -1);
  bool all = !m.vertices.empty();
  for (int k : normal_of_vertex) all = all && k >= 0;
  if (all) {
    m.normals.resize(m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i) m.normals[i] = vn[normal_of_vertex[i]].normalized();
  }
  if (m.vertices.empty()) throw InputError(Cat(name, ": OBJ file holds no vertices"));
  return m;
}

TriangleMesh ReadObj(const std::filesystem::path& path) {
  const MappedFile bytes(path);
  return ParseObj(bytes.data(), bytes.size(), path.string());
}

void WriteObj(const std::filesystem::path& path, const TriangleMesh& mesh) {
  mesh.Check();
  std::string out = "# written by sherd\n";
  char buf[96];
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g", v.x(), v.y(), v.z());
    out += buf;
    if (!mesh.colors.empty()) {
      const auto& c = mesh.colors[i];
      std::snprintf(buf, sizeof buf, " %.6g %.6g %.6g", c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
      out += buf;
    }
    out += '\n';
  }
  for (const auto& n : mesh.normals) {
    std::snprintf(buf, sizeof buf, "vn %.7g %.7g %.7g\n", n.x(), n.y(), n.z());
    out += buf;
  }
  const bool normals = !mesh.normals.empty();
  for (const auto& t : mesh.triangles) {
    if (normals)
      out += Cat("f ", t[0] + 1, "//", t[0] + 1, ' ', t[1] + 1, "//", t[1] + 1, ' ', t[2] + 1, "//", t[2] + 1, '\n');
    else
      out += Cat("f ", t[0] + 1, ' ', t[1] + 1, ' ', t[2] + 1, '\n');
  }
  WriteFileAtomically(path, out);
}

namespace {
bool LooksLikePly(const MappedFile& b) { return b.size() >= 3 && std::memcmp(b.data(), "ply", 3) == 0; }
}  // namespace

TriangleMesh ReadMesh(const std::filesystem::path& path) {
  const MappedFile bytes(path);
  if (!LooksLikePly(bytes)) return ParseObj(bytes.data(), bytes.size(), path.string());
  PlyData d = ParsePly(bytes.data(), bytes.size(), path.string());
  TriangleMesh m;
  m.vertices = std::move(d.cloud.positions);
  m.normals = std::move(d.cloud.normals);
  m.colors = std::move(d.cloud.colors);
  m.triangles = std::move(d.triangles);
  return m;
}

PointCloud ReadPointCloud(const std::filesystem::path& path, bool drop_nonfinite) {
  const MappedFile bytes(path);
  if (!LooksLikePly(bytes)) return ParseObj(bytes.data(), bytes.size(), path.string()).ToPointCloud();
  PlyReadOptions o;
  o.drop_nonfinite = drop_nonfinite;
  return ParsePly(bytes.data(), bytes.size(), path.string(), o).cloud;
}

}  // namespace sherd
