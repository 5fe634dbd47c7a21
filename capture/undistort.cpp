#include "capture/undistort.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <map>
#include <set>

#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::capture {
namespace {

std::string label(int i) { return "frames[" + std::to_string(i) + "]"; }

fs::path absolute_normal(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::weakly_canonical(fs::absolute(p.empty() ? fs::path(".") : p), ec);
  if (ec) a = fs::absolute(p.empty() ? fs::path(".") : p).lexically_normal();
  return a;
}

bool inside(const fs::path& file, const fs::path& folder) {
  const fs::path rel = absolute_normal(file).lexically_relative(absolute_normal(folder));
  return !rel.empty() && *rel.begin() != "..";
}

cv::Mat read_mat(const fs::path& path, int frame, const char* what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(path.string() + ": " + label(frame) + ": " + what + " not found");
  cv::Mat m;
  try {
    m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw IoError(path.string() + ": " + label(frame) + ": cannot decode " + what);
  return m;
}

void write_mat(const fs::path& path, const cv::Mat& m) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) throw IoError(path.parent_path().string() + ": cannot create folder: " + ec.message());
  bool ok = false;
  try {
    const std::string ext = path.extension().string();
    std::vector<int> params;
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".JPG" || ext == ".JPEG") params = {cv::IMWRITE_JPEG_QUALITY, 95};
    ok = cv::imwrite(path.string(), m, params);
  } catch (const cv::Exception& e) {
    throw IoError(path.string() + ": cannot write image: " + e.what());
  }
  if (!ok) throw IoError(path.string() + ": cannot write image (disk full, or format not supported?)");
}

void copy_file(const fs::path& from, const fs::path& to, int frame, const char* what) {
  std::error_code ec;
  if (!fs::is_regular_file(from, ec)) throw IoError(from.string() + ": " + label(frame) + ": " + what + " not found");
  fs::create_directories(to.parent_path(), ec);
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw IoError(to.string() + ": cannot copy " + from.string() + ": " + ec.message());
}

// One set of intrinsics and its resampling maps (shared by every frame with those intrinsics).
struct Camera {
  Intrinsics in, out;
  cv::Mat map1, map2;  // destination pixel -> source position (OpenCV pixel convention)
};

Camera make_camera(const Intrinsics& k, const UndistortOptions& o) {
  Camera cam;
  cam.in = k;
  // OpenCV puts the centre of the top-left pixel at (0, 0), we at (0.5, 0.5).
  const cv::Matx33d K(k.fx, 0, k.cx - 0.5, 0, k.fy, k.cy - 0.5, 0, 0, 1);
  const cv::Size size(k.width, k.height);
  const cv::Matx33d I = cv::Matx33d::eye();
  cv::Matx33d P = K;
  if (k.model == CameraModel::kOpenCVFisheye) {
    const cv::Vec4d D(k.k1, k.k2, k.k3, k.k4);
    if (o.optimal_new_k) {
      cv::Mat Pm;
      cv::fisheye::estimateNewCameraMatrixForUndistortRectify(K, D, size, I, Pm, o.alpha, size);
      P = cv::Matx33d(Pm);
    }
    cv::fisheye::initUndistortRectifyMap(K, D, I, P, size, CV_32FC1, cam.map1, cam.map2);
  } else {  // OPENCV (and a PINHOLE with coefficients, which nerfstudio also treats as OpenCV)
    const std::vector<double> D = {k.k1, k.k2, k.p1, k.p2, k.k3};
    if (o.optimal_new_k) P = cv::Matx33d(cv::getOptimalNewCameraMatrix(K, D, size, o.alpha, size, nullptr, false));
    cv::initUndistortRectifyMap(K, D, I, P, size, CV_32FC1, cam.map1, cam.map2);
  }
  Intrinsics& out = cam.out;
  out.width = k.width;
  out.height = k.height;
  out.fx = P(0, 0);
  out.fy = P(1, 1);
  out.cx = P(0, 2) + 0.5;
  out.cy = P(1, 2) + 0.5;
  out.model = CameraModel::kPinhole;
  return cam;
}

// Where a source file goes inside the output: its place relative to the capture root when it is
// inside it, else `fallback_dir/<name>`; made unique against names already used.
class Names {
 public:
  Names(fs::path root) : root_(absolute_normal(root)) {}
  fs::path place(const fs::path& src, const char* fallback_dir, const std::string& new_ext, int frame) {
    fs::path rel = absolute_normal(src).lexically_relative(root_);
    if (rel.empty() || *rel.begin() == ".." || rel.is_absolute()) rel = fs::path(fallback_dir) / src.filename();
    if (!new_ext.empty()) rel.replace_extension(new_ext);
    if (!used_.insert(rel.generic_string()).second) {
      fs::path alt = rel;
      alt.replace_filename(rel.stem().string() + "_" + std::to_string(frame) + rel.extension().string());
      rel = alt;
      used_.insert(rel.generic_string());
    }
    return rel;
  }

 private:
  fs::path root_;
  std::set<std::string> used_;
};

}  // namespace

void UndistortOptions::check() const {
  if (!(alpha >= 0 && alpha <= 1)) throw InputError("undistort: --alpha must be in [0, 1] (got " + std::to_string(alpha) + ")");
  if (!(image_format.empty() || image_format == "png" || image_format == "jpg" || image_format == "jpeg"))
    throw InputError("undistort: --format must be png or jpg (got '" + image_format + "')");
}

Capture undistort_capture(const Capture& capture, const fs::path& out_folder, const UndistortOptions& options,
                          UndistortReport* report) {
  options.check();
  if (capture.frames.empty()) throw InputError(capture.root.string() + ": capture has no frames");
  if (out_folder.empty()) throw InputError("undistort: the output folder is empty");

  // Replacing the output folder must never delete an input.
  if (absolute_normal(out_folder) == absolute_normal(capture.root))
    throw InputError(out_folder.string() + ": is the input capture's folder: choose another output folder");
  for (int i = 0; i < int(capture.frames.size()); ++i) {
    const Frame& f = capture.frames[i];
    for (const fs::path* p : {&f.image_path, f.mask_path ? &*f.mask_path : nullptr, f.depth_path ? &*f.depth_path : nullptr,
                              f.normal_path ? &*f.normal_path : nullptr})
      if (p && !p->empty() && inside(*p, out_folder))
        throw InputError(out_folder.string() + ": contains " + p->string() + " (" + label(i) +
                         "), an input of this capture: replacing the folder would delete it");
  }

  UndistortReport local;
  UndistortReport& rep = report ? *report : local;
  rep = UndistortReport{};
  const std::string new_ext = options.image_format.empty() ? "" : "." + options.image_format;

  StagingDir staging(out_folder);
  const fs::path& stage = staging.path();
  Capture out = capture;
  out.root = staging.target();

  std::vector<Camera> cameras;
  auto camera_for = [&](const Intrinsics& k) -> const Camera& {
    for (const Camera& c : cameras)
      if (c.in == k) return c;
    cameras.push_back(make_camera(k, options));
    return cameras.back();
  };
  Names names(capture.root);
  std::map<std::pair<fs::path, size_t>, fs::path> done;  // (source, camera) -> output, for shared masks

  for (int i = 0; i < int(capture.frames.size()); ++i) {
    const Frame& f = capture.frames[i];
    Frame& g = out.frames[i];
    const Intrinsics& k = f.intrinsics;
    if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0))
      throw InputError(capture.root.string() + ": " + label(i) + ": unusable intrinsics (w " + std::to_string(k.width) +
                       ", h " + std::to_string(k.height) + ", fl_x " + std::to_string(k.fx) + ")");
    if (f.image_path.empty()) throw InputError(capture.root.string() + ": " + label(i) + ": no image path");
    const bool distorted = k.distorted();
    const Camera* cam = distorted ? &camera_for(k) : nullptr;
    const size_t cam_index = cam ? size_t(cam - cameras.data()) : size_t(-1);

    auto check_size = [&](const cv::Mat& m, const fs::path& p, const char* what) {
      if (m.cols != k.width || m.rows != k.height)
        throw InputError(p.string() + ": " + label(i) + ": " + what + " is " + std::to_string(m.cols) + "x" +
                         std::to_string(m.rows) + " but the intrinsics say " + std::to_string(k.width) + "x" +
                         std::to_string(k.height) + " (w x h)");
    };
    // One auxiliary or image file: resampled (or copied) once per (source, camera).
    auto process = [&](const fs::path& src, const char* dir, const std::string& ext, int interpolation,
                       const char* what) -> fs::path {
      auto key = std::make_pair(src, cam_index);
      if (auto it = done.find(key); it != done.end()) return it->second;
      const fs::path rel = names.place(src, dir, ext, i);
      const fs::path dst = stage / rel;
      const bool convert = !ext.empty() && src.extension() != ext;
      if (!cam && !convert) {
        // Decoded anyway, to catch a size mismatch: later stages trust the written sizes.
        check_size(read_mat(src, i, what), src, what);
        copy_file(src, dst, i, what);
      } else {
        cv::Mat m = read_mat(src, i, what);
        check_size(m, src, what);
        if (cam) {
          cv::Mat r;
          cv::remap(m, r, cam->map1, cam->map2, interpolation, cv::BORDER_CONSTANT, cv::Scalar::all(0));
          m = r;
        }
        write_mat(dst, m);
      }
      const fs::path result = staging.target() / rel;
      done.emplace(key, result);
      return result;
    };

    g.image_path = process(f.image_path, "images", new_ext, cv::INTER_LINEAR, "image");
    g.file_path = g.image_path.lexically_relative(staging.target()).generic_string();
    if (f.mask_path) g.mask_path = process(*f.mask_path, "masks", "", cv::INTER_NEAREST, "mask");
    if (f.depth_path) g.depth_path = process(*f.depth_path, "depth", "", cv::INTER_NEAREST, "depth map");
    if (f.normal_path) g.normal_path = process(*f.normal_path, "normals", "", cv::INTER_NEAREST, "normal map");
    if (cam) {
      g.intrinsics = cam->out;
      ++rep.undistorted;
    } else {
      ++rep.copied;
    }
  }

  // nerfstudio's sparse point cloud travels with the capture when it sits inside it.
  if (capture.extra.contains("ply_file_path") && capture.extra["ply_file_path"].is_string()) {
    const std::string raw = capture.extra["ply_file_path"];
    const fs::path rel = fs::path(raw).lexically_normal();
    const fs::path src = capture.root / rel;
    std::error_code ec;
    if (!rel.is_absolute() && !rel.empty() && *rel.begin() != ".." && fs::is_regular_file(src, ec)) {
      fs::create_directories((stage / rel).parent_path(), ec);
      fs::copy_file(src, stage / rel, fs::copy_options::overwrite_existing, ec);
      if (ec) throw IoError((stage / rel).string() + ": cannot copy " + src.string() + ": " + ec.message());
    }
  }

  write_capture(out, stage / "transforms.json");
  staging.commit();

  if (rep.undistorted == 0) {
    rep.note = "no frame has lens distortion: the capture was copied unchanged";
  } else {
    rep.note = "undistorted " + std::to_string(rep.undistorted) + " frame(s) to pinhole" +
               std::string(options.optimal_new_k ? " with a new K" : " keeping K") +
               (rep.copied ? ", copied " + std::to_string(rep.copied) + " without distortion" : "");
  }
  return out;
}

}  // namespace pong::capture
