#include "usvs/imaging/probe_images.hpp"

#include <cmath>
#include <filesystem>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "usvs/core/errors.hpp"
#include "usvs/core/polygon.hpp"

namespace usvs::imaging {

PlaneImage slice_volume(const core::Volume& volume, const core::Pose& O_T_plane, const SliceGeometry& g, double outside) {
  PlaneImage img;
  if (!(g.pixel_mm > 0) || !std::isfinite(g.pixel_mm) || !(g.half_width_mm > 0) || !std::isfinite(g.half_width_mm) ||
      !std::isfinite(g.elevation_limit_mm))
    throw core::InputError("image geometry: pixel_mm and half_width_mm must be positive and finite");
  const double hx = g.elevation_limit_mm > 0 && g.limit_along_x ? std::min(g.elevation_limit_mm, g.half_width_mm) : g.half_width_mm;
  const double hy = g.elevation_limit_mm > 0 && !g.limit_along_x ? std::min(g.elevation_limit_mm, g.half_width_mm) : g.half_width_mm;
  // Sizes in double first: a tiny pixel would overflow an int.
  const double nx = 2 * std::floor(hx / g.pixel_mm) + 1, ny = 2 * std::floor(hy / g.pixel_mm) + 1;
  if (nx > 20001 || ny > 20001 || nx * ny > 1e8)
    throw core::InputError("image geometry: " + std::to_string(nx) + " x " + std::to_string(ny) +
                           " pixels is too large (half_width_mm / pixel_mm at most 10000, 1e8 pixels in all)");
  img.width = int(nx);
  img.height = int(ny);
  img.spacing = Eigen::Vector2d::Constant(g.pixel_mm);
  img.origin = Eigen::Vector2d((img.width - 1) / 2.0, (img.height - 1) / 2.0);
  img.pixels.resize(std::size_t(img.width) * img.height);
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const Eigen::Vector3d p(g.pixel_mm * (u - img.origin.x()), g.pixel_mm * (v - img.origin.y()), 0);
      img.pixels[std::size_t(v) * img.width + u] = float(volume.sample(O_T_plane * p, outside));
    }
  return img;
}

PlaneImage load_image(const std::string& path, const Eigen::Vector2d& spacing, const Eigen::Vector2d& origin) {
  if (!std::filesystem::is_regular_file(path)) throw core::InputError("image '" + path + "': no such file");
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);  // errors are ours to report
  const cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  if (m.empty()) throw core::InputError("image '" + path + "': cannot read (missing, empty or not an image)");
  if (!(spacing.minCoeff() > 0) || !spacing.allFinite() || !origin.allFinite())
    throw core::InputError("image '" + path + "': spacing must be positive and origin finite");
  cv::Mat f;
  m.convertTo(f, CV_32F);
  PlaneImage img;
  img.width = f.cols;
  img.height = f.rows;
  img.spacing = spacing;
  img.origin = origin;
  img.pixels.assign(f.begin<float>(), f.end<float>());
  return img;
}

namespace {
cv::Mat smoothed(const PlaneImage& img, double sigma_mm) {
  cv::Mat m(img.height, img.width, CV_32F, const_cast<float*>(img.pixels.data()));
  cv::Mat out = m.clone();
  if (sigma_mm > 0)
    cv::GaussianBlur(m, out, cv::Size(0, 0), sigma_mm / img.spacing.x(), sigma_mm / img.spacing.y(), cv::BORDER_REPLICATE);
  return out;
}

double threshold_of(const cv::Mat& m, const SegmentOptions& o) {
  if (!std::isnan(o.iso)) return o.iso;
  double lo, hi;
  cv::minMaxLoc(m, &lo, &hi);
  if (!(hi > lo)) return lo;
  cv::Mat m8;
  m.convertTo(m8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  cv::Mat dummy;
  const double t8 = cv::threshold(m8, dummy, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  return lo + (t8 + 0.5) * (hi - lo) / 255.0;
}

}  // namespace

core::Section segment(const PlaneImage& img, const SegmentOptions& o, double* threshold_used, Dropped* dropped) {
  const cv::Mat s = smoothed(img, o.smoothing_mm);
  const double t = threshold_of(s, o);
  if (threshold_used) *threshold_used = t;

  // f > 0 inside; a one-pixel frame of background closes loops at the border.
  const int W = img.width + 2, H = img.height + 2;
  std::vector<double> f(std::size_t(W) * H, -1.0);
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const double d = double(s.at<float>(v, u)) - t;
      f[std::size_t(v + 1) * W + u + 1] = o.below ? -d : d;
    }
  auto F = [&](int u, int v) { return f[std::size_t(v) * W + u]; };
  // Edge ids: horizontal (u,v)-(u+1,v) = 2 (v W + u); vertical (u,v)-(u,v+1) = 2 (v W + u) + 1.
  auto crossing = [&](int id) {
    const int cell = id / 2, u = cell % W, v = cell / W;
    const int u2 = id % 2 ? u : u + 1, v2 = id % 2 ? v + 1 : v;
    const double fa = F(u, v), fb = F(u2, v2), tt = fa / (fa - fb);
    return Eigen::Vector2d(u + tt * (u2 - u), v + tt * (v2 - v));
  };

  // Marching squares: in each cell, a segment from an edge where the cell boundary (counter-
  // clockwise) leaves the object to one where it enters, so the object is on the left.
  std::vector<std::pair<int, int>> seg;  // (from edge, to edge)
  std::vector<int> start(std::size_t(2) * W * H, -1);
  for (int v = 0; v + 1 < H; ++v)
    for (int u = 0; u + 1 < W; ++u) {
      const int cu[4] = {u, u + 1, u + 1, u}, cv_[4] = {v, v, v + 1, v + 1};
      const int edge[4] = {2 * (v * W + u), 2 * (v * W + u + 1) + 1, 2 * ((v + 1) * W + u), 2 * (v * W + u) + 1};
      bool in[4];
      for (int k = 0; k < 4; ++k) in[k] = F(cu[k], cv_[k]) > 0;
      int leaves[2], enters[2], nl = 0, ne = 0;
      for (int k = 0; k < 4; ++k) {
        if (in[k] && !in[(k + 1) % 4]) leaves[nl++] = k;
        if (!in[k] && in[(k + 1) % 4]) enters[ne++] = k;
      }
      if (nl == 0) continue;
      if (nl == 1) {
        seg.emplace_back(edge[leaves[0]], edge[enters[0]]);
      } else {  // saddle: join through the centre when it is inside
        const double centre = (F(u, v) + F(u + 1, v) + F(u + 1, v + 1) + F(u, v + 1)) / 4;
        for (int i = 0; i < 2; ++i) {
          const int k = leaves[i], to = centre > 0 ? (k + 1) % 4 : (k + 3) % 4;
          seg.emplace_back(edge[k], edge[to]);
        }
      }
    }
  for (std::size_t i = 0; i < seg.size(); ++i) start[seg[i].first] = int(i);

  std::vector<core::Loop> loops;
  std::vector<char> used(seg.size(), 0);
  for (std::size_t i = 0; i < seg.size(); ++i) {
    if (used[i]) continue;
    core::Loop loop;
    for (int j = int(i); j >= 0 && !used[j]; j = start[seg[j].second]) {
      used[j] = 1;
      const Eigen::Vector2d p = crossing(seg[j].first);  // padded pixel coordinates
      loop.points.emplace_back(img.spacing.x() * (p.x() - 1 - img.origin.x()), img.spacing.y() * (p.y() - 1 - img.origin.y()));
    }
    if (loop.points.size() >= 3) loops.push_back(std::move(loop));
  }
  return keep_pieces(std::move(loops), o.min_area_fraction, dropped);
}


core::Section keep_pieces(std::vector<core::Loop> loops, double min_fraction, Dropped* dropped) {
  // Pieces: each outer loop (counter-clockwise) with the holes (clockwise) whose nearest
  // enclosing outer loop it is. Marching-squares loops never cross, so one vertex decides.
  const std::size_t n = loops.size();
  std::vector<double> area(n);
  for (std::size_t i = 0; i < n; ++i) area[i] = core::signed_area(loops[i].points);
  std::vector<int> parent(n, -1);
  std::vector<double> net(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (area[i] > 0) {
      net[i] += area[i];
      continue;
    }
    for (std::size_t j = 0; j < n; ++j)
      if (area[j] > 0 && area[j] > -area[i] && (parent[i] < 0 || area[j] < area[parent[i]]) &&
          core::contains(loops[j].points, loops[i].points.front()))
        parent[i] = int(j);
    if (parent[i] >= 0) net[parent[i]] += area[i];
  }
  double largest = 0;
  for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, net[i]);
  const double floor_area = min_fraction * largest;
  Dropped d;
  core::Section kept;
  std::vector<char> keep(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (area[i] > 0) {
      keep[i] = net[i] >= floor_area;
      if (!keep[i]) ++d.pieces, d.area_mm2 += net[i];
    }
  for (std::size_t i = 0; i < n; ++i)
    if (area[i] <= 0) {
      const bool of_kept = parent[i] >= 0 && keep[parent[i]];
      if (!of_kept) continue;  // a hole of a dropped piece (or of nothing) goes with it
      keep[i] = -area[i] >= floor_area;
      if (!keep[i]) ++d.holes, d.hole_area_mm2 += -area[i];
    }
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) kept.loops.push_back(std::move(loops[i]));
  if (dropped) *dropped = d;
  return kept;
}

bool touches_border(const PlaneImage& img, const SegmentOptions& o, double threshold) {
  const cv::Mat s = smoothed(img, o.smoothing_mm);
  auto inside = [&](int u, int v) { return o.below ? s.at<float>(v, u) < threshold : s.at<float>(v, u) > threshold; };
  for (int u = 0; u < img.width; ++u)
    if (inside(u, 0) || inside(u, img.height - 1)) return true;
  for (int v = 0; v < img.height; ++v)
    if (inside(0, v) || inside(img.width - 1, v)) return true;
  return false;
}

}  // namespace usvs::imaging
