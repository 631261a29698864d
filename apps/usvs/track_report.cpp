#include "track_report.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "report.hpp"
#include "usvs/core/errors.hpp"

namespace usvs::app {

namespace {
void write_series_csv(const std::string& dir, const tracking::TrackResult& r) {
  const std::string path = dir + "/series_" + tracking::to_string(r.controller) + ".csv", tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out.precision(17);
    out << "t,object_tx,object_ty,object_tz,object_rx,object_ry,object_rz,probe_tx,probe_ty,probe_tz,probe_rx,probe_ry,probe_rz,"
           "error_t_mm,error_r_deg,error_tx,error_ty,error_tz,error_rx,error_ry,error_rz,feature_error,lost,vx,vy,vz,wx,wy,wz\n";
    for (const auto& s : r.series) {
      out << s.t;
      for (const core::Pose* T : {&s.W_T_O, &s.W_T_P}) {
        const core::Vector6d p = core::pose_to_vector(*T);
        for (int i = 0; i < 6; ++i) out << ',' << p(i);
      }
      out << ',' << s.error_t_mm << ',' << s.error_r_deg;
      for (int i = 0; i < 6; ++i) out << ',' << s.error_components(i);
      out << ',' << s.feature_error << ',' << int(s.lost);
      for (int i = 0; i < 6; ++i) out << ',' << s.v(i);
      out << '\n';
    }
    if (!out) throw core::InputError("cannot write '" + path + "'");
  }
  std::filesystem::rename(tmp, path);
}

const cv::Scalar colours[] = {{200, 0, 0}, {0, 150, 0}, {0, 0, 200}, {200, 0, 200}, {0, 150, 150}, {120, 120, 0}};

struct Series {
  std::string name;
  std::vector<double> t, y;
};

// One panel of curves against time in img's rectangle [x0, x1] x [y1, y0].
void panel(cv::Mat& img, int x0, int x1, int y1, int y0, const std::string& title, const std::vector<Series>& curves) {
  double lo = 0, hi = 1e-9, t_end = 1e-9;
  for (const auto& c : curves)
    for (std::size_t i = 0; i < c.y.size(); ++i) {
      lo = std::min(lo, c.y[i]);
      hi = std::max(hi, c.y[i]);
      t_end = std::max(t_end, c.t[i]);
    }
  cv::rectangle(img, {x0, y1}, {x1, y0}, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, title, {x0, y1 - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3g", hi);
  cv::putText(img, buf, {2, y1 + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0));
  std::snprintf(buf, sizeof buf, "%.3g", lo);
  cv::putText(img, buf, {2, y0}, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0));
  std::snprintf(buf, sizeof buf, "t = 0 .. %.3g s", t_end);
  cv::putText(img, buf, {x0, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  for (std::size_t c = 0; c < curves.size(); ++c) {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < curves[c].y.size(); ++i)
      pts.emplace_back(x0 + int((x1 - x0) * curves[c].t[i] / t_end), y0 - int((y0 - y1) * (curves[c].y[i] - lo) / (hi - lo)));
    cv::polylines(img, pts, false, colours[c % 6], 1, cv::LINE_AA);
    cv::putText(img, curves[c].name, {x1 - 150, y1 + 16 + 16 * int(c)}, cv::FONT_HERSHEY_SIMPLEX, 0.45, colours[c % 6]);
  }
}

void write_plots(const std::string& dir, const std::vector<tracking::TrackResult>& runs) {
  const int W = 900, H = 620, m = 50;
  {
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    std::vector<Series> t, r;
    for (const auto& run : runs) {
      Series a{tracking::to_string(run.controller), {}, {}}, b = a;
      for (const auto& s : run.series) {
        a.t.push_back(s.t), a.y.push_back(s.error_t_mm);
        b.t.push_back(s.t), b.y.push_back(s.error_r_deg);
      }
      t.push_back(a);
      r.push_back(b);
    }
    const std::string roll = !runs.empty() && runs.front().modulo_roll ? " (modulo the roll)" : "";
    panel(img, m, W - 15, 30, H / 2 - 25, "probe pose error relative to the object: translation (mm)" + roll, t);
    panel(img, m, W - 15, H / 2 + 30, H - 25, "rotation (deg)" + roll, r);
    save_png(dir + "/errors.png", img);
  }
  if (!runs.empty()) {
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    std::vector<Series> t(3), r(1);
    const char* names[] = {"tx", "ty", "tz"};
    for (int i = 0; i < 3; ++i) t[i].name = names[i];
    r[0].name = "angle";
    for (const auto& s : runs.front().series) {
      for (int i = 0; i < 3; ++i) t[i].t.push_back(s.t), t[i].y.push_back(s.W_T_O.translation()(i));
      r[0].t.push_back(s.t);
      r[0].y.push_back(Eigen::AngleAxisd(s.W_T_O.linear()).angle() * 180 / M_PI);
    }
    panel(img, m, W - 15, 30, H / 2 - 25, "object motion W_T_O(t): translation (mm)", t);
    panel(img, m, W - 15, H / 2 + 30, H - 25, "rotation angle (deg)", r);
    save_png(dir + "/motion.png", img);
  }
}
}  // namespace

void write_track_report(const std::string& dir, const std::vector<tracking::TrackResult>& runs) {
  std::filesystem::create_directories(dir);
  for (const auto& r : runs) write_series_csv(dir, r);
  write_plots(dir, runs);
}

}  // namespace usvs::app
