#include "report.hpp"

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "usvs/core/errors.hpp"
#include "usvs/core/output_file.hpp"

namespace usvs::app {

void save_png(const std::string& path, const cv::Mat& img) {
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw core::InputError("cannot write '" + path + "': PNG encoding failed");
  core::write_file(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

namespace {

cv::Point to_pixel(const Eigen::Vector2d& p, const Eigen::Vector2d& lo, double scale) {
  // Image rows grow downwards, as the probe's y (depth) does.
  return {int(std::lround((p.x() - lo.x()) * scale)), int(std::lround((p.y() - lo.y()) * scale))};
}

std::vector<cv::Point> to_pixels(const core::Loop& l, const Eigen::Vector2d& lo, double scale) {
  std::vector<cv::Point> px;
  for (const auto& p : l.points) px.push_back(to_pixel(p, lo, scale));
  return px;
}

// The field of view's border, its arcs as 64 chords.
std::vector<Eigen::Vector2d> fov_outline(const features::FieldOfView& w) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& piece : features::border_of(w))
    for (int k = 0, n = piece.arc ? 64 : 1; k < n; ++k) out.push_back(piece.at(double(k) / n));
  return out;
}
}  // namespace

void write_plane_images(const std::string& dir, const std::string& tag, const features::View& current,
                        const features::View& desired) {
  for (std::size_t i = 0; i < desired.planes.size(); ++i) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    // The region seen: the field of view when there is one, else the sections.
    const features::FieldOfView& fov = desired.planes[i].fov;
    const std::vector<Eigen::Vector2d> outline = fov_outline(fov);
    for (const auto& p : outline) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    for (const auto* v : {&current, &desired})
      if (fov.none() && i < v->planes.size())
        for (const auto& l : v->planes[i].section.loops)
          for (const auto& p : l.points) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
          }
    const int W = 480, margin = 30;
    cv::Mat img(W, W, CV_8UC3, cv::Scalar(20, 20, 20));
    if (hi.x() >= lo.x()) {
      const double span = std::max((hi - lo).maxCoeff(), 1e-9), scale = (W - 2 * margin) / span;
      lo -= Eigen::Vector2d::Constant(margin / scale);
      if (!outline.empty()) {  // the field of view, grey; the image border inside the object is not an edge
        std::vector<std::vector<cv::Point>> poly(1);
        for (const auto& p : outline) poly[0].push_back(to_pixel(p, lo, scale));
        cv::polylines(img, poly, true, cv::Scalar(110, 110, 110), 1, cv::LINE_AA);
      }
      auto draw = [&](const features::View& v, const cv::Scalar& colour) {
        if (i >= v.planes.size()) return;
        if (v.planes[i].region.clipped) {  // the object's edges inside the field of view
          for (const auto& c : v.planes[i].region.contour)
            cv::line(img, to_pixel(c.a, lo, scale), to_pixel(c.b, lo, scale), colour, 2, cv::LINE_AA);
          return;
        }
        for (const auto& l : v.planes[i].section.loops) {
          std::vector<std::vector<cv::Point>> poly{to_pixels(l, lo, scale)};
          cv::polylines(img, poly, true, colour, 2, cv::LINE_AA);
        }
      };
      draw(desired, cv::Scalar(0, 0, 255));
      draw(current, cv::Scalar(0, 220, 0));
      // 10 mm scale bar.
      cv::line(img, {margin, W - 12}, {margin + int(10 * scale), W - 12}, cv::Scalar(255, 255, 255), 2);
      cv::putText(img, "10 mm", {margin, W - 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255));
    }
    const std::string name = features::plane_name(int(i));
    cv::putText(img, name + " " + tag + "  green: current  red: desired" + (desired.planes[i].fov.none() ? "" : "  grey: field of view"), {8, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(230, 230, 230));
    save_png(dir + "/plane_" + name + "_" + tag + ".png", img);
  }
}

void write_convergence_plot(const std::string& dir, const servo::ServoResult& r, const features::FeatureSet& set,
                            const core::Pose* truth) {
  const int W = 900, H = 420, panels = truth ? 2 : 1, pw = W / panels, m = 45;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const int n = int(r.history.size());
  const cv::Scalar colours[] = {{200, 0, 0}, {0, 150, 0}, {0, 0, 200}, {200, 0, 200}, {0, 150, 150}, {120, 120, 0},
                                {90, 90, 90}, {0, 90, 200}, {200, 90, 0}, {90, 0, 200}, {0, 200, 90}, {200, 200, 0}};
  auto panel = [&](int p, const std::string& title, const std::vector<std::vector<double>>& series, double y_lo, double y_hi,
                   const std::string& y_label) {
    const int x0 = p * pw + m, x1 = (p + 1) * pw - 15, y0 = H - m, y1 = 30;
    cv::rectangle(img, {x0, y1}, {x1, y0}, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, title, {x0, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
    cv::putText(img, y_label, {p * pw + 2, y1 + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0));
    cv::putText(img, "iteration 0.." + std::to_string(std::max(0, n - 1)), {x0, H - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0));
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", y_hi);
    cv::putText(img, buf, {p * pw + 2, y1 + 26}, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0));
    std::snprintf(buf, sizeof buf, "%.3g", y_lo);
    cv::putText(img, buf, {p * pw + 2, y0}, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0));
    for (std::size_t c = 0; c < series.size(); ++c) {
      std::vector<cv::Point> pts;
      for (int k = 0; k < n; ++k) {
        const double y = std::clamp(series[c][k], y_lo, y_hi);
        pts.emplace_back(x0 + int((x1 - x0) * (n > 1 ? double(k) / (n - 1) : 0.0)),
                         y0 - int((y0 - y1) * (y - y_lo) / std::max(1e-12, y_hi - y_lo)));
      }
      cv::polylines(img, pts, false, colours[c % 12], 1, cv::LINE_AA);
    }
  };
  std::vector<std::vector<double>> e(set.size(), std::vector<double>(n));
  for (int k = 0; k < n; ++k)
    for (std::size_t c = 0; c < set.size(); ++c) e[c][k] = std::log10(std::abs(r.history[k].error(c)) + 1e-16);
  panel(0, "feature errors log10|s - s*|", e, -12, 2, "log10");
  if (truth) {
    std::vector<std::vector<double>> pe(2, std::vector<double>(n));
    double top = 1e-9;
    for (int k = 0; k < n; ++k) {
      const auto err = core::pose_error(r.history[k].pose, *truth);
      pe[0][k] = err.t_mm;
      pe[1][k] = err.r_deg;
      top = std::max({top, err.t_mm, err.r_deg});
    }
    panel(1, "pose error: blue t (mm), green r (deg)", {pe[0], pe[1]}, 0, top, "");
  }
  save_png(dir + "/convergence.png", img);
}

void write_iterations_csv(const std::string& dir, const servo::ServoResult& r, const features::FeatureSet& set,
                          const Eigen::VectorXd& s_star, const core::Pose* truth) {
  core::write_file(dir + "/iterations.csv", [&](std::ostream& out) {
    out.precision(17);
    out << "iteration";
    for (const auto& f : set) out << ',' << features::feature_name(f);
    for (const auto& f : set) out << ",desired_" << features::feature_name(f);
    out << ",error_norm";
    if (truth) out << ",pose_error_t_mm,pose_error_r_deg";
    out << '\n';
    for (const auto& it : r.history) {
      out << it.k;
      for (int i = 0; i < it.s.size(); ++i) out << ',' << it.s(i);
      for (int i = 0; i < s_star.size(); ++i) out << ',' << s_star(i);
      out << ',' << it.error_norm;
      if (truth) {
        const auto e = core::pose_error(it.pose, *truth);
        out << ',' << e.t_mm << ',' << e.r_deg;
      }
      out << '\n';
    }
  });
}

void write_servo_report(const std::string& dir, const servo::ServoResult& r, const features::View& start,
                        const features::View& end, const features::View& desired, const core::Pose* truth) {
  core::create_output_folder(dir);
  const features::FeatureSet set = features::paper_features(desired.kind);  // the history records these
  write_iterations_csv(dir, r, set, features::feature_vector(desired, set), truth);
  write_plane_images(dir, "start", start, desired);
  write_plane_images(dir, "end", end, desired);
  write_convergence_plot(dir, r, set, truth);
}

}  // namespace usvs::app
