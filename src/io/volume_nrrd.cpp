// NRRD volumes (.nrrd with attached data, .nhdr with a detached data file), read and written
// here with zlib rather than through VTK: VTK 9.1's vtkNrrdReader drops "space directions"
// (orientation), reads any volume whose first axis has 9 voxels or fewer as a vector image,
// flips LAS data, and has no gzip encoding, which most NRRD writers (Slicer, ITK) use.
#include <zlib.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "volume_formats.hpp"

namespace usvs::io::detail {

namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

struct Fault {
  const std::string& path;
  [[noreturn]] void operator()(const std::string& what) const { throw core::InputError("volume '" + path + "': NRRD " + what); }
};

// NRRD's type names and their aliases -> (bytes, kind): kind 'i' signed, 'u' unsigned, 'f' float.
bool nrrd_type(const std::string& t, int& bytes, char& kind) {
  static const std::map<std::string, std::pair<int, char>> types = {
      {"signed char", {1, 'i'}}, {"int8", {1, 'i'}}, {"int8_t", {1, 'i'}},
      {"uchar", {1, 'u'}}, {"unsigned char", {1, 'u'}}, {"uint8", {1, 'u'}}, {"uint8_t", {1, 'u'}},
      {"short", {2, 'i'}}, {"short int", {2, 'i'}}, {"signed short", {2, 'i'}}, {"signed short int", {2, 'i'}},
      {"int16", {2, 'i'}}, {"int16_t", {2, 'i'}},
      {"ushort", {2, 'u'}}, {"unsigned short", {2, 'u'}}, {"unsigned short int", {2, 'u'}}, {"uint16", {2, 'u'}},
      {"uint16_t", {2, 'u'}},
      {"int", {4, 'i'}}, {"signed int", {4, 'i'}}, {"int32", {4, 'i'}}, {"int32_t", {4, 'i'}},
      {"uint", {4, 'u'}}, {"unsigned int", {4, 'u'}}, {"uint32", {4, 'u'}}, {"uint32_t", {4, 'u'}},
      {"longlong", {8, 'i'}}, {"long long", {8, 'i'}}, {"long long int", {8, 'i'}}, {"signed long long", {8, 'i'}},
      {"signed long long int", {8, 'i'}}, {"int64", {8, 'i'}}, {"int64_t", {8, 'i'}},
      {"ulonglong", {8, 'u'}}, {"unsigned long long", {8, 'u'}}, {"unsigned long long int", {8, 'u'}},
      {"uint64", {8, 'u'}}, {"uint64_t", {8, 'u'}},
      {"float", {4, 'f'}}, {"double", {8, 'f'}}};
  const auto it = types.find(t);
  if (it == types.end()) return false;
  bytes = it->second.first;
  kind = it->second.second;
  return true;
}

double decode(const unsigned char* p, int bytes, char kind, bool swap) {
  unsigned char b[8];
  for (int i = 0; i < bytes; ++i) b[i] = swap ? p[bytes - 1 - i] : p[i];
  switch (kind == 'f' ? bytes + 100 : kind == 'u' ? bytes + 10 : bytes) {
    case 1: { std::int8_t x; std::memcpy(&x, b, 1); return x; }
    case 2: { std::int16_t x; std::memcpy(&x, b, 2); return x; }
    case 4: { std::int32_t x; std::memcpy(&x, b, 4); return x; }
    case 8: { std::int64_t x; std::memcpy(&x, b, 8); return double(x); }
    case 11: return b[0];
    case 12: { std::uint16_t x; std::memcpy(&x, b, 2); return x; }
    case 14: { std::uint32_t x; std::memcpy(&x, b, 4); return x; }
    case 18: { std::uint64_t x; std::memcpy(&x, b, 8); return double(x); }
    case 104: { float x; std::memcpy(&x, b, 4); return x; }
    case 108: { double x; std::memcpy(&x, b, 8); return x; }
    default: return 0;
  }
}

// "(1,0,0) (0,1,0) none" -> one entry per axis; an empty vector for "none".
std::vector<std::vector<double>> parse_vectors(const std::string& s, const Fault& fault) {
  std::vector<std::vector<double>> out;
  std::size_t i = 0;
  while (i < s.size()) {
    if (std::isspace(static_cast<unsigned char>(s[i]))) { ++i; continue; }
    if (s.compare(i, 4, "none") == 0) { out.emplace_back(); i += 4; continue; }
    if (s[i] != '(') fault("malformed vector list '" + s + "'");
    const auto close = s.find(')', i);
    if (close == std::string::npos) fault("malformed vector list '" + s + "'");
    std::string inner = s.substr(i + 1, close - i - 1);
    std::replace(inner.begin(), inner.end(), ',', ' ');
    std::istringstream in(inner);
    std::vector<double> v;
    double x;
    while (in >> x) v.push_back(x);
    if (!in.eof()) fault("malformed vector '" + s.substr(i, close - i + 1) + "'");
    out.push_back(v);
    i = close + 1;
  }
  return out;
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  std::string x;
  while (in >> x) w.push_back(x);
  return w;
}

// Inflates a zlib or gzip stream; false when it is corrupt or ends early.
bool inflate_all(const std::string& in, std::string& out, std::size_t expected) {
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) return false;  // 32: detect gzip or zlib headers
  out.assign(expected, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = uInt(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  int rc = Z_OK;
  while (rc == Z_OK && z.avail_out > 0) rc = inflate(&z, Z_NO_FLUSH);
  const bool full = z.avail_out == 0 && (rc == Z_OK || rc == Z_STREAM_END);
  inflateEnd(&z);
  return full;
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace

core::Volume load_nrrd(const std::string& path) {
  const Fault fault{path};
  if (!std::filesystem::is_regular_file(path)) throw core::InputError("volume '" + path + "': no such file");
  const std::string bytes = read_file(path);
  if (bytes.empty()) throw core::InputError("volume '" + path + "': empty file");
  if (bytes.compare(0, 4, "NRRD") != 0) fault("header missing (the file does not start with NRRD000x)");

  // The header: lines up to the first empty line (or the end of a detached header).
  std::map<std::string, std::string> field;
  std::size_t pos = bytes.find('\n');
  if (pos == std::string::npos) fault("header has no end");
  ++pos;
  bool ended = false;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = std::min(eol + 1, bytes.size());
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) { ended = true; break; }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs: free comments
    const auto colon = line.find(": ");
    if (colon == std::string::npos) fault("malformed header line '" + line + "'");
    field[lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 2));
  }
  auto get = [&](const char* a, const char* b = nullptr) -> std::string {
    if (field.count(a)) return field[a];
    if (b && field.count(b)) return field[b];
    return "";
  };

  int bytes_per, dim = 0;
  char kind;
  if (!nrrd_type(lower(get("type")), bytes_per, kind)) fault("type '" + get("type") + "' is missing or not supported");
  try { dim = std::stoi(get("dimension")); } catch (...) { fault("dimension is missing"); }
  const auto sizes = words(get("sizes"));
  if (int(sizes.size()) != dim) fault("sizes do not match the dimension");
  if (dim != 3 && dim != 2) fault("only 2D and 3D scalar volumes are supported (dimension " + std::to_string(dim) + ")");
  const auto kinds = words(lower(get("kinds")));
  for (const auto& k : kinds)
    if (k != "domain" && k != "space" && k != "time" && k != "???" && k != "none")
      fault("axis kind '" + k + "': vector or list volumes are not supported");

  core::Volume v;
  v.size = Eigen::Vector3i::Ones();
  for (int a = 0; a < dim; ++a) {
    try { v.size(a) = std::stoi(sizes[a]); } catch (...) { fault("malformed sizes '" + get("sizes") + "'"); }
    if (v.size(a) <= 0) fault("sizes must be positive");
  }

  // Geometry: axis vectors from "space directions", else "spacings"; origin from "space origin".
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  const std::string space = lower(get("space"));
  if (space.find("time") != std::string::npos) fault("space '" + space + "' has time: not supported");
  if (!get("space directions").empty()) {
    const auto d = parse_vectors(get("space directions"), fault);
    if (int(d.size()) != dim) fault("space directions do not match the dimension");
    for (int a = 0; a < dim; ++a) {
      if (d[a].size() != 3) fault("space directions must be 3-vectors (2D spaces are not supported)");
      axes.col(a) = Eigen::Vector3d(d[a][0], d[a][1], d[a][2]);
    }
  } else if (!get("spacings").empty()) {
    const auto s = words(get("spacings"));
    if (int(s.size()) != dim) fault("spacings do not match the dimension");
    for (int a = 0; a < dim; ++a) {
      const double x = std::strtod(s[a].c_str(), nullptr);
      if (std::isfinite(x) && x != 0) axes(a, a) = x;  // "nan" = unknown: keep 1
    }
  }
  if (!get("space origin").empty()) {
    const auto o = parse_vectors(get("space origin"), fault);
    if (o.size() != 1 || o[0].size() != 3) fault("space origin must be one 3-vector");
    origin = Eigen::Vector3d(o[0][0], o[0][1], o[0][2]);
  }
  // To LPS (volume_io.hpp): RAS negates x and y, LAS negates y.
  Eigen::Vector3d flip = Eigen::Vector3d::Ones();
  if (space == "right-anterior-superior" || space == "ras") flip << -1, -1, 1;
  if (space == "left-anterior-superior" || space == "las") flip << 1, -1, 1;
  axes = flip.asDiagonal() * axes;
  origin = flip.asDiagonal() * origin;
  split_axes(axes, v, path);
  v.origin = origin;

  // The data: attached after the blank line, or in the named file (relative to the header).
  const std::string data_file = get("data file", "datafile");
  std::string payload;
  if (!data_file.empty()) {
    if (data_file.rfind("LIST", 0) == 0 || words(data_file).size() > 1) fault("multi-file data ('" + data_file + "') is not supported");
    std::filesystem::path p(data_file);
    if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
    if (!std::filesystem::is_regular_file(p)) fault("data file '" + p.string() + "' not found");
    payload = read_file(p.string());
  } else {
    if (!ended) fault("header has no blank line before the data");
    payload = bytes.substr(pos);
  }
  const long line_skip = std::strtol(get("line skip", "lineskip").c_str(), nullptr, 10);
  for (long l = 0; l < line_skip; ++l) {
    const auto eol = payload.find('\n');
    if (eol == std::string::npos) fault("line skip goes past the end of the data");
    payload.erase(0, eol + 1);
  }

  const std::size_t n = std::size_t(v.size.x()) * std::size_t(v.size.y()) * std::size_t(v.size.z());
  const std::size_t raw_size = n * std::size_t(bytes_per);
  const std::string encoding = lower(get("encoding"));
  const long byte_skip = std::strtol(get("byte skip", "byteskip").c_str(), nullptr, 10);
  std::string raw;
  if (encoding == "raw") {
    if (byte_skip == -1) {  // the data are the last bytes of the file
      if (payload.size() < raw_size) fault("data truncated");
      raw = payload.substr(payload.size() - raw_size);
    } else {
      if (byte_skip < 0 || std::size_t(byte_skip) > payload.size()) fault("byte skip beyond the data");
      if (payload.size() - std::size_t(byte_skip) < raw_size)
        fault("data truncated (" + std::to_string(payload.size() - std::size_t(byte_skip)) + " bytes, " +
              std::to_string(raw_size) + " expected)");
      raw = payload.substr(std::size_t(byte_skip), raw_size);
    }
  } else if (encoding == "gzip" || encoding == "gz") {
    if (byte_skip > 0) payload.erase(0, std::min(payload.size(), std::size_t(byte_skip)));
    if (!inflate_all(payload, raw, raw_size)) fault("gzip data corrupt or truncated");
  } else if (encoding == "ascii" || encoding == "text" || encoding == "txt") {
    std::istringstream in(payload);
    v.data.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      double x;
      if (!(in >> x)) fault("ascii data truncated or malformed");
      v.data[i] = float(x);
    }
  } else {
    fault("encoding '" + encoding + "' is not supported (raw, gzip, ascii)");
  }
  if (!raw.empty() || n == 0) {
    const std::string endian = lower(get("endian"));
    if (bytes_per > 1 && endian != "little" && endian != "big") fault("endian is missing");
    const bool swap = bytes_per > 1 && (endian == "big") != (std::endian::native == std::endian::big);
    v.data.resize(n);
    const auto* p = reinterpret_cast<const unsigned char*>(raw.data());
    for (std::size_t i = 0; i < n; ++i) v.data[i] = float(decode(p + i * std::size_t(bytes_per), bytes_per, kind, swap));
  }
  check_volume(v, path);
  return v;
}

void save_nrrd(const std::string& path, const core::Volume& v) {
  const Storage storage = narrowest(v.data);
  const bool u8 = storage == Storage::u8, i16 = storage == Storage::i16;
  std::string raw;
  const std::size_t n = v.data.size();
  if (u8) {
    raw.resize(n);
    for (std::size_t i = 0; i < n; ++i) raw[i] = char(static_cast<unsigned char>(v.data[i]));
  } else if (i16) {
    raw.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto x = std::int16_t(v.data[i]);
      std::memcpy(&raw[2 * i], &x, 2);
    }
  } else {
    raw.resize(4 * n);
    std::memcpy(raw.data(), v.data.data(), 4 * n);
  }

  // gzip stream (windowBits 15 + 16)
  z_stream z{};
  if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw core::InputError("volume '" + path + "': zlib failed");
  std::string packed(deflateBound(&z, uLong(raw.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(raw.data());
  z.avail_in = uInt(raw.size());
  z.next_out = reinterpret_cast<Bytef*>(packed.data());
  z.avail_out = uInt(packed.size());
  const int rc = deflate(&z, Z_FINISH);
  packed.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw core::InputError("volume '" + path + "': zlib compression failed");

  std::ostringstream h;
  h.precision(17);
  h << "NRRD0004\n# written by usvs\n"
    << "type: " << (u8 ? "uint8" : i16 ? "int16" : "float") << "\n"
    << "dimension: 3\nspace: left-posterior-superior\n"
    << "sizes: " << v.size.x() << " " << v.size.y() << " " << v.size.z() << "\nspace directions:";
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d d = v.direction.col(a) * v.spacing(a);
    h << " (" << d.x() << "," << d.y() << "," << d.z() << ")";
  }
  h << "\nkinds: domain domain domain\nendian: " << (std::endian::native == std::endian::big ? "big" : "little") << "\nencoding: gzip\n"
    << "space origin: (" << v.origin.x() << "," << v.origin.y() << "," << v.origin.z() << ")\n\n";
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << h.str();
  f.write(packed.data(), std::streamsize(packed.size()));
  f.close();
  if (!f) throw core::InputError("volume '" + path + "': cannot write the file");
}

}  // namespace usvs::io::detail
