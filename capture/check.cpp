#include "capture/check.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <map>
#include <set>

#include "datasets/core/error.h"

namespace pong::capture {
namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string size_str(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string depth_name(int cv_depth) {
  switch (cv_depth) {
    case CV_8U: return "8-bit";
    case CV_8S: return "8-bit signed";
    case CV_16U: return "16-bit";
    case CV_16S: return "16-bit signed";
    case CV_32S: return "32-bit integer";
    case CV_32F: return "32-bit float";
    case CV_64F: return "64-bit float";
  }
  return "unknown depth";
}

// What one decoded file looks like; decoded once even when frames share it (a nerfstudio camera mask).
struct FileInfo {
  bool exists = false, decoded = false;
  int width = 0, height = 0, channels = 0, depth = 0;
  bool any_nonzero = false;
};

class Checker {
 public:
  Checker(const CheckOptions& options, CheckReport* report) : options_(options), report_(report) {}

  void run(const fs::path& input);

 private:
  void add(Severity s, const fs::path& file, int frame, const std::string& message) {
    report_->problems.push_back({s, file, frame, message, false});
  }
  std::string label(int i) const {
    std::string l = "frames[" + std::to_string(read_.frame_index_in_json[i]) + "]";
    if (read_.json_files.size() > 1) l += " of " + read_.frame_json[i].filename().string();
    return l;
  }
  const FileInfo& inspect(const fs::path& path, bool want_nonzero);
  void check_frame(const Capture& c, int i);
  void check_intrinsics(const Capture& c);
  void check_centres(const Capture& c);

  const CheckOptions& options_;
  CheckReport* report_;
  ReadReport read_;
  std::map<fs::path, FileInfo> cache_;
};

const FileInfo& Checker::inspect(const fs::path& path, bool want_nonzero) {
  auto it = cache_.find(path);
  if (it != cache_.end()) return it->second;
  FileInfo info;
  std::error_code ec;
  info.exists = fs::is_regular_file(path, ec);
  if (info.exists) {
    cv::Mat m;
    try {
      m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      m.release();  // a decoder that throws (e.g. EXR support disabled) counts as undecodable
    }
    if (!m.empty()) {
      info.decoded = true;
      info.width = m.cols;
      info.height = m.rows;
      info.channels = m.channels();
      info.depth = m.depth();
      if (want_nonzero) info.any_nonzero = cv::countNonZero(m.reshape(1)) > 0;
    }
  }
  return cache_.emplace(path, info).first->second;
}

void Checker::check_frame(const Capture& c, int i) {
  const Frame& f = c.frames[i];
  const Intrinsics& k = f.intrinsics;
  const bool have_size = k.width > 0 && k.height > 0;
  const std::string where = label(i);
  auto missing_or_undecodable = [&](const fs::path& p, const FileInfo& info, const char* what) {
    std::error_code ec;
    if (!info.exists) {
      add(Severity::kError, p, i, p.string() + ": " + where + ": " + what +
                                      (fs::exists(p, ec) ? " is not a regular file" : " not found"));
      return true;
    }
    if (!info.decoded) {
      add(Severity::kError, p, i, p.string() + ": " + where + ": cannot decode " + what + " (corrupt or not an image)");
      return true;
    }
    return false;
  };
  auto wrong_size = [&](const fs::path& p, const FileInfo& info, const char* what, int w, int h, const char* against) {
    if (info.width == w && info.height == h) return;
    add(Severity::kError, p, i, p.string() + ": " + where + ": " + what + " is " + size_str(info.width, info.height) +
                                    " but " + against + " " + size_str(w, h) + " (w x h)");
  };

  // The image; its size is what masks and depth maps must match when the intrinsics are broken.
  int ref_w = k.width, ref_h = k.height;
  if (!f.file_path.empty()) {
    const FileInfo& img = inspect(f.image_path, false);
    if (!missing_or_undecodable(f.image_path, img, "image")) {
      if (have_size) wrong_size(f.image_path, img, "image", k.width, k.height, "the intrinsics say");
      else ref_w = img.width, ref_h = img.height;
      if (f.mask_in_alpha && img.channels != 4 && img.channels != 2)
        add(Severity::kWarning, f.image_path, i,
            f.image_path.string() + ": " + where + ": the alpha channel should be the mask but the image has " +
                std::to_string(img.channels) + " channel(s)");
    }
  }
  const bool have_ref = ref_w > 0 && ref_h > 0;
  const char* ref_name = have_size ? "the intrinsics say" : "the image is";

  if (f.mask_path) {
    const FileInfo& m = inspect(*f.mask_path, true);
    if (!missing_or_undecodable(*f.mask_path, m, "mask")) {
      if (have_ref) wrong_size(*f.mask_path, m, "mask", ref_w, ref_h, ref_name);
      if (!m.any_nonzero)
        add(Severity::kWarning, *f.mask_path, i, f.mask_path->string() + ": " + where + ": mask is empty (no object pixels)");
    }
  }
  // The depth camera's map (depth_file_path) and, in synthetic captures with depth noise, the exact
  // one (pong_true_depth_file_path): the same checks.
  auto check_depth = [&](const std::optional<fs::path>& path, const char* what) {
    if (!path) return;
    const fs::path& p = *path;
    if (p.extension() == ".npy") {
      std::error_code ec;
      if (!fs::is_regular_file(p, ec)) add(Severity::kError, p, i, p.string() + ": " + where + ": " + what + " not found");
      else add(Severity::kWarning, p, i, p.string() + ": " + where + ": .npy depth maps are not inspected (size unchecked)");
    } else {
      const FileInfo& d = inspect(p, false);
      if (!missing_or_undecodable(p, d, what)) {
        if (d.depth != CV_16U || d.channels != 1)
          add(Severity::kError, p, i, p.string() + ": " + where + ": " + what + " must be a 16-bit single-channel image (got " +
                                          depth_name(d.depth) + ", " + std::to_string(d.channels) + " channel(s))");
        if (have_ref) wrong_size(p, d, what, ref_w, ref_h, ref_name);
      }
    }
  };
  check_depth(f.depth_path, "depth map");
  check_depth(f.true_depth_path, "true depth map");
  if (f.normal_path) {
    const FileInfo& n = inspect(*f.normal_path, false);
    if (!missing_or_undecodable(*f.normal_path, n, "normal map")) {
      if (n.channels != 3)
        add(Severity::kError, *f.normal_path, i, f.normal_path->string() + ": " + where + ": normal map must be RGB (got " +
                                                    std::to_string(n.channels) + " channel(s))");
      if (have_ref) wrong_size(*f.normal_path, n, "normal map", ref_w, ref_h, ref_name);
    }
  }
}

void Checker::check_intrinsics(const Capture& c) {
  // One warning for the file when every frame has the same fault (shared intrinsics), else per frame.
  auto report = [&](const std::function<std::string(const Intrinsics&)>& fault) {
    std::vector<std::string> found(c.frames.size());
    for (size_t i = 0; i < c.frames.size(); ++i) {
      const Intrinsics& k = c.frames[i].intrinsics;
      if (k.width > 0 && k.height > 0 && k.fx > 0 && k.fy > 0) found[i] = fault(k);  // else already an error
    }
    if (std::all_of(found.begin(), found.end(), [&](const std::string& s) { return s == found.front(); })) {
      if (!found.front().empty()) {
        const fs::path& json = read_.json_files.front();
        add(Severity::kWarning, json, -1, json.string() + ": " + found.front());
      }
      return;
    }
    for (int i = 0; i < int(found.size()); ++i)
      if (!found[i].empty())
        add(Severity::kWarning, read_.frame_json[i], i, read_.frame_json[i].string() + ": " + label(i) + ": " + found[i]);
  };
  report([](const Intrinsics& k) -> std::string {
    if (k.cx >= 0 && k.cx <= k.width && k.cy >= 0 && k.cy <= k.height) return "";
    return "cx, cy: principal point (" + fmt(k.cx) + ", " + fmt(k.cy) + ") lies outside the " +
           size_str(k.width, k.height) + " image";
  });
  report([&](const Intrinsics& k) -> std::string {
    const double ratio = std::max(k.fx / k.fy, k.fy / k.fx);
    if (ratio <= options_.max_focal_ratio) return "";
    return "fl_x, fl_y: implausible focal lengths (" + fmt(k.fx) + ", " + fmt(k.fy) + "): ratio " + fmt(ratio);
  });
}

void Checker::check_centres(const Capture& c) {
  std::vector<int> valid;
  for (int i = 0; i < int(c.frames.size()); ++i)
    if (c.frames[i].c2w_gl.allFinite()) valid.push_back(i);
  if (valid.size() < 2) return;
  Eigen::AlignedBox3d box;
  for (int i : valid) box.extend(c.frames[i].camera_centre());
  const double extent = box.diagonal().norm();
  const fs::path& json = read_.json_files.front();
  if (extent == 0) {
    add(Severity::kWarning, json, -1,
        json.string() + ": all " + std::to_string(valid.size()) +
            " camera centres coincide: views that differ only by rotation give no parallax for reconstruction");
    return;
  }
  const double tol = 1e-6 * extent;
  for (size_t a = 0; a < valid.size(); ++a) {
    const Frame& fa = c.frames[valid[a]];
    for (size_t b = 0; b < a; ++b) {
      const Frame& fb = c.frames[valid[b]];
      if (fa.split != fb.split) continue;
      if ((fa.camera_centre() - fb.camera_centre()).norm() > tol) continue;
      if ((fa.c2w_gl - fb.c2w_gl).cwiseAbs().maxCoeff() <= 1e-9 * (1 + fa.camera_centre().cwiseAbs().maxCoeff()))
        break;  // the same pose: already an error (duplicate frame)
      add(Severity::kWarning, read_.frame_json[valid[a]], valid[a],
          read_.frame_json[valid[a]].string() + ": " + label(valid[a]) + ".transform_matrix: camera centre coincides with " +
              label(valid[b]) + "'s (only the rotation differs: no parallax)");
      break;
    }
  }
}

void Checker::run(const fs::path& input) {
  ReadOptions ro;
  ro.rigid_tolerance = options_.rigid_tolerance;
  ro.require_files = false;  // inspected below, with decoding
  const Capture c = read_capture_lenient(input, ro, &read_);
  report_->problems = read_.problems;
  report_->num_frames = int(c.frames.size());
  if (!read_.parsed || c.frames.empty()) return;
  if (read_.frame_json.size() != c.frames.size()) return;  // not expected; labels would be wrong

  for (int i = 0; i < int(c.frames.size()); ++i) check_frame(c, i);
  check_intrinsics(c);
  check_centres(c);

  const fs::path& json = read_.json_files.front();
  const int used = int(std::count_if(c.frames.begin(), c.frames.end(),
                                     [](const Frame& f) { return f.split.empty() || f.split == "train"; }));
  if (used < options_.min_frames)
    add(Severity::kWarning, json, -1,
        json.string() + ": only " + std::to_string(used) + " frame(s)" +
            (used != int(c.frames.size()) ? " for training" : "") + ": reconstruction needs at least " +
            std::to_string(options_.min_frames) + " views from different directions");
  if (!read_.has_metric_scale)
    add(Severity::kWarning, json, -1,
        json.string() + ": pong_metres_per_unit: not given; world units are taken to be metres (a capture "
        "posed by COLMAP has an arbitrary scale: set it before grasping)");
}

}  // namespace

int CheckReport::errors() const {
  return int(std::count_if(problems.begin(), problems.end(),
                           [](const CaptureProblem& p) { return p.severity == Severity::kError; }));
}

int CheckReport::warnings() const { return int(problems.size()) - errors(); }

std::string CheckReport::summary() const {
  const int e = errors(), w = warnings();
  return input.string() + ": " + std::to_string(num_frames) + " frame" + (num_frames == 1 ? "" : "s") + ", " +
         std::to_string(e) + " error" + (e == 1 ? "" : "s") + ", " + std::to_string(w) + " warning" +
         (w == 1 ? "" : "s");
}

std::string CheckReport::format(const CaptureProblem& p) {
  return (p.severity == Severity::kError ? "error: " : "warning: ") + p.message;
}

CheckReport check_capture(const fs::path& file_or_folder, const CheckOptions& options) {
  CheckReport report;
  report.input = file_or_folder;
  Checker checker(options, &report);
  checker.run(file_or_folder);
  return report;
}

}  // namespace pong::capture
