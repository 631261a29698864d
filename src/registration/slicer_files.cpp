// Files for 3D Slicer and ITK (slicer_files.hpp): plain text in the formats their readers take.
#include "usvs/registration/slicer_files.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "usvs/core/errors.hpp"
#include "usvs/features/probe.hpp"

namespace usvs::registration {

namespace {
// Writes through a temporary name, then renames: the file appears whole or not at all.
template <class F>
void write_atomically(const std::string& path, F&& body) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw core::InputError("cannot write '" + path + "'");
    out.precision(17);
    body(out);
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw core::InputError("cannot write '" + path + "'");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw core::InputError("cannot write '" + path + "'");
  }
}
}  // namespace

void write_itk_transform(const std::string& path, const core::Pose& T) {
  write_atomically(path, [&](std::ostream& o) {
    o << "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\nParameters:";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) o << ' ' << T.linear()(r, c);
    for (int r = 0; r < 3; ++r) o << ' ' << T.translation()(r);
    o << "\nFixedParameters: 0 0 0\n";
  });
}

void write_vtk_mesh(const std::string& path, const core::TriMesh& m) {
  write_atomically(path, [&](std::ostream& o) {
    o << "# vtk DataFile Version 3.0\nusvs mesh SPACE=LPS\nASCII\nDATASET POLYDATA\n";
    o << "POINTS " << m.vertices.size() << " double\n";
    for (const auto& v : m.vertices) o << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    o << "POLYGONS " << m.faces.size() << ' ' << 4 * m.faces.size() << '\n';
    for (const auto& f : m.faces) o << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  });
}

void write_vtk_sections(const std::string& path, const std::vector<core::Section>& sections, const core::Pose& O_T_probe) {
  std::size_t points = 0, lines = 0, size = 0;
  for (const auto& s : sections)
    for (const auto& l : s.loops) {
      points += l.points.size();
      ++lines;
      size += l.points.size() + 2;  // count, indices, the first index again (closed)
    }
  write_atomically(path, [&](std::ostream& o) {
    o << "# vtk DataFile Version 3.0\nusvs sections SPACE=LPS\nASCII\nDATASET POLYDATA\n";
    o << "POINTS " << points << " double\n";
    for (std::size_t i = 0; i < sections.size(); ++i) {
      const core::Pose O_T_i = O_T_probe * features::probe_T_plane(int(i));
      for (const auto& l : sections[i].loops)
        for (const auto& p : l.points) {
          const Eigen::Vector3d x = O_T_i * Eigen::Vector3d(p.x(), p.y(), 0);
          o << x.x() << ' ' << x.y() << ' ' << x.z() << '\n';
        }
    }
    o << "LINES " << lines << ' ' << size << '\n';
    std::size_t first = 0;
    for (const auto& s : sections)
      for (const auto& l : s.loops) {
        o << l.points.size() + 1;
        for (std::size_t k = 0; k < l.points.size(); ++k) o << ' ' << first + k;
        o << ' ' << first << '\n';
        first += l.points.size();
      }
    o << "CELL_DATA " << lines << "\nSCALARS plane int 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < sections.size(); ++i)
      for (std::size_t k = 0; k < sections[i].loops.size(); ++k) o << i << '\n';
  });
}

}  // namespace usvs::registration
