// The structure of a mesh file, checked before CGAL's readers see it (mesh_formats.hpp): they
// trust the counts and list lengths a file declares (OFF resizes to them, PLY loops over them),
// so a damaged count would make them allocate or loop without bound. This walk allocates
// nothing for what the file declares, and every number is parsed with range checks.
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "mesh_formats.hpp"
#include "usvs/core/errors.hpp"

namespace usvs::io::detail {

namespace {

constexpr std::uint64_t kMaxCount = (std::uint64_t(1) << 31) - 1;  // vertices, faces
constexpr std::uint64_t kMaxPolygon = 65535;                         // vertices of one face
constexpr double kMaxNormal2 = 1.01 * 1.01;  // STL facet normals: unit or zero, single precision

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw core::InputError("mesh '" + path + "': " + what);
}

std::string read_all(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) fail(path, "cannot read the file size");
  if (size > (std::uint64_t(1) << 31)) fail(path, "file larger than 2 GiB");
  std::ifstream f(path, std::ios::binary);
  std::string s(size, '\0');
  if (!f.read(s.data(), std::streamsize(size))) fail(path, "cannot read the file");
  return s;
}

// Whitespace-separated tokens of a text, with the line of each for messages.
class Tokens {
 public:
  Tokens(const std::string& text, std::size_t from) : s_(text), i_(from) {}
  bool next(std::string& tok) {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    if (i_ >= s_.size()) return false;
    const std::size_t a = i_;
    while (i_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    tok.assign(s_, a, i_ - a);
    return true;
  }
  [[nodiscard]] bool at_end() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    return i_ >= s_.size();
  }

 private:
  const std::string& s_;
  std::size_t i_;
};

// A finite double in the normal range (or zero); an underflow (1e-320) or overflow (1e400) is a
// range error, as is a subnormal or non-finite value.
bool real(const std::string& t, double& x) {
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  x = std::strtod(t.c_str(), &end);
  return errno == 0 && end == t.c_str() + t.size() && std::isfinite(x) && (x == 0 || std::isnormal(x));
}
bool whole(const std::string& t, long long& x) {
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  x = std::strtoll(t.c_str(), &end, 10);
  return errno == 0 && end == t.c_str() + t.size();
}
bool count(const std::string& t, std::uint64_t& n) {
  long long x;
  if (!whole(t, x) || x < 0 || std::uint64_t(x) > kMaxCount) return false;
  n = std::uint64_t(x);
  return true;
}

// ------------------------------------------------------------------------------------------
// PLY

struct PlyProperty {
  std::string name;
  int size = 0;            // bytes of the value (scalar) or of the entries (list)
  char kind = 'f';         // 'i' signed, 'u' unsigned, 'f' floating
  bool list = false;
  int count_size = 0;      // list: bytes of the length
  char count_kind = 'u';
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

// An ascii integer within its declared type (CGAL's reader would wrap a uchar 300 to 44).
bool fits(long long x, int size, char kind) {
  if (kind == 'u') return x >= 0 && (size >= 8 || std::uint64_t(x) < (std::uint64_t(1) << (8 * size)));
  const long long half = size >= 8 ? LLONG_MAX : (1LL << (8 * size - 1));
  return x >= -half && x < half;
}

bool ply_type(const std::string& t, int& size, char& kind) {
  static const std::map<std::string, std::pair<int, char>> types = {
      {"char", {1, 'i'}}, {"int8", {1, 'i'}}, {"uchar", {1, 'u'}}, {"uint8", {1, 'u'}},
      {"short", {2, 'i'}}, {"int16", {2, 'i'}}, {"ushort", {2, 'u'}}, {"uint16", {2, 'u'}},
      {"int", {4, 'i'}}, {"int32", {4, 'i'}}, {"uint", {4, 'u'}}, {"uint32", {4, 'u'}},
      {"float", {4, 'f'}}, {"float32", {4, 'f'}}, {"double", {8, 'f'}}, {"float64", {8, 'f'}}};
  const auto it = types.find(t);
  if (it == types.end()) return false;
  size = it->second.first;
  kind = it->second.second;
  return true;
}

// One binary value as a double (integers exactly up to 2^53); `ok` false for a non-finite or
// subnormal float.
double ply_binary(const unsigned char* p, int size, char kind, bool swap, bool& ok) {
  unsigned char b[8];
  for (int i = 0; i < size; ++i) b[i] = swap ? p[size - 1 - i] : p[i];
  ok = true;
  if (kind == 'f') {
    double x;
    if (size == 4) {
      float f;
      std::memcpy(&f, b, 4);
      x = f;
      ok = std::isfinite(f) && (f == 0 || std::isnormal(f));
    } else {
      std::memcpy(&x, b, 8);
      ok = std::isfinite(x) && (x == 0 || std::isnormal(x));
    }
    return x;
  }
  std::uint64_t u = 0;
  for (int i = size - 1; i >= 0; --i) u = (u << 8) | b[i];
  if (kind == 'i' && (u >> (8 * size - 1)) & 1) return double(std::int64_t(u) - (std::int64_t(1) << (8 * size)));
  return double(u);
}

void validate_ply(const std::string& path) {
  const std::string s = read_all(path);
  // The header: text lines up to end_header.
  const std::size_t end = s.find("end_header");
  if (s.compare(0, 3, "ply") != 0 || (s.size() > 3 && s[3] != '\n' && s[3] != '\r')) fail(path, "PLY: not a PLY file (no 'ply' magic line)");
  if (end == std::string::npos || end > (1u << 20)) fail(path, "PLY: header truncated (no end_header)");
  std::size_t body = s.find('\n', end);
  if (body == std::string::npos) fail(path, "PLY: header truncated (no line end after end_header)");
  ++body;
  std::istringstream header(s.substr(0, end));
  std::string line, format;
  std::vector<PlyElement> elements;
  std::getline(header, line);
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream in(line);
    std::string key;
    if (!(in >> key) || key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      std::string version;
      std::string extra;
      in >> format >> version;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        fail(path, "PLY: unknown format '" + format + "'");
      if (version != "1.0" || (in >> extra)) fail(path, "PLY: bad format line '" + line.substr(0, 60) + "' (version 1.0 expected)");
    } else if (key == "element") {
      PlyElement e;
      std::string n;
      if (!(in >> e.name >> n) || !count(n, e.count)) fail(path, "PLY: bad element line '" + line + "' (a count of 0 to 2^31-1)");
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) fail(path, "PLY: property before any element");
      PlyProperty p;
      std::string t;
      in >> t;
      if (t == "list") {
        std::string ct, it;
        in >> ct >> it;
        p.list = true;
        if (!ply_type(ct, p.count_size, p.count_kind) || p.count_kind == 'f') fail(path, "PLY: bad list length type '" + ct + "'");
        if (!ply_type(it, p.size, p.kind)) fail(path, "PLY: unknown property type '" + it + "'");
      } else if (!ply_type(t, p.size, p.kind)) {
        fail(path, "PLY: unknown property type '" + t + "'");
      }
      if (!(in >> p.name)) fail(path, "PLY: property without a name");
      elements.back().properties.push_back(p);
    } else {
      fail(path, "PLY: unknown header line '" + line.substr(0, 60) + "'");
    }
  }
  if (format.empty()) fail(path, "PLY: no format line");
  // What CGAL's reader takes without checking a type (it would dereference a null pointer): the
  // coordinates, colours and indices it finds by name, in the elements it knows by name.
  std::uint64_t vertices = 0;
  int vertex_elements = 0, face_elements = 0;
  for (const auto& e : elements) {
    if (e.name == "vertices" || e.name == "faces" || e.name == "halfedge")
      fail(path, "PLY: element '" + e.name + "' is not supported (one 'vertex' and one 'face' element)");
    std::set<std::string> names;
    for (const auto& p : e.properties) {
      if (!names.insert(p.name).second) fail(path, "PLY: property '" + p.name + "' twice in element " + e.name);
      const bool colour = p.name == "red" || p.name == "green" || p.name == "blue" || p.name == "r" || p.name == "g" || p.name == "b";
      if (colour && (e.name == "vertex" || e.name == "face") && (p.list || p.size != 1 || p.kind != 'u'))
        fail(path, "PLY: colour property '" + p.name + "' of element " + e.name + " is not a uchar");
    }
    if (e.name == "vertex") {
      ++vertex_elements;
      vertices = e.count;
      for (const char* c : {"x", "y", "z"}) {
        const auto it = std::find_if(e.properties.begin(), e.properties.end(), [&](const PlyProperty& p) { return p.name == c; });
        if (it == e.properties.end()) fail(path, "PLY: the vertex element lacks x, y or z");
        if (it->list || it->kind != 'f') fail(path, std::string("PLY: vertex property ") + c + " is not a float or double");
      }
    }
    face_elements += e.name == "face";
  }
  if (face_elements == 0) fail(path, "PLY: no face element");
  if (vertex_elements > 1 || face_elements > 1) fail(path, "PLY: more than one vertex or face element");

  auto is_indices = [](const PlyElement& e, const PlyProperty& p) {
    return e.name == "face" && p.list && (p.name == "vertex_indices" || p.name == "vertex_index");
  };
  const std::uint64_t available = s.size() - body;
  if (format == "ascii") {
    // Each value takes a character and a separator at least.
    std::uint64_t least = 0;
    for (const auto& e : elements) least += e.count * e.properties.size() * 2;
    if (least > available + 1) fail(path, "PLY: the element counts need more data than the file holds (truncated or bad counts)");
    Tokens tokens(s, body);
    std::string t;
    for (const auto& e : elements)
      for (std::uint64_t k = 0; k < e.count; ++k)
        for (const auto& p : e.properties) {
          std::uint64_t n = 1;
          if (p.list) {
            if (!tokens.next(t)) fail(path, "PLY: data truncated in element " + e.name + " " + std::to_string(k));
            long long len;
            if (!whole(t, len) || !fits(len, p.count_size, p.count_kind) || len < 0 || std::uint64_t(len) > kMaxPolygon)
              fail(path, "PLY: bad list length '" + t.substr(0, 40) + "' in element " + e.name + " " + std::to_string(k));
            n = std::uint64_t(len);
          }
          for (std::uint64_t j = 0; j < n; ++j) {
            if (!tokens.next(t)) fail(path, "PLY: data truncated in element " + e.name + " " + std::to_string(k));
            double x;
            long long v;
            if (p.kind == 'f' ? !real(t, x) : !(whole(t, v) && fits(v, p.size, p.kind))) fail(path, "PLY: bad number '" + t.substr(0, 40) + "' in element " + e.name + " " + std::to_string(k));
            if (is_indices(e, p) && (v < 0 || std::uint64_t(v) >= vertices))
              fail(path, "PLY: face " + std::to_string(k) + " refers to vertex " + std::to_string(v) + " of " + std::to_string(vertices));
          }
        }
    if (!tokens.at_end()) fail(path, "PLY: more data than the element counts declare");
    return;
  }
  const bool swap = format == "binary_big_endian";
  std::uint64_t least = 0;
  for (const auto& e : elements) {
    std::uint64_t each = 0;
    for (const auto& p : e.properties) each += std::uint64_t(p.list ? p.count_size : p.size);
    least += e.count * each;
  }
  if (least > available) fail(path, "PLY: the element counts need at least " + std::to_string(least) + " bytes, the file has " + std::to_string(available) + " (truncated or bad counts)");
  const auto* p0 = reinterpret_cast<const unsigned char*>(s.data());
  std::uint64_t at = body;
  bool ok = true;
  for (const auto& e : elements)
    for (std::uint64_t k = 0; k < e.count; ++k)
      for (const auto& p : e.properties) {
        std::uint64_t n = 1;
        if (p.list) {
          if (at + std::uint64_t(p.count_size) > s.size()) fail(path, "PLY: data truncated in element " + e.name + " " + std::to_string(k));
          const double len = ply_binary(p0 + at, p.count_size, p.count_kind, swap, ok);
          at += std::uint64_t(p.count_size);
          if (len < 0 || len > double(kMaxPolygon)) fail(path, "PLY: bad list length " + std::to_string(len) + " in element " + e.name + " " + std::to_string(k));
          n = std::uint64_t(len);
        }
        if (at + n * std::uint64_t(p.size) > s.size()) fail(path, "PLY: data truncated in element " + e.name + " " + std::to_string(k));
        for (std::uint64_t j = 0; j < n; ++j, at += std::uint64_t(p.size)) {
          const double x = ply_binary(p0 + at, p.size, p.kind, swap, ok);
          if (!ok) fail(path, "PLY: a value of element " + e.name + " " + std::to_string(k) + " is not a finite normal number");
          if (is_indices(e, p) && (x < 0 || x >= double(vertices)))
            fail(path, "PLY: face " + std::to_string(k) + " refers to vertex " + std::to_string(std::int64_t(x)) + " of " + std::to_string(vertices));
        }
      }
  if (at != s.size()) fail(path, "PLY: " + std::to_string(s.size() - at) + " bytes more than the element counts declare");
}

// ------------------------------------------------------------------------------------------
// OFF: line by line (every OFF writer puts a vertex or a face on one line).

void validate_off(const std::string& path) {
  std::istringstream in(read_all(path));
  std::string line;
  std::vector<std::string> toks;
  auto next_line = [&]() {  // the next line with tokens, comments removed
    while (std::getline(in, line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      std::istringstream ls(line);
      toks.clear();
      std::string t;
      while (ls >> t) toks.push_back(t);
      if (!toks.empty()) return true;
    }
    return false;
  };
  if (!next_line()) fail(path, "OFF: empty");
  const std::string magic = toks[0];
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0) fail(path, "OFF: not an OFF file (no OFF keyword)");
  if (magic != "OFF" && magic != "COFF" && magic != "NOFF" && magic != "CNOFF" && magic != "STOFF" && magic != "STCOFF" && magic != "STNOFF")
    fail(path, "OFF: the variant '" + magic + "' is not supported");
  toks.erase(toks.begin());
  if (!toks.empty() && toks[0] == "BINARY") fail(path, "OFF: binary OFF is not supported");
  if (toks.empty() && !next_line()) fail(path, "OFF: no vertex and face counts");
  std::uint64_t nv = 0, nf = 0, ne = 0;
  if (toks.size() < 2 || toks.size() > 3 || !count(toks[0], nv) || !count(toks[1], nf) || (toks.size() == 3 && !count(toks[2], ne)))
    fail(path, "OFF: bad counts line (vertices faces [edges], each 0 to 2^31-1)");
  // What a vertex line holds: x y z, then a normal (N), texture coordinates (ST), a colour (C:
  // an index or 3 or 4 components). A line with other numbers is damaged, not read in part.
  const bool normals = magic.find('N') != std::string::npos, colours = magic.find('C') != std::string::npos,
             texture = magic.rfind("ST", 0) == 0;
  const std::size_t vertex_numbers = 3 + (normals ? 3 : 0) + (texture ? 2 : 0);
  const auto size = std::filesystem::file_size(path);
  if (nv * 6 + nf * 8 > size) fail(path, "OFF: " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces cannot fit in " + std::to_string(size) + " bytes (truncated or bad counts)");
  for (std::uint64_t v = 0; v < nv; ++v) {
    if (!next_line()) fail(path, "OFF: truncated at vertex " + std::to_string(v) + " of " + std::to_string(nv));
    double x;
    const std::size_t extra = toks.size() - std::min(toks.size(), vertex_numbers);
    if (toks.size() < vertex_numbers || (extra && !(colours && (extra == 1 || extra == 3 || extra == 4))))
      fail(path, "OFF: vertex " + std::to_string(v) + " has " + std::to_string(toks.size()) + " numbers (" + magic + ": " +
                     std::to_string(vertex_numbers) + (colours ? " and a colour" : "") + ")");
    for (const auto& t : toks)
      if (!real(t, x)) fail(path, "OFF: bad number '" + t.substr(0, 40) + "' at vertex " + std::to_string(v));
  }
  std::size_t face_colour = 0;
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!next_line()) fail(path, "OFF: truncated at face " + std::to_string(f) + " of " + std::to_string(nf));
    long long n;
    if (!whole(toks[0], n) || n < 3 || std::uint64_t(n) > std::min<std::uint64_t>(kMaxPolygon, nv) || toks.size() < std::size_t(n) + 1)
      fail(path, "OFF: face " + std::to_string(f) + " has a bad vertex count '" + toks[0].substr(0, 40) + "'");
    // After the indices: nothing, or a colour (an index, or 3 or 4 components: integers 0 to
    // 255 or reals 0 to 1), the same on every face.
    const std::size_t colour = toks.size() - 1 - std::size_t(n);
    if (colour != 0 && colour != 1 && colour != 3 && colour != 4)
      fail(path, "OFF: face " + std::to_string(f) + " has " + std::to_string(colour) + " numbers after its " + std::to_string(n) + " indices");
    if (f == 0) face_colour = colour;
    else if (colour != face_colour)
      fail(path, "OFF: face " + std::to_string(f) + " has " + std::to_string(colour) + " colour numbers, face 0 has " + std::to_string(face_colour));
    for (std::size_t j = 1; j < toks.size(); ++j) {
      long long i;
      double x;
      if (j <= std::size_t(n)) {
        if (!whole(toks[j], i) || i < 0 || std::uint64_t(i) >= nv)
          fail(path, "OFF: face " + std::to_string(f) + " refers to vertex '" + toks[j].substr(0, 40) + "' of " + std::to_string(nv));
      } else if (!real(toks[j], x) || x < 0 || x > 255 || (x > 1 && x != std::floor(x))) {
        fail(path, "OFF: bad colour '" + toks[j].substr(0, 40) + "' at face " + std::to_string(f));
      }
    }
  }
  if (next_line()) fail(path, "OFF: more lines than the counts declare");
}

// ------------------------------------------------------------------------------------------
// OBJ: the lines CGAL's reader reads (v, f), numbers and indices checked.

void validate_obj(const std::string& path) {
  std::istringstream in(read_all(path));
  std::string line, key, t;
  std::uint64_t nv = 0, nf = 0, nvt = 0, nvn = 0, lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    if (!(ls >> key)) continue;
    const std::string where = " on line " + std::to_string(lineno);
    if (key == "v") {
      int k = 0;
      double x;
      while (ls >> t) {
        if (!real(t, x)) fail(path, "OBJ: bad number '" + t.substr(0, 40) + "'" + where);
        ++k;
      }
      if (k < 3 || k > 4 + 3) fail(path, "OBJ: a vertex needs 3 coordinates" + where);
      ++nv;
    } else if (key == "vt" || key == "vn") {
      int k = 0;
      double x;
      while (ls >> t) {
        if (!real(t, x)) fail(path, "OBJ: bad number '" + t.substr(0, 40) + "'" + where);
        ++k;
      }
      if (key == "vn" ? k != 3 : (k < 1 || k > 3)) fail(path, "OBJ: a " + key + " line with " + std::to_string(k) + " numbers" + where);
      ++(key == "vt" ? nvt : nvn);
    } else if (key == "f") {
      // CGAL's reader skips to the next space after each index: a tab would hide vertices.
      if (line.find('\t') != std::string::npos) fail(path, "OBJ: a tab in a face line (indices are separated by spaces)" + where);
      int k = 0;
      // v, v/vt, v//vn or v/vt/vn: each index within what came before (negative: counted back).
      const auto in_range = [](const std::string& x, std::uint64_t n) {
        long long i;
        return whole(x, i) && i != 0 && ((i > 0 && std::uint64_t(i) <= n) || (i < 0 && std::uint64_t(-i) <= n));
      };
      while (ls >> t) {
        std::vector<std::string> parts;
        for (std::size_t a = 0, b; a <= t.size(); a = b + 1) {
          b = std::min(t.find('/', a), t.size());
          parts.push_back(t.substr(a, b - a));
        }
        if (parts.size() > 3 || !in_range(parts[0], nv))
          fail(path, "OBJ: face refers to vertex '" + t.substr(0, 40) + "' of the " + std::to_string(nv) + " before it" + where);
        if ((parts.size() > 1 && !parts[1].empty() && !in_range(parts[1], nvt)) || (parts.size() == 2 && parts[1].empty()) ||
            (parts.size() == 3 && !in_range(parts[2], nvn)))
          fail(path, "OBJ: face corner '" + t.substr(0, 40) + "' refers to a texture coordinate or normal that is not there" + where);
        ++k;
      }
      if (k < 3) fail(path, "OBJ: a face needs 3 vertices" + where);
      if (std::uint64_t(k) > kMaxPolygon) fail(path, "OBJ: a face with more than 65535 vertices" + where);
      ++nf;
    }
    if (nv > kMaxCount || nf > kMaxCount) fail(path, "OBJ: more than 2^31 vertices or faces");
  }
  if (nf == 0) fail(path, "OBJ: no faces");
}

// ------------------------------------------------------------------------------------------
// STL: binary when its size is 84 + 50 n for the n it declares, else ASCII with every keyword
// in its place.

void validate_stl(const std::string& path) {
  const std::string s = read_all(path);
  if (s.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, s.data() + 80, 4);
    if (std::uint64_t(s.size()) == 84 + 50 * std::uint64_t(n)) {
      if (n == 0) fail(path, "STL: no triangles");
      for (std::uint64_t f = 0; f < n; ++f) {
        double normal2 = 0;
        for (int c = 0; c < 12; ++c) {
          float x;
          std::memcpy(&x, s.data() + 84 + 50 * f + 4 * std::uint64_t(c), 4);
          if (!std::isfinite(x) || !(x == 0 || std::isnormal(x)))
            fail(path, "STL: triangle " + std::to_string(f) + " has a value that is not a finite normal number");
          if (c < 3) normal2 += double(x) * double(x);
        }
        if (normal2 > kMaxNormal2) fail(path, "STL: the normal of triangle " + std::to_string(f) + " is longer than 1 (damaged)");
      }
      return;
    }
  }
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || s.compare(first, 5, "solid") != 0) {
    std::uint64_t n = 0;
    if (s.size() >= 84) std::memcpy(&n, s.data() + 80, 4);
    fail(path, "STL: neither ASCII (no 'solid') nor binary (" + std::to_string(s.size()) + " bytes, but 84 + 50 x " + std::to_string(n & 0xffffffffu) +
                   " for the triangle count it declares)");
  }
  // solid [name]  (facet normal n n n outer loop (vertex x y z){3} endloop endfacet)*  endsolid [name]
  std::size_t at = s.find('\n', first);
  at = at == std::string::npos ? s.size() : at + 1;
  Tokens tokens(s, at);
  std::string t;
  std::uint64_t facets = 0;
  auto expect = [&](const char* word) {
    if (!tokens.next(t) || t != word) fail(path, "STL: '" + std::string(word) + "' expected in facet " + std::to_string(facets) + ", found '" + t.substr(0, 40) + "'");
  };
  auto numbers = [&](int n) {
    double x, sum2 = 0;
    for (int i = 0; i < n; ++i) {
      if (!tokens.next(t) || !real(t, x)) fail(path, "STL: bad number '" + t.substr(0, 40) + "' in facet " + std::to_string(facets));
      sum2 += x * x;
    }
    return sum2;
  };
  while (true) {
    if (!tokens.next(t)) fail(path, "STL: truncated (no endsolid)");
    if (t == "endsolid") break;
    if (t != "facet") fail(path, "STL: 'facet' or 'endsolid' expected, found '" + t.substr(0, 40) + "'");
    expect("normal");
    if (numbers(3) > kMaxNormal2) fail(path, "STL: the normal of facet " + std::to_string(facets) + " is longer than 1 (damaged)");
    expect("outer");
    expect("loop");
    for (int v = 0; v < 3; ++v) {
      expect("vertex");
      numbers(3);
    }
    expect("endloop");
    expect("endfacet");
    if (++facets > kMaxCount) fail(path, "STL: more than 2^31 facets");
  }
  if (facets == 0) fail(path, "STL: no facets");
  // endsolid's name, on its line; then nothing.
  const std::size_t rest = s.find("endsolid", at);
  std::size_t eol = rest == std::string::npos ? std::string::npos : s.find('\n', rest);
  if (eol != std::string::npos && s.find_first_not_of(" \t\r\n", eol) != std::string::npos)
    fail(path, "STL: data after endsolid");
}

}  // namespace

MeshFormat mesh_format_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".ply") return MeshFormat::ply;
  if (ext == ".off") return MeshFormat::off;
  if (ext == ".obj") return MeshFormat::obj;
  if (ext == ".stl") return MeshFormat::stl;
  return MeshFormat::unknown;
}

void validate_mesh_file(const std::string& path, MeshFormat format) {
  switch (format) {
    case MeshFormat::ply: validate_ply(path); break;
    case MeshFormat::off: validate_off(path); break;
    case MeshFormat::obj: validate_obj(path); break;
    case MeshFormat::stl: validate_stl(path); break;
    case MeshFormat::unknown: fail(path, "unsupported extension (PLY, OFF, OBJ or STL)");
  }
}

}  // namespace usvs::io::detail
