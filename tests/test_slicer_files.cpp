// Files for 3D Slicer: the transform read back with ITK's own reader, the models with VTK's.
#include <gtest/gtest.h>
#include <itkAffineTransform.h>
#include <itkTransformFactoryBase.h>
#include <itkTransformFileReader.h>
#include <itkTxtTransformIOFactory.h>
#include <vtkCellData.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "usvs/core/shapes.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/registration/slicer_files.hpp"
#include "usvs/slicing/plane_slicer.hpp"

using namespace usvs;

namespace {
itk::AffineTransform<double, 3>::Pointer read_affine(const std::string& path) {
  itk::TxtTransformIOFactory::RegisterOneFactory();
  itk::TransformFactoryBase::RegisterDefaultTransforms();
  auto reader = itk::TransformFileReaderTemplate<double>::New();
  reader->SetFileName(path);
  reader->Update();
  if (reader->GetTransformList()->size() != 1) return nullptr;
  return dynamic_cast<itk::AffineTransform<double, 3>*>(reader->GetTransformList()->front().GetPointer());
}

core::Pose pose(double tx, double ty, double tz, double rx, double ry, double rz) {
  return core::pose_from_vector((core::Vector6d() << tx, ty, tz, rx, ry, rz).finished());
}
}  // namespace

// ITK's TransformFileReader reads the file back as the same affine map: every point maps as
// the pose maps it.
TEST(SlicerFiles, TransformReadsBackInItk) {
  const core::Pose T = pose(12.5, -3.25, 7, 30, -45, 100);
  const std::string path = testing::TempDir() + "/usvs_T.tfm";
  registration::write_itk_transform(path, T);
  const auto affine = read_affine(path);
  ASSERT_NE(affine, nullptr);
  for (const Eigen::Vector3d x : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, -20, 5), Eigen::Vector3d(-3, 4, 100)}) {
    itk::Point<double, 3> p;
    for (int i = 0; i < 3; ++i) p[i] = x(i);
    const auto q = affine->TransformPoint(p);
    const Eigen::Vector3d y = T * x;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(q[i], y(i), 1e-12);
  }
  std::remove(path.c_str());
}

// VTK's legacy reader reads the mesh and the sections back: the counts, the coordinates, the
// sections' points on their planes (in the frame of the given pose), the plane scalar.
TEST(SlicerFiles, ModelsReadBackInVtk) {
  const core::TriMesh mesh = core::blob(12, 0.3, 8);
  const std::string m = testing::TempDir() + "/usvs_mesh.vtk", s = testing::TempDir() + "/usvs_sections.vtk";
  registration::write_vtk_mesh(m, mesh);
  vtkNew<vtkPolyDataReader> r;
  r->SetFileName(m.c_str());
  r->Update();
  vtkPolyData* pd = r->GetOutput();
  ASSERT_EQ(pd->GetNumberOfPoints(), vtkIdType(mesh.vertices.size()));
  ASSERT_EQ(pd->GetNumberOfPolys(), vtkIdType(mesh.faces.size()));
  double p[3];
  pd->GetPoint(5, p);
  EXPECT_DOUBLE_EQ(p[0], mesh.vertices[5].x());
  EXPECT_DOUBLE_EQ(p[2], mesh.vertices[5].z());

  slicing::PlaneSlicer slicer(mesh);
  const core::Pose P = pose(1, -1, 0.5, 20, 10, -30);
  std::vector<core::Section> secs(3);
  std::size_t n = 0;
  for (int i = 0; i < 3; ++i) {
    slicer.slice(P * features::probe_T_plane(i), secs[i]);
    for (const auto& l : secs[i].loops) n += l.points.size();
  }
  registration::write_vtk_sections(s, secs, P);
  vtkNew<vtkPolyDataReader> q;
  q->SetFileName(s.c_str());
  q->Update();
  vtkPolyData* sd = q->GetOutput();
  ASSERT_EQ(sd->GetNumberOfPoints(), vtkIdType(n));
  ASSERT_EQ(sd->GetNumberOfLines(), vtkIdType(secs[0].loops.size() + secs[1].loops.size() + secs[2].loops.size()));
  ASSERT_NE(sd->GetCellData()->GetScalars("plane"), nullptr);
  // Every point of plane 1 (the first of its loops after plane 0's) lies on the plane x = 0 of the probe.
  std::size_t first1 = 0;
  for (const auto& l : secs[0].loops) first1 += l.points.size();
  sd->GetPoint(vtkIdType(first1), p);
  const Eigen::Vector3d in_probe = P.inverse() * Eigen::Vector3d(p[0], p[1], p[2]);
  EXPECT_NEAR(in_probe.x(), 0, 1e-9);
  std::remove(m.c_str());
  std::remove(s.c_str());
}

#ifdef USVS_BINARY
// `usvs register CASE --out DIR --json`: DIR/T_reg.tfm, read by ITK, maps probe points to
// preoperative points exactly as the printed T_reg does; the models are there.
TEST(SlicerFiles, RegisterWritesTRegAsPrinted) {
  const std::string dir = testing::TempDir() + "/usvs_register_out", json = dir + ".json";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(USVS_BINARY) + " register '" + USVS_SOURCE_DIR + "/examples/ideal/egg_pose1.json' --out '" +
                          dir + "' --json > '" + json + "' 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  ASSERT_LE(WEXITSTATUS(rc), 1);
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  core::Vector6d v;
  for (int i = 0; i < 6; ++i) v(i) = j["T_reg"][i].get<double>();
  const core::Pose T = core::pose_from_vector(v);
  const auto affine = read_affine(dir + "/T_reg.tfm");
  ASSERT_NE(affine, nullptr);
  for (const Eigen::Vector3d x : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, -20, 5)}) {
    itk::Point<double, 3> p;
    for (int i = 0; i < 3; ++i) p[i] = x(i);
    const auto q = affine->TransformPoint(p);
    const Eigen::Vector3d y = T * x;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(q[i], y(i), 1e-9);
  }
  for (const char* f : {"preop_mesh.vtk", "intraop_contours.vtk", "virtual_sections.vtk"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir + "/" + f)) << f;
  std::filesystem::remove_all(dir);
  std::remove(json.c_str());
}

// The same for every kind of case and method: the file read by ITK's TransformFileReader holds
// the printed 4x4 `preop_T_probe_matrix` entry for entry (rotation row by row, then the
// translation), fixed parameters zero, and maps points as the printed 6-vector T_reg does.
TEST(SlicerFiles, RegisterTfmIsTRegForEveryMethod) {
  const std::pair<const char*, const char*> runs[] = {
      {"examples/us-us/pose1.json", "vvs"}, {"examples/us-ct/pose2.json", "vvs-paper"}, {"examples/us-us/pose2.json", "icp"},
      {"examples/ideal/spheres_no_truth.json", "vvs"}};
  for (const auto& [file, method] : runs) {
    SCOPED_TRACE(std::string(file) + " " + method);
    const std::string dir = testing::TempDir() + "/usvs_register_tfm", json = dir + ".json";
    std::filesystem::remove_all(dir);
    const std::string cmd = std::string(USVS_BINARY) + " register '" + USVS_SOURCE_DIR + "/" + file + "' --method " + method +
                            " --out '" + dir + "' --json > '" + json + "' 2>/dev/null";
    const int rc = std::system(cmd.c_str());
    ASSERT_LE(WEXITSTATUS(rc), 1) << cmd;
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    const auto affine = read_affine(dir + "/T_reg.tfm");
    ASSERT_NE(affine, nullptr);
    const auto params = affine->GetParameters();
    ASSERT_EQ(params.size(), 12u);
    const auto& M = j["preop_T_probe_matrix"];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(params[unsigned(3 * r + c)], M[r][c].get<double>()) << r << "," << c;
      EXPECT_EQ(params[unsigned(9 + r)], M[r][3].get<double>()) << "translation " << r;
    }
    for (unsigned i = 0; i < affine->GetFixedParameters().size(); ++i) EXPECT_EQ(affine->GetFixedParameters()[i], 0.0);
    core::Vector6d v;
    for (int i = 0; i < 6; ++i) v(i) = j["T_reg"][i].get<double>();
    const core::Pose T = core::pose_from_vector(v);
    for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(30, -20, 5), Eigen::Vector3d(-3, 40, 10)}) {
      const auto q = affine->TransformPoint(itk::Point<double, 3>(x.data()));
      const Eigen::Vector3d y = T * x;
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(q[i], y(i), 1e-9);
    }
    std::filesystem::remove_all(dir);
    std::remove(json.c_str());
  }
}
#endif
