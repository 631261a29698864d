// Bounds on a volume's payload before a reader allocates it (docs/bad-inputs.md): the minimal
// scan of a header for where its voxels are and how they are encoded, and the check that the
// payload holds what the sizes (read by ITK) promise. Only the fields needed for that are looked
// at here; sizes, types and geometry come from ITK (volume_itk.cpp).
#include <zlib.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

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

std::uint64_t size_of(const std::string& path, const std::string& data_path) {
  std::error_code ec;
  if (!fs::is_regular_file(data_path, ec)) fail(path, "data file '" + data_path + "' not found");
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
    if (errno != 0 || end == it->second.c_str() || trim(end) != "") fail(path, std::string(k) + " is not a whole number: '" + it->second + "'");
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
  std::map<std::string, std::string> fields;
  for (const auto& l : lines)
    if (l.find('=') != std::string::npos) fields[key_of(l)] = trim(l.substr(l.find('=') + 1));
  if (!fields.count("ElementDataFile")) fail(path, "MetaImage: no ElementDataFile in the header (not a MetaImage file, or truncated)");
  // metaio keeps DimSize and friends in arrays of 10; ITK's ImageIO takes at most 4.
  const std::int64_t ndims = integer(path, fields, {"NDims"}, -1);
  if (ndims < 2 || ndims > 4) fail(path, "MetaImage: NDims must be 2, 3 or 4 (is " + (fields.count("NDims") ? fields["NDims"] : "absent") + ")");
  const std::int64_t channels = integer(path, fields, {"ElementNumberOfChannels"}, 1);
  if (channels != 1) fail(path, "MetaImage: vector volumes (ElementNumberOfChannels " + std::to_string(channels) + ") are not supported");
  const std::string type = fields.count("ElementType") ? fields["ElementType"] : "";
  static const std::array<const char*, 12> kTypes = {"MET_CHAR", "MET_UCHAR", "MET_SHORT", "MET_USHORT", "MET_INT", "MET_UINT",
                                                     "MET_LONG", "MET_ULONG", "MET_LONG_LONG", "MET_ULONG_LONG", "MET_FLOAT", "MET_DOUBLE"};
  if (std::find(kTypes.begin(), kTypes.end(), type) == kTypes.end())
    fail(path, "MetaImage: unsupported ElementType '" + type + "' (scalar integer or floating-point types only)");

  Payload p;
  const std::string where = fields["ElementDataFile"];
  if (where == "LOCAL") {
    p.data_path = path;
    p.offset = bytes;
  } else {
    if (where.rfind("LIST", 0) == 0 || where.find(' ') != std::string::npos || where.find('%') != std::string::npos)
      fail(path, "MetaImage: multi-file data (ElementDataFile = " + where + ") is not supported");
    p.data_path = relative_to(path, where);
  }
  const std::string compressed = lower(fields.count("CompressedData") ? fields["CompressedData"] : "false");
  const std::string binary = lower(fields.count("BinaryData") ? fields["BinaryData"] : "true");
  if (compressed == "true") {
    p.encoding = Payload::Encoding::zlib;
    p.declared_compressed = integer(path, fields, {"CompressedDataSize"}, -1);
    if (fields.count("CompressedDataSize") && p.declared_compressed <= 0)
      fail(path, "MetaImage: CompressedDataSize must be positive (is " + fields["CompressedDataSize"] + ")");
  } else {
    p.encoding = binary == "false" ? Payload::Encoding::ascii : Payload::Encoding::raw;
    p.skip = integer(path, fields, {"HeaderSize"}, 0);
    if (p.skip < -1) fail(path, "MetaImage: HeaderSize must be -1 or more");
  }
  return p;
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
  Payload p;
  const std::string file = fields.count("data file") ? fields["data file"] : fields.count("datafile") ? fields["datafile"] : "";
  if (file.empty()) {
    if (!ended) fail(path, "NRRD: header not ended by a blank line and no data file (truncated?)");
    p.data_path = path;
    p.offset = bytes;
  } else {
    if (file.rfind("LIST", 0) == 0 || file.find(' ') != std::string::npos)
      fail(path, "NRRD: multi-file data (data file: " + file + ") is not supported");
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
  else fail(path, "NRRD: unsupported encoding '" + encoding + "' (raw, gzip, ascii or hex)");
  if (p.skip == -1 && p.encoding != Payload::Encoding::raw) fail(path, "NRRD: byte skip -1 needs raw encoding");
  return p;
}

// The first `n` bytes of a file, inflated when it is gzip.
std::string head(const std::string& path, std::size_t n, bool& gzipped) {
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
  if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) fail(path, "NIfTI: gzip data corrupt at the start");
  return out;
}

Payload scan_nifti(const std::string& path) {
  Payload p;
  bool gz = false;
  const std::string h = head(path, 544, gz);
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
  if (sizeof_hdr == 348) {
    if (std::memcmp(h.data() + 344, "n+1", 4) != 0) fail(path, "NIfTI: not a single-file NIfTI-1 (magic is not \"n+1\")");
    p.nifti_bytes_per_voxel = get(72, std::int16_t{}) / 8;
    vox_offset = get(108, float{});
    p.nifti_slope = get(112, float{});
    p.nifti_inter = get(116, float{});
  } else {
    if (std::memcmp(h.data() + 4, "n+2", 3) != 0) fail(path, "NIfTI: not a single-file NIfTI-2 (magic is not \"n+2\")");
    p.nifti_bytes_per_voxel = get(14, std::int16_t{}) / 8;
    vox_offset = double(get(168, std::int64_t{}));
    p.nifti_slope = get(176, double{});
    p.nifti_inter = get(184, double{});
  }
  if (!std::isfinite(vox_offset) || vox_offset < sizeof_hdr || vox_offset > 1e12)
    fail(path, "NIfTI: vox_offset " + std::to_string(vox_offset) + " is not a position after the header");
  if (p.nifti_bytes_per_voxel <= 0 || p.nifti_bytes_per_voxel > 32) fail(path, "NIfTI: bitpix is not a whole number of bytes per voxel");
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
    case Payload::Encoding::ascii:  // a number and a separator a voxel, at least
      if (voxels > available / 2 + 1) fail(path, "ascii data too short for " + sizes);
      return;
    case Payload::Encoding::hex:
      if (available < 2 * need) fail(path, "hex data too short for " + sizes);
      return;
    case Payload::Encoding::zlib:
    case Payload::Encoding::gzip: {
      std::uint64_t compressed = available;
      if (p.declared_compressed >= 0) {
        if (std::uint64_t(p.declared_compressed) > available)
          fail(path, "CompressedDataSize " + std::to_string(p.declared_compressed) + " is more than the " + std::to_string(available) + " bytes after the header");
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

}  // namespace usvs::io::detail
