// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/ply.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <ostream>

#include "common/base/error.h"
#include "common/base/file_util.h"

namespace sherd {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY fast paths assume a little-endian host (x86-64, aarch64)");

constexpr std::size_t kMaxHeaderBytes = 1 << 20;

std::size_t SizeOf(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

std::optional<PlyType> ParseType(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

PlyHeader ParseHeader(const char* data, std::size_t size, const std::string& name) {
  PlyHeader h;
  const std::size_t limit = std::min(size, kMaxHeaderBytes);
  std::size_t pos = 0;
  int line_no = 0;
  bool have_format = false, ended = false;
  auto fail = [&](const auto&... what) -> void {
    throw InputError(Cat(name, ": header line ", line_no, ": ", what...));
  };
  while (pos < limit && !ended) {
    const char* nl = static_cast<const char*>(std::memchr(data + pos, '\n', limit - pos));
    if (!nl) break;
    std::string_view line(data + pos, static_cast<std::size_t>(nl - (data + pos)));
    pos = static_cast<std::size_t>(nl - data) + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != "ply") fail("not a PLY file (first line is not 'ply')");
      continue;
    }
    const auto w = SplitWords(line);
    if (w.empty()) continue;
    if (w[0] == "format") {
      if (w.size() != 3) fail("expected 'format <type> 1.0'");
      if (w[1] == "ascii") h.format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian") h.format = PlyFormat::kBinaryLittleEndian;
      else if (w[1] == "binary_big_endian") h.format = PlyFormat::kBinaryBigEndian;
      else fail("unknown format '", w[1], "'");
      if (w[2] != "1.0") fail("unsupported PLY version '", w[2], "'");
      have_format = true;
    } else if (w[0] == "comment" || w[0] == "obj_info") {
      h.comments.emplace_back(line.substr(std::min(line.size(), w[0].size() + 1)));
    } else if (w[0] == "element") {
      if (w.size() != 3) fail("expected 'element <name> <count>'");
      PlyElement e;
      e.name = std::string(w[1]);
      const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size())
        fail("element '", e.name, "' has an invalid count '", w[2], "'");
      for (const auto& other : h.elements)
        if (other.name == e.name) fail("element '", e.name, "' declared twice");
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) fail("property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        const auto ct = ParseType(w[2]), it = ParseType(w[3]);
        if (!ct) fail("unknown list count type '", w[2], "'");
        if (!it) fail("unknown list item type '", w[3], "'");
        if (*ct == PlyType::kFloat32 || *ct == PlyType::kFloat64)
          fail("list count type must be an integer type, not '", w[2], "'");
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        const auto t = ParseType(w[1]);
        if (!t) fail("unknown property type '", w[1], "'");
        p.type = *t;
        p.name = std::string(w[2]);
      } else {
        fail("expected 'property <type> <name>' or 'property list <count> <item> <name>'");
      }
      auto& props = h.elements.back().properties;
      for (const auto& other : props)
        if (other.name == p.name) fail("property '", p.name, "' declared twice");
      props.push_back(std::move(p));
    } else if (w[0] == "end_header") {
      ended = true;
    } else {
      fail("unknown keyword '", w[0], "'");
    }
  }
  if (line_no == 0 || !ended) {
    if (size < 3 || std::memcmp(data, "ply", 3) != 0)
      throw InputError(Cat(name, ": not a PLY file (it does not start with 'ply')"));
    throw InputError(Cat(name, ": PLY header has no 'end_header' line within the first ",
                         limit, " bytes"));
  }
  if (!have_format) throw InputError(Cat(name, ": PLY header has no 'format' line"));
  h.body_offset = pos;
  return h;
}

// ---- body reading -------------------------------------------------------------------

template <typename T>
T Load(const char* p, bool swap) {
  T v;
  if (swap) {
    char b[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
    std::memcpy(&v, b, sizeof(T));
  } else {
    std::memcpy(&v, p, sizeof(T));
  }
  return v;
}

double LoadAs(const char* p, PlyType t, bool swap) {
  switch (t) {
    case PlyType::kInt8: return Load<std::int8_t>(p, false);
    case PlyType::kUint8: return Load<std::uint8_t>(p, false);
    case PlyType::kInt16: return Load<std::int16_t>(p, swap);
    case PlyType::kUint16: return Load<std::uint16_t>(p, swap);
    case PlyType::kInt32: return Load<std::int32_t>(p, swap);
    case PlyType::kUint32: return Load<std::uint32_t>(p, swap);
    case PlyType::kFloat32: return Load<float>(p, swap);
    case PlyType::kFloat64: return Load<double>(p, swap);
  }
  return 0;
}

// Which record a value belongs to, for messages ("vertex 12"): formatted only when one is
// thrown, since a string built for every value read was most of the time of reading a mesh.
struct Where {
  const char* element;
  std::uint64_t index;
};

std::ostream& operator<<(std::ostream& os, const Where& w) { return os << w.element << ' ' << w.index; }

// Reads scalars one at a time from the body, in either encoding, with bounds checks.
class BodyReader {
 public:
  BodyReader(const char* data, std::size_t size, std::size_t pos, PlyFormat format,
             const std::string& name)
      : data_(data), size_(size), pos_(pos), ascii_(format == PlyFormat::kAscii),
        swap_(format == PlyFormat::kBinaryBigEndian), name_(name) {}

  std::size_t remaining() const { return size_ - pos_; }
  std::size_t pos() const { return pos_; }
  bool ascii() const { return ascii_; }
  bool swap() const { return swap_; }
  const char* here() const { return data_ + pos_; }
  void Skip(std::size_t n) { pos_ += n; }

  // `where` describes the record for messages ("vertex 12").
  double Read(PlyType t, const Where& where) {
    if (ascii_) return ReadAscii(t, where);
    const std::size_t n = SizeOf(t);
    if (n > remaining())
      throw InputError(Cat(name_, ": truncated: ", where, " needs ", n, " more bytes at offset ",
                           pos_, " but the file ends at ", size_));
    const double v = LoadAs(data_ + pos_, t, swap_);
    pos_ += n;
    return v;
  }

  // True if only whitespace remains.
  bool OnlyWhitespaceLeft() const {
    for (std::size_t i = pos_; i < size_; ++i)
      if (data_[i] != ' ' && data_[i] != '\n' && data_[i] != '\r' && data_[i] != '\t') return false;
    return true;
  }

 private:
  double ReadAscii(PlyType t, const Where& where) {
    while (pos_ < size_ && (data_[pos_] == ' ' || data_[pos_] == '\t' || data_[pos_] == '\n' ||
                            data_[pos_] == '\r'))
      ++pos_;
    if (pos_ >= size_) throw InputError(Cat(name_, ": truncated: ", where, " is missing values"));
    std::size_t end = pos_;
    while (end < size_ && data_[end] != ' ' && data_[end] != '\t' && data_[end] != '\n' &&
           data_[end] != '\r')
      ++end;
    const char* b = data_ + pos_;
    const char* e = data_ + end;
    double v = 0;
    bool ok;
    if (t == PlyType::kFloat32 || t == PlyType::kFloat64) {
      auto r = std::from_chars(b, e, v);
      ok = r.ec == std::errc() && r.ptr == e;
      if (!ok) {  // from_chars does not take a leading '+' or spelled-out "nan"/"inf" in all cases
        std::string token(b, e);
        char* stop = nullptr;
        v = std::strtod(token.c_str(), &stop);
        ok = stop == token.c_str() + token.size();
      }
    } else {
      long long i = 0;
      auto r = std::from_chars(b, e, i);
      ok = r.ec == std::errc() && r.ptr == e;
      v = static_cast<double>(i);
    }
    if (!ok)
      throw InputError(Cat(name_, ": ", where, ": '", std::string(b, std::min<std::size_t>(e - b, 40)),
                           "' is not a valid ", ToString(t)));
    pos_ = end;
    return v;
  }

  const char* data_;
  std::size_t size_;
  std::size_t pos_;
  bool ascii_;
  bool swap_;
  const std::string& name_;
};

enum Field { kNone = -1, kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kQuality, kFieldCount };

Field VertexField(const std::string& n) {
  if (n == "x") return kX;
  if (n == "y") return kY;
  if (n == "z") return kZ;
  if (n == "nx" || n == "normal_x") return kNx;
  if (n == "ny" || n == "normal_y") return kNy;
  if (n == "nz" || n == "normal_z") return kNz;
  if (n == "red" || n == "r" || n == "diffuse_red") return kRed;
  if (n == "green" || n == "g" || n == "diffuse_green") return kGreen;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return kBlue;
  if (n == "quality" || n == "confidence" || n == "scalar_quality") return kQuality;
  return kNone;
}

const char* kFieldNames[] = {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "quality"};

std::uint8_t ColorByte(double v, PlyType t) {
  if (t == PlyType::kFloat32 || t == PlyType::kFloat64) v *= 255.0;  // 0..1 float colours
  else if (t == PlyType::kUint16) v /= 257.0;
  if (!(v >= 0)) v = 0;  // also NaN
  return static_cast<std::uint8_t>(std::min(255.0, std::round(v)));
}

// The fewest bytes one record of `e` can occupy; for ASCII a value and a separator.
std::size_t MinRecordBytes(const PlyElement& e, bool ascii) {
  std::size_t n = 0;
  for (const auto& p : e.properties) n += ascii ? 2 : SizeOf(p.is_list ? p.count_type : p.type);
  return n;
}

void CheckCount(const PlyElement& e, const BodyReader& r, const std::string& name) {
  const std::size_t min_bytes = MinRecordBytes(e, r.ascii());
  if (min_bytes == 0) return;
  // Slack of one byte for ASCII's missing last separator.
  const std::uint64_t fits = (r.remaining() + (r.ascii() ? 1 : 0)) / min_bytes;
  if (e.count > fits)
    throw InputError(Cat(name, ": element '", e.name, "' claims ", e.count, " records (at least ",
                         min_bytes, " bytes each) but only ", r.remaining(),
                         " bytes follow: the header lies about its counts or the file is truncated"));
}

struct VertexLayout {
  int index[kFieldCount];
  PlyType type[kFieldCount];
  std::size_t offset[kFieldCount];
  std::size_t record = 0;
  bool fixed = true;  // no list properties
};

VertexLayout Layout(const PlyElement& e) {
  VertexLayout l;
  std::fill(std::begin(l.index), std::end(l.index), -1);
  std::size_t off = 0;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const auto& p = e.properties[i];
    if (p.is_list) {
      l.fixed = false;
      continue;
    }
    const Field f = VertexField(p.name);
    if (f != kNone && l.index[f] < 0) {
      l.index[f] = static_cast<int>(i);
      l.type[f] = p.type;
      l.offset[f] = off;
    }
    off += SizeOf(p.type);
  }
  l.record = off;
  return l;
}

struct VertexSink {
  PointCloud* cloud;
  const VertexLayout* layout;
  bool normals, colors, quality;
  void Store(std::size_t i, const double* v) {
    cloud->positions[i] = Eigen::Vector3f(float(v[kX]), float(v[kY]), float(v[kZ]));
    if (normals) cloud->normals[i] = Eigen::Vector3f(float(v[kNx]), float(v[kNy]), float(v[kNz]));
    if (colors)
      cloud->colors[i] = {ColorByte(v[kRed], layout->type[kRed]),
                          ColorByte(v[kGreen], layout->type[kGreen]),
                          ColorByte(v[kBlue], layout->type[kBlue])};
    if (quality) cloud->quality[i] = float(v[kQuality]);
  }
};

void ReadVertices(const PlyElement& e, BodyReader& r, PlyData& out, const std::string& name) {
  const VertexLayout l = Layout(e);
  for (Field f : {kX, kY, kZ})
    if (l.index[f] < 0)
      throw InputError(Cat(name, ": element 'vertex' has no property '", kFieldNames[f], "'"));
  VertexSink sink{&out.cloud, &l, l.index[kNx] >= 0 && l.index[kNy] >= 0 && l.index[kNz] >= 0,
                  l.index[kRed] >= 0 && l.index[kGreen] >= 0 && l.index[kBlue] >= 0,
                  l.index[kQuality] >= 0};
  const std::size_t n = static_cast<std::size_t>(e.count);
  out.cloud.positions.resize(n);
  if (sink.normals) out.cloud.normals.resize(n);
  if (sink.colors) out.cloud.colors.resize(n);
  if (sink.quality) out.cloud.quality.resize(n);
  double v[kFieldCount] = {};
  if (!r.ascii() && l.fixed) {
    // Fixed-size binary records: CheckCount proved n * record bytes are present, and
    // records are independent, so chunks are decoded in parallel.
    struct Copy {
      std::size_t offset;
      PlyType type;
      int field;
    };
    std::vector<Copy> copies;
    for (int f = 0; f < kFieldCount; ++f)
      if (l.index[f] >= 0) copies.push_back({l.offset[f], l.type[f], f});
    const char* body = r.here();
    const bool swap = r.swap();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<std::size_t>& range) {
      double values[kFieldCount] = {};
      for (std::size_t i = range.begin(); i < range.end(); ++i) {
        const char* base = body + i * l.record;
        for (const Copy& c : copies) values[c.field] = LoadAs(base + c.offset, c.type, swap);
        sink.Store(i, values);
      }
    });
    r.Skip(n * l.record);
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (p.is_list) {
        const double count = r.Read(p.count_type, Where{"vertex", i});
        if (count < 0) throw InputError(Cat(name, ": vertex ", i, ": negative list length"));
        for (double j = 0; j < count; ++j) r.Read(p.type, Where{"vertex", i});
        continue;
      }
      const double value = r.Read(p.type, Where{"vertex", i});
      const Field f = VertexField(p.name);
      if (f != kNone && l.index[f] == static_cast<int>(k)) v[f] = value;
    }
    sink.Store(i, v);
  }
}

void ReadFaces(const PlyElement& e, BodyReader& r, PlyData& out, const std::string& name) {
  int list = -1;
  for (std::size_t k = 0; k < e.properties.size(); ++k)
    if (e.properties[k].is_list &&
        (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index"))
      list = static_cast<int>(k);
  if (list < 0) throw InputError(Cat(name, ": element 'face' has no list property 'vertex_indices'"));
  if (e.properties[list].type == PlyType::kFloat32 || e.properties[list].type == PlyType::kFloat64)
    throw InputError(Cat(name, ": face vertex indices must be integers, not ",
                         ToString(e.properties[list].type)));
  out.triangles.reserve(static_cast<std::size_t>(e.count));
  std::vector<int> poly;
  for (std::uint64_t i = 0; i < e.count; ++i) {
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (!p.is_list) {
        r.Read(p.type, Where{"face", i});
        continue;
      }
      const double count = r.Read(p.count_type, Where{"face", i});
      if (count < 0) throw InputError(Cat(name, ": face ", i, ": negative list length"));
      if (!r.ascii() && count * SizeOf(p.type) > r.remaining())
        throw InputError(Cat(name, ": truncated: face ", i, " claims ", count,
                             " indices but the file ends first"));
      if (static_cast<int>(k) != list) {
        for (double j = 0; j < count; ++j) r.Read(p.type, Where{"face", i});
        continue;
      }
      if (count < 3) throw InputError(Cat(name, ": face ", i, " has ", count, " vertices (needs 3 or more)"));
      poly.clear();
      for (double j = 0; j < count; ++j) {
        const double idx = r.Read(p.type, Where{"face", i});
        if (idx < 0 || idx > std::numeric_limits<int>::max())
          throw InputError(Cat(name, ": face ", i, " has vertex index ", idx, " out of range"));
        poly.push_back(static_cast<int>(idx));
      }
      for (std::size_t j = 1; j + 1 < poly.size(); ++j)
        out.triangles.emplace_back(poly[0], poly[j], poly[j + 1]);
    }
  }
}

void SkipElement(const PlyElement& e, BodyReader& r) {
  if (e.properties.empty()) return;
  if (!r.ascii()) {
    bool fixed = true;
    std::size_t rec = 0;
    for (const auto& p : e.properties) {
      fixed = fixed && !p.is_list;
      rec += SizeOf(p.type);
    }
    if (fixed) {  // CheckCount proved these bytes are present
      r.Skip(static_cast<std::size_t>(e.count) * rec);
      return;
    }
  }
  for (std::uint64_t i = 0; i < e.count; ++i)
    for (const auto& p : e.properties) {
      const Where where{e.name.c_str(), i};
      if (!p.is_list) {
        r.Read(p.type, where);
        continue;
      }
      const double count = r.Read(p.count_type, where);
      if (count < 0) throw InputError(Cat(where, ": negative list length"));
      if (!r.ascii() && count * SizeOf(p.type) > r.remaining())
        throw InputError(Cat("truncated: ", where, " claims a list longer than the file"));
      for (double j = 0; j < count; ++j) r.Read(p.type, where);
    }
}

// Drops or rejects points with non-finite attributes.
void HandleNonFinite(PlyData& d, const std::string& name, const PlyReadOptions& options) {
  PointCloud& c = d.cloud;
  auto bad = [&](std::size_t i) -> const char* {
    if (!c.positions[i].allFinite()) return "position";
    if (c.HasNormals() && !c.normals[i].allFinite()) return "normal";
    if (c.HasQuality() && !std::isfinite(c.quality[i])) return "quality";
    return nullptr;
  };
  std::size_t keep = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (const char* what = bad(i)) {
      if (!options.drop_nonfinite || !d.triangles.empty())
        throw InputError(Cat(name, ": vertex ", i, " has a non-finite ", what,
                             d.triangles.empty() ? " (NaN or infinity; drop such points with --drop-nonfinite)"
                                                 : " (NaN or infinity)"));
      ++d.dropped_nonfinite;
      continue;
    }
    if (keep != i) {
      c.positions[keep] = c.positions[i];
      if (c.HasNormals()) c.normals[keep] = c.normals[i];
      if (c.HasColors()) c.colors[keep] = c.colors[i];
      if (c.HasQuality()) c.quality[keep] = c.quality[i];
    }
    ++keep;
  }
  c.positions.resize(keep);
  if (c.HasNormals()) c.normals.resize(keep);
  if (c.HasColors()) c.colors.resize(keep);
  if (c.HasQuality()) c.quality.resize(keep);
}

}  // namespace

const char* ToString(PlyFormat f) {
  switch (f) {
    case PlyFormat::kAscii: return "ascii";
    case PlyFormat::kBinaryLittleEndian: return "binary_little_endian";
    case PlyFormat::kBinaryBigEndian: return "binary_big_endian";
  }
  return "?";
}

const char* ToString(PlyType t) {
  switch (t) {
    case PlyType::kInt8: return "char";
    case PlyType::kUint8: return "uchar";
    case PlyType::kInt16: return "short";
    case PlyType::kUint16: return "ushort";
    case PlyType::kInt32: return "int";
    case PlyType::kUint32: return "uint";
    case PlyType::kFloat32: return "float";
    case PlyType::kFloat64: return "double";
  }
  return "?";
}

const PlyElement* PlyHeader::Find(const std::string& n) const {
  for (const auto& e : elements)
    if (e.name == n) return &e;
  return nullptr;
}

PlyHeader ReadPlyHeader(const std::filesystem::path& path) {
  const MappedFile bytes(path);
  return ParseHeader(bytes.data(), bytes.size(), path.string());
}

PlyData ParsePly(const char* data, std::size_t size, const std::string& name,
                 const PlyReadOptions& options) {
  PlyData out;
  out.header = ParseHeader(data, size, name);
  BodyReader r(data, size, out.header.body_offset, out.header.format, name);
  for (const auto& e : out.header.elements) {
    CheckCount(e, r, name);
    if (e.count == 0) continue;  // PCL writes "element face 0" with no properties
    if (e.name == "vertex") ReadVertices(e, r, out, name);
    else if (e.name == "face") ReadFaces(e, r, out, name);
    else SkipElement(e, r);
  }
  if (!r.OnlyWhitespaceLeft())
    throw InputError(Cat(name, ": ", r.remaining(), " bytes follow the last element at offset ",
                         r.pos(), ": the header's counts do not match the body"));
  const std::size_t nv = out.cloud.size();
  for (std::size_t t = 0; t < out.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (static_cast<std::size_t>(out.triangles[t][k]) >= nv)
        throw InputError(Cat(name, ": face index ", out.triangles[t][k], " (triangle ", t,
                             ") is out of range for ", nv, " vertices"));
  HandleNonFinite(out, name, options);
  return out;
}

PlyData ReadPly(const std::filesystem::path& path, const PlyReadOptions& options) {
  const MappedFile bytes(path);
  return ParsePly(bytes.data(), bytes.size(), path.string(), options);
}

// ---- writing ------------------------------------------------------------------------

namespace {

template <typename T>
void Put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

void PutAscii(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  out.append(buf, r.ptr);
}

std::string PlyHeaderText(const PointCloud& c, std::size_t faces, const PlyWriteOptions& o) {
  const char* real = o.double_precision ? "double" : "float";
  std::string out = Cat("ply\nformat ", ToString(o.format), " 1.0\ncomment written by sherd\n");
  for (const auto& comment : o.comments) out += Cat("comment ", comment, "\n");
  out += Cat("element vertex ", c.size(), "\n");
  for (const char* p : {"x", "y", "z"}) out += Cat("property ", real, " ", p, "\n");
  if (c.HasNormals())
    for (const char* p : {"nx", "ny", "nz"}) out += Cat("property ", real, " ", p, "\n");
  if (c.HasColors()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (c.HasQuality()) out += "property float quality\n";
  if (faces) out += Cat("element face ", faces, "\nproperty list uchar int vertex_indices\n");
  return out + "end_header\n";
}

template <typename T>
char* Store(char* q, T v) {
  std::memcpy(q, &v, sizeof(T));
  return q + sizeof(T);
}

template <typename Real>
char* StoreVector(char* q, const Eigen::Vector3f& v) {
  for (int k = 0; k < 3; ++k) q = Store<Real>(q, Real(v[k]));
  return q;
}

// Binary vertices are fixed-size records, so they are filled in place, in parallel.
template <typename Real>
void PutBinaryVertices(const PointCloud& c, std::string* out) {
  const std::size_t record = (c.HasNormals() ? 6 : 3) * sizeof(Real) + (c.HasColors() ? 3 : 0) + (c.HasQuality() ? 4 : 0);
  const std::size_t base = out->size();
  out->resize(base + record * c.size());
  char* data = out->data() + base;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, c.size(), 16384), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      char* q = StoreVector<Real>(data + i * record, c.positions[i]);
      if (c.HasNormals()) q = StoreVector<Real>(q, c.normals[i]);
      if (c.HasColors())
        for (int k = 0; k < 3; ++k) q = Store<std::uint8_t>(q, c.colors[i][k]);
      if (c.HasQuality()) Store<float>(q, c.quality[i]);
    }
  });
}

void PutAsciiVertices(const PointCloud& c, std::string* out) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k) *out += ' ';
      PutAscii(*out, c.positions[i][k]);
    }
    if (c.HasNormals())
      for (int k = 0; k < 3; ++k) {
        *out += ' ';
        PutAscii(*out, c.normals[i][k]);
      }
    if (c.HasColors())
      for (int k = 0; k < 3; ++k) *out += Cat(' ', int(c.colors[i][k]));
    if (c.HasQuality()) {
      *out += ' ';
      PutAscii(*out, c.quality[i]);
    }
    *out += '\n';
  }
}

}  // namespace

std::string SerializePly(const PointCloud& c, const std::vector<Eigen::Vector3i>& triangles,
                         const PlyWriteOptions& o) {
  c.Check();
  const bool ascii = o.format == PlyFormat::kAscii;
  SHERD_CHECK_INPUT(o.format != PlyFormat::kBinaryBigEndian, "writing big-endian PLY is not supported");
  std::string out = PlyHeaderText(c, triangles.size(), o);
  if (ascii) {
    out.reserve(out.size() + c.size() * 64 + triangles.size() * 24);
    PutAsciiVertices(c, &out);
  } else if (o.double_precision) {
    PutBinaryVertices<double>(c, &out);
  } else {
    PutBinaryVertices<float>(c, &out);
  }
  for (const auto& t : triangles) {
    if (ascii) {
      out += Cat("3 ", t[0], ' ', t[1], ' ', t[2], '\n');
    } else {
      Put<std::uint8_t>(out, 3);
      for (int k = 0; k < 3; ++k) Put<std::int32_t>(out, t[k]);
    }
  }
  return out;
}

void WritePly(const std::filesystem::path& path, const PointCloud& cloud, const PlyWriteOptions& o) {
  WriteFileAtomically(path, SerializePly(cloud, {}, o));
}

void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh, const PlyWriteOptions& o) {
  mesh.Check();
  PointCloud c = mesh.ToPointCloud();
  WriteFileAtomically(path, SerializePly(c, mesh.triangles, o));
}

}  // namespace sherd
