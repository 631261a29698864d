// INRIMAGE volumes (.inr, .inr.gz) through CGAL's ImageIO: the only CGAL_ImageIO unit of io.
#include <CGAL/Image_3.h>
#include <CGAL/ImageIO.h>

#include "volume_formats.hpp"

namespace usvs::io::detail {

namespace {

template <typename Word>
bool to_float(const Word* p, std::size_t n, std::vector<float>& out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = float(p[i]);
  return true;
}

}  // namespace

core::Volume load_inr(const std::string& path) {
  check_inr(path);  // sizes backed by the file before ImageIO allocates
  CGAL::Image_3 image;
  bool ok = false;
  {
    const MuteStderr mute;  // ImageIO reports its faults with fprintf(stderr)
    ok = image.read(path.c_str());
  }
  if (!ok || image.image() == nullptr)
    throw core::InputError("volume '" + path + "': not a readable INRIMAGE file (bad header, unsupported type or truncated data)");
  const _image* im = image.image();
  if (im->vdim != 1) throw core::InputError("volume '" + path + "': vector images (VDIM=" + std::to_string(im->vdim) + ") are not supported");
  if (im->rx != 0 || im->ry != 0 || im->rz != 0)
    throw core::InputError("volume '" + path + "': INRIMAGE rotations (RX/RY/RZ) are not supported");

  core::Volume v;
  v.size = Eigen::Vector3i(int(im->xdim), int(im->ydim), int(im->zdim));
  v.spacing = Eigen::Vector3d(im->vx, im->vy, im->vz);
  v.origin = Eigen::Vector3d(im->tx, im->ty, im->tz);
  v.direction.setIdentity();
  const std::size_t n = im->xdim * im->ydim * im->zdim;
  v.data.resize(n);
  bool known_type = false;
  // One case per word type that ImageIO knows (it sets Word to that type).
  CGAL_IMAGE_IO_CASE(im, known_type = to_float(static_cast<const Word*>(im->data), n, v.data));
  if (!known_type) throw core::InputError("volume '" + path + "': unsupported INRIMAGE voxel type");
  check_volume(v, path);
  return v;
}

}  // namespace usvs::io::detail
