// Bounds on a volume's payload before a reader allocates it (docs/bad-inputs.md): the minimal
// scan of a header for where its voxels are and how they are encoded, and the check that the
// payload holds what the sizes (read by ITK) promise. Only the fields needed for that are looked
// at here; sizes, types and geometry come from ITK (volume_itk.cpp).
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "volume_formats.hpp"

namespace usvs::io::detail {

namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// At most `most` characters of a header's text for a message, non-printable bytes as '?'.
std::string shown(const std::string& s, std::size_t most = 40) {
  std::string t = s.substr(0, most);
  for (char& c : t)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  return t;
}

// A number for a message, in six significant digits (1.70141e+38, not 39 digits).
std::string number(double x) { return (std::ostringstream() << x).str(); }

// A whole token as a finite double in the normal range (or zero): an underflow, overflow, NaN or
// trailing junk is refused.
bool real_value(const std::string& t, double& x) {
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  x = std::strtod(t.c_str(), &end);
  return errno == 0 && end == t.c_str() + t.size() && std::isfinite(x) && (x == 0 || std::isnormal(x));
}
bool whole_value(const std::string& t, long long& x) {
  if (t.empty() || !(std::isdigit(static_cast<unsigned char>(t[0])) || t[0] == '-' || t[0] == '+')) return false;
  errno = 0;
  char* end = nullptr;
  x = std::strtoll(t.c_str(), &end, 10);
  return errno == 0 && end == t.c_str() + t.size();
}
std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}

std::uint64_t size_of(const std::string& path, const std::string& data_path) {
  std::error_code ec;
  if (!fs::is_regular_file(data_path, ec)) fail(path, "data file '" + shown(data_path, 400) + "' not found");
  const auto n = fs::file_size(data_path, ec);
  if (ec) fail(path, "cannot read the size of '" + data_path + "'");
  return n;
}

// A whole number in a header field, or `fallback` when absent; anything else is a fault.
std::int64_t integer(const std::string& path, const std::map<std::string, std::string>& fields,
                     std::initializer_list<const char*> keys, std::int64_t fallback) {
  for (const char* k : keys) {
    const auto it = fields.find(k);
    if (it == fields.end()) continue;
    errno = 0;
    char* end = nullptr;
    const long long x = std::strtoll(it->second.c_str(), &end, 10);
    if (errno != 0 || end == it->second.c_str() || trim(end) != "") fail(path, std::string(k) + " is not a whole number: '" + shown(it->second) + "'");
    return x;
  }
  return fallback;
}

std::string relative_to(const std::string& header, const std::string& name) {
  fs::path p(name);
  if (p.is_relative()) p = fs::path(header).parent_path() / p;
  return p.string();
}

// The header lines of a text format, up to the line for which `last` is true or a blank line;
// `bytes` gets the length read (where attached data start).
template <typename Last>
std::vector<std::string> header_lines(const std::string& path, std::uint64_t& bytes, bool& ended, Last last) {
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path, "cannot open the file");
  std::vector<std::string> lines;
  std::string line;
  bytes = 0;
  ended = false;
  constexpr std::uint64_t kMaxHeader = 1 << 20;
  while (bytes < kMaxHeader && std::getline(f, line)) {
    bytes += line.size() + (f.eof() ? 0 : 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      ended = true;
      break;
    }
    lines.push_back(line);
    if (last(line)) {
      ended = true;
      break;
    }
  }
  if (bytes >= kMaxHeader) fail(path, "header longer than 1 MiB");
  return lines;
}

Payload scan_metaimage(const std::string& path) {
  std::uint64_t bytes = 0;
  bool ended = false;
  const auto key_of = [](const std::string& line) { return trim(line.substr(0, line.find('='))); };
  const auto lines = header_lines(path, bytes, ended, [&](const std::string& l) { return key_of(l) == "ElementDataFile"; });
  // metaio skips lines and fields it does not know, and takes defaults for what is missing: a
  // damaged key ("ElementSp?cing") would silently become a spacing of 1. Every line must be a
  // field metaio reads, given once, or one it skips that writers put there for other readers
  // (Kinds: the NRRD-style axis kinds the PLUS toolkit writes, as in volumes/plus_spine.mha).
  static const std::set<std::string> kKeys = {"Kinds",
      "Comment", "AcquisitionDate", "ObjectType", "ObjectSubType", "NDims", "Name", "ID", "ParentID", "Color",
      "CompressedData", "CompressedDataSize", "BinaryData", "BinaryDataByteOrderMSB", "ElementByteOrderMSB",
      "Position", "Offset", "Origin", "Orientation", "Rotation", "TransformMatrix", "CenterOfRotation", "DistanceUnits",
      "AnatomicalOrientation", "ElementSpacing", "DimSize", "HeaderSize", "HeaderSizePerSlice", "Modality",
      "SequenceID", "ElementMin", "ElementMax", "ElementNumberOfChannels", "ElementSize", "ElementType",
      "ElementDataFile", "ElementToIntensityFunctionSlope", "ElementToIntensityFunctionOffset"};
  std::map<std::string, std::string> fields;
  for (const auto& l : lines) {
    if (l.find('=') == std::string::npos) fail(path, "MetaImage: header line without '=': '" + shown(l) + "'");
    const std::string key = key_of(l);
    if (!kKeys.count(key)) fail(path, "MetaImage: unknown header field '" + shown(key) + "'");
    if (fields.count(key)) fail(path, "MetaImage: header field " + key + " given twice");
    fields[key] = trim(l.substr(l.find('=') + 1));
  }
  if (!fields.count("ElementDataFile")) fail(path, "MetaImage: no ElementDataFile in the header (not a MetaImage file, or truncated)");
  if (fields.count("ObjectType") && fields["ObjectType"] != "Image") fail(path, "MetaImage: ObjectType is '" + shown(fields["ObjectType"]) + "', not Image");
  // metaio keeps DimSize and friends in arrays of 10; ITK's ImageIO takes at most 4.
  const std::int64_t ndims = integer(path, fields, {"NDims"}, -1);
  if (ndims < 2 || ndims > 4) fail(path, "MetaImage: NDims must be 2, 3 or 4 (is " + (fields.count("NDims") ? fields["NDims"] : "absent") + ")");
  // The numeric fields: exactly as many numbers as NDims asks, each in range (metaio reads
  // what it can and leaves the rest at its defaults).
  const auto numbers = [&](const char* key, std::size_t n, bool whole) {
    if (!fields.count(key)) return;
    const auto w = words(fields[key]);
    if (w.size() != n) fail(path, std::string("MetaImage: ") + key + " needs " + std::to_string(n) + " numbers, has " + std::to_string(w.size()));
    for (const auto& t : w) {
      double x;
      long long k;
      if (whole ? !whole_value(t, k) : !real_value(t, x)) fail(path, std::string("MetaImage: bad number '") + shown(t) + "' in " + key);
    }
  };
  const auto nd = std::size_t(ndims);
  if (!fields.count("DimSize")) fail(path, "MetaImage: no DimSize");
  if (!fields.count("ElementSpacing") && !fields.count("ElementSize"))  // metaio would take 1 mm
    fail(path, "MetaImage: no ElementSpacing (a volume states its voxel size)");
  numbers("DimSize", nd, true);
  for (const char* k : {"ElementSpacing", "ElementSize", "Offset", "Origin", "Position", "CenterOfRotation"}) numbers(k, nd, false);
  for (const char* k : {"TransformMatrix", "Rotation", "Orientation"}) numbers(k, nd * nd, false);
  for (const char* k : {"BinaryData", "CompressedData", "BinaryDataByteOrderMSB", "ElementByteOrderMSB"})
    if (fields.count(k) && lower(fields[k]) != "true" && lower(fields[k]) != "false")
      fail(path, std::string("MetaImage: ") + k + " must be True or False (is '" + shown(fields[k]) + "')");
  if (fields.count("AnatomicalOrientation")) {  // informational, but a damaged one is a damaged header
    const std::string& o = fields["AnatomicalOrientation"];
    if (o.size() != nd || o.find_first_not_of("RLAPSI?") != std::string::npos)
      fail(path, "MetaImage: AnatomicalOrientation '" + shown(o) + "' is not " + std::to_string(nd) + " of the letters R, L, A, P, S, I");
  }
  const std::int64_t channels = integer(path, fields, {"ElementNumberOfChannels"}, 1);
  if (channels != 1) fail(path, "MetaImage: vector volumes (ElementNumberOfChannels " + std::to_string(channels) + ") are not supported");
  const std::string type = fields.count("ElementType") ? fields["ElementType"] : "";
  static const std::array<const char*, 12> kTypes = {"MET_CHAR", "MET_UCHAR", "MET_SHORT", "MET_USHORT", "MET_INT", "MET_UINT",
                                                     "MET_LONG", "MET_ULONG", "MET_LONG_LONG", "MET_ULONG_LONG", "MET_FLOAT", "MET_DOUBLE"};
  if (std::find(kTypes.begin(), kTypes.end(), type) == kTypes.end())
    fail(path, "MetaImage: unsupported ElementType '" + shown(type) + "' (scalar integer or floating-point types only)");

  Payload p;
  const std::string where = fields["ElementDataFile"];
  if (where == "LOCAL") {
    p.data_path = path;
    p.offset = bytes;
  } else {
    if (where.rfind("LIST", 0) == 0 || where.find(' ') != std::string::npos || where.find('%') != std::string::npos)
      fail(path, "MetaImage: multi-file data (ElementDataFile = " + shown(where) + ") is not supported");
    p.data_path = relative_to(path, where);
    // metaio stops reading at ElementDataFile: what follows in a detached header is not read.
    if (size_of(path, path) != bytes) {
      std::ifstream f(path, std::ios::binary);
      f.seekg(std::streamoff(bytes));
      std::string rest(std::size_t(std::min<std::uint64_t>(size_of(path, path) - bytes, 1 << 20)), '\0');
      f.read(rest.data(), std::streamsize(rest.size()));
      if (!trim(rest).empty()) fail(path, "MetaImage: text after ElementDataFile, the header's last field: '" + shown(trim(rest)) + "'");
    }
  }
  const std::string compressed = lower(fields.count("CompressedData") ? fields["CompressedData"] : "false");
  const std::string binary = lower(fields.count("BinaryData") ? fields["BinaryData"] : "true");
  if (compressed == "true") {
    p.encoding = Payload::Encoding::zlib;
    p.declared_compressed = integer(path, fields, {"CompressedDataSize"}, -1);
    if (fields.count("CompressedDataSize") && p.declared_compressed <= 0)
      fail(path, "MetaImage: CompressedDataSize must be positive (is " + shown(fields["CompressedDataSize"]) + ")");
  } else {
    p.encoding = binary == "false" ? Payload::Encoding::ascii : Payload::Encoding::raw;
    p.skip = integer(path, fields, {"HeaderSize"}, 0);
    if (p.skip < -1) fail(path, "MetaImage: HeaderSize must be -1 or more");
  }
  return p;
}

// NRRD's vectors, "(x,y,z)": teem reads each number with sscanf and ignores what follows it
// ("-11/25" would be -11), so every number is parsed whole here.
bool nrrd_vector(const std::string& t, std::vector<double>& v) {
  if (t.size() < 2 || t.front() != '(' || t.back() != ')') return false;
  v.clear();
  std::istringstream in(t.substr(1, t.size() - 2));
  std::string x;
  while (std::getline(in, x, ',')) {
    double d;
    if (!real_value(trim(x), d)) return false;
    v.push_back(d);
  }
  return !v.empty();
}

// The geometry fields, whole: origin, directions and spacings as numbers, directions of a voxel
// size's length (check_header checks them again after ITK's reading), and a voxel size stated
// (ITK would silently take a spacing of 1).
void check_nrrd_geometry(const std::string& path, const std::map<std::string, std::string>& fields) {
  auto field = [&](const char* k) { const auto it = fields.find(k); return it == fields.end() ? std::string() : it->second; };
  const bool has_space = fields.count("space") || fields.count("space dimension") || fields.count("space origin");
  std::vector<double> v;
  if (const std::string o = field("space origin"); !o.empty()) {
    if (!nrrd_vector(o, v) || std::any_of(v.begin(), v.end(), [](double x) { return std::abs(x) > 1e9; }))
      fail(path, "NRRD: space origin '" + shown(o) + "' is not a vector of numbers within 10^9 mm");
  }
  if (const std::string d = field("space directions"); !d.empty()) {
    for (std::size_t at = 0; at < d.size();) {  // vectors "(x,y,z)" (spaces inside allowed) or "none"
      if (std::isspace(static_cast<unsigned char>(d[at]))) { ++at; continue; }
      const std::size_t end = d[at] == '(' ? d.find(')', at) : d.find_first_of(" \t", at);
      const std::string w = d.substr(at, end == std::string::npos ? std::string::npos : end - at + (d[at] == '('));
      at = end == std::string::npos ? d.size() : end + 1;
      if (w == "none") continue;
      double n2 = 0;
      if (nrrd_vector(w, v))
        for (double x : v) n2 += x * x;
      if (!(n2 >= 1e-8 && n2 <= 1e8)) fail(path, "NRRD: space direction '" + shown(w) + "' is not a vector of a voxel size's length (0.0001 to 10000 mm)");
    }
  } else if (has_space) {
    fail(path, "NRRD: a space without space directions (a damaged header: the voxel spacing would be 1)");
  } else if (field("spacings").empty()) {  // teem would take 1 mm
    fail(path, "NRRD: neither space directions nor spacings (a volume states its voxel size)");
  }
  if (const std::string sp = field("spacings"); !sp.empty())
    for (const std::string& w : words(sp)) {
      double x;
      if (lower(w) != "nan" && !(real_value(w, x) && std::abs(x) >= 1e-4 && std::abs(x) <= 1e4))
        fail(path, "NRRD: spacing '" + shown(w) + "' is not a number of 0.0001 to 10000 mm");
    }
}

Payload scan_nrrd(const std::string& path) {
  std::uint64_t bytes = 0;
  bool ended = false;
  const auto lines = header_lines(path, bytes, ended, [](const std::string&) { return false; });
  if (lines.empty() || lines[0].rfind("NRRD000", 0) != 0) fail(path, "NRRD: not a NRRD file (no NRRD000x magic)");
  std::map<std::string, std::string> fields;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto& l = lines[i];
    if (l[0] == '#' || l.find(":=") != std::string::npos) continue;
    const auto colon = l.find(": ");
    if (colon != std::string::npos) fields[lower(trim(l.substr(0, colon)))] = trim(l.substr(colon + 2));
  }
  check_nrrd_geometry(path, fields);
  Payload p;
  const std::string file = fields.count("data file") ? fields["data file"] : fields.count("datafile") ? fields["datafile"] : "";
  if (file.empty()) {
    if (!ended) fail(path, "NRRD: header not ended by a blank line and no data file (truncated?)");
    p.data_path = path;
    p.offset = bytes;
  } else {
    if (file.rfind("LIST", 0) == 0 || file.find(' ') != std::string::npos)
      fail(path, "NRRD: multi-file data (data file: " + shown(file) + ") is not supported");
    p.data_path = relative_to(path, file);
  }
  const std::int64_t line_skip = integer(path, fields, {"line skip", "lineskip"}, 0);
  p.skip = integer(path, fields, {"byte skip", "byteskip"}, 0);
  if (line_skip < 0 || p.skip < -1) fail(path, "NRRD: negative line skip or byte skip");
  if (line_skip > 0) {  // whole lines of the data file before the payload
    std::ifstream f(p.data_path, std::ios::binary);
    f.seekg(std::streamoff(p.offset));
    std::string skipped;
    for (std::int64_t i = 0; i < line_skip; ++i)
      if (!std::getline(f, skipped)) fail(path, "NRRD: line skip goes past the end of the data");
    p.offset = std::uint64_t(f.tellg());
  }
  const std::string encoding = lower(fields.count("encoding") ? fields["encoding"] : "");
  if (encoding == "raw") p.encoding = Payload::Encoding::raw;
  else if (encoding == "gzip" || encoding == "gz") p.encoding = Payload::Encoding::gzip;
  else if (encoding == "ascii" || encoding == "text" || encoding == "txt") p.encoding = Payload::Encoding::ascii;
  else if (encoding == "hex") p.encoding = Payload::Encoding::hex;
  else fail(path, "NRRD: unsupported encoding '" + shown(encoding) + "' (raw, gzip, ascii or hex)");
  if (p.skip == -1 && p.encoding != Payload::Encoding::raw) fail(path, "NRRD: byte skip -1 needs raw encoding");
  return p;
}

// The first `n` bytes of a file, inflated when it is gzip.
std::string head(const std::string& path, std::size_t n, bool& gzipped, const char* what) {
  std::ifstream f(path, std::ios::binary);
  std::string in(64 * 1024, '\0');
  f.read(in.data(), std::streamsize(in.size()));
  in.resize(std::size_t(f.gcount()));
  gzipped = in.size() >= 2 && (unsigned char)in[0] == 0x1f && (unsigned char)in[1] == 0x8b;
  if (!gzipped) return in.substr(0, n);
  std::string out(n, '\0');
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) fail(path, "zlib failed");
  z.next_in = reinterpret_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(n);
  const int rc = inflate(&z, Z_SYNC_FLUSH);
  out.resize(n - z.avail_out);
  inflateEnd(&z);
  if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) fail(path, std::string(what) + ": gzip data corrupt at the start");
  return out;
}

Payload scan_nifti(const std::string& path) {
  Payload p;
  bool gz = false;
  const std::string h = head(path, 544, gz, "NIfTI");
  p.data_path = path;
  p.encoding = gz ? Payload::Encoding::gzip : Payload::Encoding::raw;
  if (h.size() < 348) fail(path, "NIfTI: header truncated (" + std::to_string(h.size()) + " of 348 bytes)");
  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, h.data(), 4);
  const bool swap = sizeof_hdr != 348 && sizeof_hdr != 540;
  auto get = [&](std::size_t at, auto x) {
    std::array<char, sizeof x> b;
    std::memcpy(b.data(), h.data() + at, sizeof x);
    if (swap) std::reverse(b.begin(), b.end());
    std::memcpy(&x, b.data(), sizeof x);
    return x;
  };
  sizeof_hdr = get(0, std::int32_t{});
  if (sizeof_hdr != 348 && sizeof_hdr != 540) fail(path, "NIfTI: sizeof_hdr is neither 348 (NIfTI-1) nor 540 (NIfTI-2)");
  if (sizeof_hdr == 540 && h.size() < 540) fail(path, "NIfTI: header truncated (" + std::to_string(h.size()) + " of 540 bytes)");
  double vox_offset;
  int bitpix = 0;
  std::int64_t dims = 0;
  std::array<double, 4> pixdim{};  // qfac, then the voxel sizes
  int qform_code = 0, sform_code = 0;
  std::array<double, 6> quatern{};  // quatern_b, c, d, qoffset_x, y, z
  std::array<double, 12> srow{};    // srow_x, srow_y, srow_z
  if (sizeof_hdr == 348) {
    if (std::memcmp(h.data() + 344, "n+1", 4) != 0) fail(path, "NIfTI: not a single-file NIfTI-1 (magic is not \"n+1\")");
    dims = get(40, std::int16_t{});
    bitpix = get(72, std::int16_t{});
    for (std::size_t i = 0; i < 4; ++i) pixdim[i] = get(76 + 4 * i, float{});
    vox_offset = get(108, float{});
    p.nifti_slope = get(112, float{});
    p.nifti_inter = get(116, float{});
    qform_code = get(252, std::int16_t{});
    sform_code = get(254, std::int16_t{});
    for (std::size_t i = 0; i < 6; ++i) quatern[i] = get(256 + 4 * i, float{});
    for (std::size_t i = 0; i < 12; ++i) srow[i] = get(280 + 4 * i, float{});
  } else {
    if (std::memcmp(h.data() + 4, "n+2", 3) != 0) fail(path, "NIfTI: not a single-file NIfTI-2 (magic is not \"n+2\")");
    bitpix = get(14, std::int16_t{});
    dims = get(16, std::int64_t{});
    for (std::size_t i = 0; i < 4; ++i) pixdim[i] = get(104 + 8 * i, double{});
    vox_offset = double(get(168, std::int64_t{}));
    p.nifti_slope = get(176, double{});
    p.nifti_inter = get(184, double{});
    qform_code = get(344, std::int32_t{});
    sform_code = get(348, std::int32_t{});
    for (std::size_t i = 0; i < 6; ++i) quatern[i] = get(352 + 8 * i, double{});
    for (std::size_t i = 0; i < 12; ++i) srow[i] = get(400 + 8 * i, double{});
  }
  if (!std::isfinite(vox_offset) || vox_offset < sizeof_hdr || vox_offset > 1e12 || vox_offset != std::floor(vox_offset))
    fail(path, "NIfTI: vox_offset " + std::to_string(vox_offset) + " is not a whole position after the header");
  if (bitpix <= 0 || bitpix % 8 != 0 || bitpix > 256) fail(path, "NIfTI: bitpix " + std::to_string(bitpix) + " is not a whole number of bytes per voxel");
  p.nifti_bytes_per_voxel = bitpix / 8;
  if (dims < 1 || dims > 7) fail(path, "NIfTI: dim[0] is " + std::to_string(dims) + " (must be 1 to 7)");
  // niftilib replaces a voxel size of 0 (or NaN) by 1 and a qfac other than -1 by 1: a damaged
  // field would silently become another geometry.
  if (pixdim[0] != 0 && pixdim[0] != 1 && pixdim[0] != -1) fail(path, "NIfTI: qfac (pixdim[0]) is " + std::to_string(pixdim[0]) + " (must be -1 or 1)");
  for (std::int64_t i = 1; i <= std::min<std::int64_t>(dims, 3); ++i)
    if (!(pixdim[std::size_t(i)] > 0) || !std::isfinite(pixdim[std::size_t(i)]))
      fail(path, "NIfTI: voxel size pixdim[" + std::to_string(i) + "] is " + std::to_string(pixdim[std::size_t(i)]) + " (must be positive and finite)");
  // The orientation ITK builds from the qform or sform: vnl's SVD aborts the process
  // (assert_finite) on a value that is not finite, or on a zero column once normalised.
  if (qform_code < 0 || qform_code > 5 || sform_code < 0 || sform_code > 5)
    fail(path, "NIfTI: qform_code " + std::to_string(qform_code) + " or sform_code " + std::to_string(sform_code) + " is not 0 to 5");
  if (qform_code > 0) {
    const double bcd2 = quatern[0] * quatern[0] + quatern[1] * quatern[1] + quatern[2] * quatern[2];
    if (!(bcd2 <= 1.0001)) fail(path, "NIfTI: the qform quaternion (quatern_b, c, d) is not a unit quaternion's");
    for (std::size_t i = 3; i < 6; ++i)
      if (!(std::abs(quatern[i]) <= 1e9)) fail(path, "NIfTI: qoffset is not finite or beyond 10^9 mm");
  }
  if (sform_code > 0) {
    if (!std::all_of(srow.begin(), srow.end(), [](double x) { return std::isfinite(x); })) fail(path, "NIfTI: the sform holds a value that is not finite");
    for (std::size_t r = 0; r < 3; ++r)
      if (!(std::abs(srow[4 * r + 3]) <= 1e9)) fail(path, "NIfTI: the sform offset is beyond 10^9 mm");
    // ITK takes the voxel sizes from pixdim and the directions from the sform's columns: their
    // lengths must be pixdim's (single-precision round-off aside), or the header is damaged.
    for (std::size_t c = 0; c < 3; ++c) {
      const double len = std::sqrt(srow[c] * srow[c] + srow[4 + c] * srow[4 + c] + srow[8 + c] * srow[8 + c]);
      if (!(len >= 1e-4 && len <= 1e4))
        fail(path, "NIfTI: sform column " + std::to_string(c) + " has length " + number(len) + " (a voxel size of 0.0001 to 10000 mm)");
      if (std::int64_t(c) < dims && !(std::abs(len - pixdim[c + 1]) <= 1e-4 * pixdim[c + 1]))
        fail(path, "NIfTI: sform column " + std::to_string(c) + " has length " + number(len) + ", pixdim[" +
                       std::to_string(c + 1) + "] is " + number(pixdim[c + 1]) + " (a damaged header)");
    }
  }
  // A qform and an sform that name the same space (equal codes) put the first voxel at the same
  // point (ITK's writer puts one map in both); apart, one of the two offsets is damaged. The
  // rotations are not compared: some writers leave the quaternion at zero, and ITK then reads
  // the sform (docs/bad-inputs.md).
  if (qform_code > 0 && qform_code == sform_code)
    for (std::size_t r = 0; r < 3; ++r)
      if (!(std::abs(quatern[3 + r] - srow[4 * r + 3]) <= 1e-4 * (1 + std::abs(srow[4 * r + 3]))))
        fail(path, std::string("NIfTI: the qform and the sform name the same space (code ") + std::to_string(qform_code) + ") but put the first voxel at another " +
                       "xyz"[r] + " (qoffset " + number(quatern[3 + r]) + ", srow " +
                       number(srow[4 * r + 3]) + "): a damaged header");
  p.skip = std::int64_t(vox_offset);
  // The standard: no scaling when scl_slope is 0. A zero slope with an intercept, or a scale
  // that is not finite, is a damaged header rather than a choice (docs/bad-inputs.md).
  if (!std::isfinite(p.nifti_slope) || !std::isfinite(p.nifti_inter))
    fail(path, "NIfTI: scl_slope or scl_inter is not finite");
  if (p.nifti_slope == 0 && p.nifti_inter != 0)
    fail(path, "NIfTI: scl_slope is 0 (no scaling) but scl_inter is " + std::to_string(p.nifti_inter) + " (damaged scale fields)");
  return p;
}

// Inflates [offset, offset + length) of `data_path` as zlib or gzip, streaming; returns the
// number of bytes it holds, or fails on a corrupt, truncated or over-long stream.
std::uint64_t inflated_size(const std::string& path, const std::string& data_path, std::uint64_t offset, std::uint64_t length,
                            std::uint64_t most, std::uint64_t& consumed) {
  std::ifstream f(data_path, std::ios::binary);
  f.seekg(std::streamoff(offset));
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) fail(path, "zlib failed");
  std::vector<unsigned char> in(1 << 16), out(1 << 16);
  std::uint64_t total = 0, left = length;
  consumed = 0;
  int rc = Z_OK;
  bool ended = false;
  while (true) {
    if (z.avail_in == 0) {
      if (left == 0) break;
      f.read(reinterpret_cast<char*>(in.data()), std::streamsize(std::min<std::uint64_t>(in.size(), left)));
      const auto got = std::uint64_t(f.gcount());
      if (got == 0) break;
      left -= got;
      z.next_in = in.data();
      z.avail_in = uInt(got);
    }
    if (ended) {  // after a gzip member: another member, or nothing
      if (z.avail_in < 2 || z.next_in[0] != 0x1f || z.next_in[1] != 0x8b) break;
      inflateReset(&z);
      ended = false;
    }
    z.next_out = out.data();
    z.avail_out = uInt(out.size());
    const uInt before = z.avail_in;
    rc = inflate(&z, Z_NO_FLUSH);
    consumed += before - z.avail_in;
    total += out.size() - z.avail_out;
    if (total > most) {
      inflateEnd(&z);
      fail(path, "the compressed data hold more than the " + std::to_string(most) + " bytes the header declares");
    }
    if (rc == Z_STREAM_END) ended = true;
    else if (rc != Z_OK && !(rc == Z_BUF_ERROR && z.avail_in == 0)) {
      inflateEnd(&z);
      fail(path, std::string("compressed data corrupt (zlib: ") + (z.msg ? z.msg : "error " + std::to_string(rc)) + ")");
    }
  }
  inflateEnd(&z);
  if (!ended) fail(path, "compressed data truncated (the stream ends before its end mark and checksum)");
  if (z.avail_in > 0 || left > 0) fail(path, "bytes after the end of the compressed data");
  return total;
}

// The values of ascii data from `offset` to the end (numbers separated by white space or
// commas), or the digits of hex data; a token that is not a finite number is a fault.
std::uint64_t text_values(const std::string& path, const std::string& data_path, std::uint64_t offset, bool hex) {
  std::ifstream f(data_path, std::ios::binary);
  f.seekg(std::streamoff(offset));
  std::uint64_t n = 0;
  std::string tok;
  const auto flush = [&] {
    double x;
    if (tok.empty()) return;
    if (!real_value(tok, x)) fail(path, "bad number '" + shown(tok) + "' in the ascii data");
    ++n;
    tok.clear();
  };
  for (char c; f.get(c);) {
    const auto u = static_cast<unsigned char>(c);
    if (hex) {
      if (std::isxdigit(u)) ++n;
      else if (!std::isspace(u)) fail(path, "a character that is not a hex digit in the hex data");
    } else if (std::isspace(u) || c == ',') {
      flush();
    } else {
      if (tok.size() > 64) fail(path, "bad number '" + shown(tok) + "...' in the ascii data");
      tok += c;
    }
  }
  flush();
  return n;
}

}  // namespace

Payload scan_payload(const std::string& path, Format format) {
  switch (format) {
    case Format::metaimage: return scan_metaimage(path);
    case Format::nrrd: return scan_nrrd(path);
    case Format::nifti: return scan_nifti(path);
    default: return {};
  }
}

void check_payload(const std::string& path, const Payload& p, std::uint64_t voxels, int bytes_per_voxel) {
  const std::uint64_t need = voxels * std::uint64_t(bytes_per_voxel);
  const std::uint64_t size = size_of(path, p.data_path);
  if (p.offset > size) fail(path, "data truncated (the header runs to the end of the file)");
  const std::uint64_t available = size - p.offset;
  const std::uint64_t skip = p.skip > 0 ? std::uint64_t(p.skip) : 0;
  const std::string sizes = std::to_string(voxels) + " voxels of " + std::to_string(bytes_per_voxel) + " bytes";
  switch (p.encoding) {
    case Payload::Encoding::raw:
      if (available < skip + need)
        fail(path, "data truncated (" + std::to_string(available) + " bytes for " + sizes + (skip ? " after a skip of " + std::to_string(skip) : "") + ")");
      if (p.skip >= 0 && available > skip + need)
        fail(path, "more data than the header declares (" + std::to_string(available) + " bytes for " + sizes + ")");
      return;
    case Payload::Encoding::ascii: {  // exactly one number a voxel
      if (voxels > available / 2 + 1) fail(path, "ascii data too short for " + sizes);
      const std::uint64_t n = text_values(path, p.data_path, p.offset, false);
      if (n != voxels) fail(path, "ascii data hold " + std::to_string(n) + " values, the header declares " + std::to_string(voxels));
      return;
    }
    case Payload::Encoding::hex: {
      if (available < 2 * need) fail(path, "hex data too short for " + sizes);
      const std::uint64_t n = text_values(path, p.data_path, p.offset, true);
      if (n != 2 * need) fail(path, "hex data hold " + std::to_string(n) + " digits, the header declares " + std::to_string(2 * need));
      return;
    }
    case Payload::Encoding::zlib:
    case Payload::Encoding::gzip: {
      std::uint64_t compressed = available;
      if (p.declared_compressed >= 0) {
        if (std::uint64_t(p.declared_compressed) != available)
          fail(path, "CompressedDataSize " + std::to_string(p.declared_compressed) + " is not the " + std::to_string(available) + " bytes of data after the header");
        compressed = std::uint64_t(p.declared_compressed);
      }
      if (skip + need > kMaxInflateRatio * compressed + 1024)
        fail(path, "the header declares " + sizes + ", more than " + std::to_string(compressed) + " compressed bytes can hold");
      std::uint64_t consumed = 0;
      const std::uint64_t total = inflated_size(path, p.data_path, p.offset, compressed, skip + need, consumed);
      if (total != skip + need)
        fail(path, "compressed data truncated (" + std::to_string(total) + " bytes inflated, " + std::to_string(skip + need) + " expected)");
      if (p.declared_compressed >= 0 && consumed != compressed)
        fail(path, "CompressedDataSize " + std::to_string(compressed) + " does not match the compressed stream (" + std::to_string(consumed) + " bytes)");
      return;
    }
  }
}

// INRIMAGE: CGAL's ImageIO reads the fields it knows up to the first empty or '#' line, skips
// anything else up to "##}", then allocates XDIM x YDIM x ZDIM x VDIM words (unsigned: a "-1"
// wraps) and reads them, ignoring data beyond. So the header is checked here first, whole, and
// the payload's length against the sizes (inflated whole when gzip), before ImageIO sees it.
void check_inr(const std::string& path) {
  const char* what = "INRIMAGE: ";
  bool gz = false;
  const std::string h = head(path, 16 * 1024, gz, "INRIMAGE");
  const std::string magic = "#INRIMAGE-4#{\n";
  if (h.compare(0, magic.size(), magic) != 0) fail(path, std::string(what) + "not an INRIMAGE-4 file (no #INRIMAGE-4#{ magic line)");
  const std::size_t close = h.find("\n##}\n");
  if (close == std::string::npos) fail(path, std::string(what) + "header not closed by ##} in its first 16 KiB (truncated?)");
  const std::uint64_t header = close + 5;
  if (header % 256 != 0) fail(path, std::string(what) + "header of " + std::to_string(header) + " bytes (a multiple of 256 expected)");
  std::map<std::string, std::string> fields;
  std::istringstream in(h.substr(magic.size(), close + 1 - magic.size()));
  std::string line;
  int part = 0;  // 0 fields, 1 comments, 2 padding
  while (std::getline(in, line)) {
    if (line.size() > 255) fail(path, std::string(what) + "header line longer than 255 characters");
    if (line.empty()) {
      part = 2;
      continue;
    }
    if (line[0] == '#') {
      if (part == 2) fail(path, std::string(what) + "a comment after the header's padding");
      part = 1;
      continue;
    }
    if (part != 0) fail(path, std::string(what) + "a field after the header's comments or padding ('" + shown(line) + "'): ImageIO would ignore it");
    const auto eq = line.find('=');
    if (eq == std::string::npos) fail(path, std::string(what) + "header line without '=': '" + shown(line) + "'");
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    static const std::set<std::string> kKeys = {"XDIM", "YDIM", "ZDIM", "VDIM", "TYPE", "PIXSIZE", "SCALE", "CPU", "VX", "VY", "VZ",
                                                "XO", "YO", "ZO", "TX", "TY", "TZ", "RX", "RY", "RZ"};
    if (!kKeys.count(key)) fail(path, std::string(what) + "unknown header field '" + shown(key) + "'");
    if (fields.count(key)) fail(path, std::string(what) + "header field " + key + " given twice");
    fields[key] = value;
  }
  for (const char* k : {"XDIM", "YDIM", "ZDIM", "TYPE", "PIXSIZE", "CPU"})
    if (!fields.count(k)) fail(path, std::string(what) + "no " + k + " in the header");
  for (const char* k : {"VX", "VY", "VZ"})  // ImageIO would take 1 mm
    if (!fields.count(k)) fail(path, std::string(what) + "no " + k + " in the header (a volume states its voxel size)");
  std::uint64_t voxels = 1;
  for (const char* k : {"XDIM", "YDIM", "ZDIM", "VDIM"}) {
    if (!fields.count(k)) continue;
    long long d;
    if (!whole_value(fields[k], d) || d < 1 || std::uint64_t(d) > kMaxVoxels)
      fail(path, std::string(what) + k + " is '" + shown(fields[k]) + "' (must be 1 to 2^31)");
    voxels *= std::uint64_t(d);
    if (voxels > kMaxVoxels) fail(path, std::string(what) + "more than 2^31 voxels declared");
  }
  for (const char* k : {"VX", "VY", "VZ", "XO", "YO", "ZO", "TX", "TY", "TZ", "RX", "RY", "RZ"}) {
    double x = 0;
    if (fields.count(k) && !real_value(fields[k], x)) fail(path, std::string(what) + k + " is not a finite number: '" + shown(fields[k]) + "'");
    if (fields.count(k) && k[0] == 'V' && !(x > 0)) fail(path, std::string(what) + k + " (a voxel size) must be positive, is " + shown(fields[k]));
  }
  const std::string type = fields["TYPE"], pixsize = fields["PIXSIZE"], cpu = fields["CPU"];
  int bits = 0;
  if (pixsize == "8 bits") bits = 8;
  else if (pixsize == "16 bits") bits = 16;
  else if (pixsize == "32 bits") bits = 32;
  else if (pixsize == "64 bits") bits = 64;
  const bool fixed = type == "signed fixed" || type == "unsigned fixed";
  if (!(type == "float" && (bits == 32 || bits == 64)) && !(fixed && bits >= 8 && bits <= 32))
    fail(path, std::string(what) + "unsupported TYPE '" + shown(type) + "' with PIXSIZE '" + shown(pixsize) + "'");
  if (cpu != "decm" && cpu != "alpha" && cpu != "pc" && cpu != "sun" && cpu != "sgi") fail(path, std::string(what) + "unknown CPU '" + shown(cpu) + "'");
  const std::uint64_t need = header + voxels * std::uint64_t(bits / 8);
  const std::uint64_t size = size_of(path, path);
  const std::string sizes = std::to_string(voxels) + " voxels of " + std::to_string(bits / 8) + " bytes";
  if (!gz) {
    if (size < need) fail(path, "data truncated (" + std::to_string(size - header) + " bytes for " + sizes + ")");
    if (size > need) fail(path, "more data than the header declares (" + std::to_string(size - header) + " bytes for " + sizes + ")");
    return;
  }
  if (need > kMaxInflateRatio * size + 1024)
    fail(path, "the header declares " + sizes + ", more than " + std::to_string(size) + " compressed bytes can hold");
  std::uint64_t consumed = 0;
  const std::uint64_t total = inflated_size(path, path, 0, size, need, consumed);
  if (total != need) fail(path, "compressed data truncated (" + std::to_string(total) + " bytes inflated, " + std::to_string(need) + " expected)");
}

namespace {

// The data elements of a DICOM Part 10 file, walked without reading their values (dicom_file).
class DicomWalk {
 public:
  DicomWalk(const std::string& dir, const std::string& file) : dir_(dir), file_(file), in_(file, std::ios::binary) {
    std::error_code ec;
    size_ = fs::file_size(file, ec);
    if (ec || !in_) bad("cannot be read");
  }

  void run() {
    char magic[4] = {};
    if (size_ < 132 || !in_.seekg(128) || !in_.read(magic, 4) || std::memcmp(magic, "DICM", 4) != 0)
      bad("is not a DICOM file (no DICM marker after the 128-byte preamble; a DICOM folder holds DICOM files only)");
    elements(132, size_, false, 0, false);
  }

 private:
  [[noreturn]] void bad(const std::string& what) const { fail(dir_, "DICOM: '" + fs::path(file_).filename().string() + "' " + what); }

  std::uint32_t word(std::uint64_t at, int bytes, bool big) {
    unsigned char b[4] = {};
    in_.clear();
    if (at + std::uint64_t(bytes) > size_ || !in_.seekg(std::streamoff(at)) || !in_.read(reinterpret_cast<char*>(b), bytes)) bad("is truncated inside an element header");
    std::uint32_t x = 0;
    for (int i = 0; i < bytes; ++i) x |= std::uint32_t(b[big ? bytes - 1 - i : i]) << (8 * i);
    return x;
  }

  static std::string tag_name(std::uint32_t g, std::uint32_t e) {
    char t[16];
    std::snprintf(t, sizeof t, "(%04X,%04X)", g, e);
    return t;
  }

  // Elements from `at` to `end`; `until_delimiter`: an undefined length, closed by an item or
  // sequence delimiter (whose position + 8 is returned). `fragments`: encapsulated pixel data,
  // items whose contents are not elements.
  std::uint64_t elements(std::uint64_t at, std::uint64_t end, bool until_delimiter, int depth, bool fragments) {
    if (depth > 32) bad("nests sequences more than 32 deep");
    constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;
    while (at < end) {
      if (end - at < 8) bad("is truncated inside an element header");
      const bool meta_now = at < meta_end_ || (depth == 0 && word(at, 2, false) == 0x0002);
      const bool big = big_ && !meta_now;
      const std::uint32_t g = word(at, 2, big), e = word(at + 2, 2, big);
      if (depth == 0 && g != 0x0002 && !syntax_set_) set_syntax();
      if (g == 0xFFFE) {  // item, item delimiter, sequence delimiter: no VR, a 4-byte length
        const std::uint32_t len = word(at + 4, 4, big);
        if (e == 0xE00D || e == 0xE0DD) {
          if (len != 0) bad("has a delimiter with a non-zero length");
          if (!until_delimiter) bad("has a delimiter outside an undefined-length sequence or item");
          return at + 8;
        }
        if (e != 0xE000) bad("has an unknown item tag " + tag_name(g, e));
        if (len == kUndefined) {
          if (fragments) bad("has a pixel data fragment of undefined length");
          at = elements(at + 8, end, true, depth + 1, false);
        } else {
          if (at + 8 + len > end) bad("has an item of " + std::to_string(len) + " bytes that runs past what holds it");
          if (!fragments) elements(at + 8, at + 8 + len, false, depth + 1, false);
          at += 8 + std::uint64_t(len);
        }
        continue;
      }
      const bool explicit_vr = meta_now || !implicit_;
      std::uint64_t header = 8;
      std::uint32_t len = 0;
      std::string vr;
      if (explicit_vr) {
        const std::uint32_t v = word(at + 4, 2, false);
        vr = {char(v & 0xFF), char(v >> 8)};
        if (!std::isupper(static_cast<unsigned char>(vr[0])) || !std::isupper(static_cast<unsigned char>(vr[1])))
          bad("has an element " + tag_name(g, e) + " without a value representation (damaged)");
        static const std::set<std::string> kLong = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
        if (kLong.count(vr)) {
          len = word(at + 8, 4, big);
          header = 12;
        } else {
          len = word(at + 6, 2, big);
        }
      } else {
        len = word(at + 4, 4, big);
      }
      if (len == kUndefined) {
        if (explicit_vr && vr != "SQ" && vr != "OB" && vr != "OW" && vr != "UN")
          bad("gives " + tag_name(g, e) + " (" + vr + ") an undefined length");
        const bool pixels = g == 0x7FE0 && e == 0x0010 && vr != "SQ";
        at = elements(at + header, end, true, depth + 1, pixels);
        continue;
      }
      if (at + header + len > end)
        bad("has an element " + tag_name(g, e) + " of " + std::to_string(len) + " bytes that runs past the end of the file or of what holds it (damaged)");
      if (vr == "SQ") elements(at + header, at + header + len, false, depth + 1, false);
      if (g == 0x0002 && e == 0x0000 && depth == 0 && len == 4) meta_end_ = at + header + len + word(at + header, 4, false);
      if (g == 0x0002 && e == 0x0010 && depth == 0) {
        std::string uid(len, '\0');
        in_.clear();
        in_.seekg(std::streamoff(at + header));
        in_.read(uid.data(), std::streamsize(len));
        while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
        syntax_ = uid;
      }
      at += header + std::uint64_t(len);
    }
    if (until_delimiter) bad("ends inside a sequence or item of undefined length (truncated)");
    return at;
  }

  void set_syntax() {
    syntax_set_ = true;
    if (syntax_.empty()) bad("has no transfer syntax (0002,0010)");
    if (syntax_ == "1.2.840.10008.1.2.1.99") bad("is deflated (transfer syntax 1.2.840.10008.1.2.1.99): not supported");
    implicit_ = syntax_ == "1.2.840.10008.1.2";
    big_ = syntax_ == "1.2.840.10008.1.2.2";
  }

  std::string dir_, file_;
  std::ifstream in_;
  std::uint64_t size_ = 0, meta_end_ = 0;
  std::string syntax_;
  bool syntax_set_ = false, implicit_ = false, big_ = false;
};

}  // namespace

void check_dicom_file(const std::string& dir, const std::string& file) { DicomWalk(dir, file).run(); }

bool is_dicom_part10(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {};
  return in.seekg(128) && in.read(magic, 4) && std::memcmp(magic, "DICM", 4) == 0;
}

}  // namespace usvs::io::detail
