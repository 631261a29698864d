#pragma once
/// Results as files that 3D Slicer and ITK open (docs/conventions.md, "Files for 3D Slicer"):
/// the registration as an ITK transform file, and surfaces and contours as VTK legacy polydata,
/// all in the preoperative physical frame (LPS, mm).
#include <string>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"

namespace usvs::registration {

/// Writes the ITK transform that maps points of the fixed space to the moving space (ITK's convention, "#Insight Transform File V1.0",
/// AffineTransform_double_3_3: a row-major 3x3 matrix then the translation; FixedParameters
/// the centre 0 0 0). For a registration: `moving_T_fixed` = T_reg = preop_T_probe, with the
/// probe frame as fixed space and the preoperative frame as moving space (ITK's resampling
/// direction: the preoperative volume resampled on a grid in the probe's frame, which is what
/// the virtual probe sees). Coordinates as they are (the preoperative frame is
/// LPS for volumes: volume_io.hpp). The file appears whole or not at all. Throws InputError
/// when it cannot be written.
void write_itk_transform(const std::string& path, const core::Pose& moving_T_fixed);

/// A triangle mesh as VTK legacy polydata (ASCII, POLYGONS), its title line ending in
/// "SPACE=LPS" (how 3D Slicer learns the coordinate system of a model).
void write_vtk_mesh(const std::string& path, const core::TriMesh& mesh);

/// Sections (one per probe plane, planes' frames) as closed VTK polylines in the frame of
/// `O_T_probe` (the plane frames mapped by O_T_probe * probe_T_plane(i)), with a cell scalar
/// "plane" (0, 1, 2). For a registration: O_T_probe = T_reg puts them in the preoperative frame.
void write_vtk_sections(const std::string& path, const std::vector<core::Section>& sections, const core::Pose& O_T_probe);

}  // namespace usvs::registration
