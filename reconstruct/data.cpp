#include "reconstruct/data.h"

#include <tbb/parallel_for.h>

#include <mutex>

#include "capture/image.h"
#include "datasets/core/error.h"

namespace pong::reconstruct {

namespace {

std::string frame_name(const capture::Capture& cap, int i) {
  return (cap.root / "transforms.json").string() + ": frames[" + std::to_string(i) + "]";
}

View load_view(const capture::Capture& cap, int i, const LoadOptions& o, bool masks) {
  const capture::Frame& f = cap.frames[i];
  View v;
  v.frame = i;
  v.image_path = f.image_path;
  if (f.intrinsics.distorted() || f.intrinsics.model != capture::CameraModel::kPinhole)
    throw InputError(frame_name(cap, i) + ": distorted camera model; run `pong capture undistort` first");
  capture::ImageU8 img = capture::read_image(f.image_path, f.mask_in_alpha ? 4 : 3);
  v.width = img.width;
  v.height = img.height;
  if (img.width != f.intrinsics.width || img.height != f.intrinsics.height)
    throw InputError(f.image_path.string() + ": frames[" + std::to_string(i) + "]: image is " +
                     std::to_string(img.width) + "x" + std::to_string(img.height) + " but the intrinsics say " +
                     std::to_string(f.intrinsics.width) + "x" + std::to_string(f.intrinsics.height));
  v.K = f.intrinsics.K();
  v.c2w_gl = f.c2w_gl;
  // Degenerate exposures carry no information about the object: refuse them by name.
  const size_t np = size_t(img.width) * img.height;
  size_t dark = 0, bright = 0;
  for (size_t p = 0; p < np; ++p) {
    uint8_t lo = 255, hi = 0;
    for (int c = 0; c < 3; ++c) {
      lo = std::min(lo, img.data[p * img.channels + c]);
      hi = std::max(hi, img.data[p * img.channels + c]);
    }
    dark += hi <= 3;
    bright += lo >= 252;
  }
  if (dark >= np * 99 / 100)
    throw InputError(f.image_path.string() + ": frames[" + std::to_string(i) + "]: image is all black");
  if (bright >= np * 99 / 100)
    throw InputError(f.image_path.string() + ": frames[" + std::to_string(i) + "]: image is saturated (all white)");
  if (masks) {
    capture::ImageU8 m;
    fs::path mpath = f.image_path;
    if (f.mask_in_alpha) {
      m = capture::ImageU8(img.width, img.height, 1);
      for (size_t p = 0; p < np; ++p) m.data[p] = img.data[p * 4 + 3];
    } else {
      mpath = *f.mask_path;
      m = capture::read_image(mpath, 1);
    }
    if (m.width != img.width || m.height != img.height)
      throw InputError(mpath.string() + ": frames[" + std::to_string(i) + "]: mask is " + std::to_string(m.width) + "x" +
                       std::to_string(m.height) + " but the image is " + std::to_string(img.width) + "x" +
                       std::to_string(img.height));
    size_t on = 0;
    v.mask.resize(np);
    for (size_t p = 0; p < np; ++p) on += (v.mask[p] = m.data[p] > 127 ? 1.0f : 0.0f) > 0;
    if (on == 0)
      throw InputError(mpath.string() + ": frames[" + std::to_string(i) +
                       "]: mask is empty (the object is not in this view)");
  }
  v.rgb.resize(np * 3);
  for (size_t p = 0; p < np; ++p)
    for (int c = 0; c < 3; ++c) {
      const float x = img.data[p * img.channels + c] / 255.0f;
      v.rgb[p * 3 + c] = masks ? (v.mask[p] > 0 ? x : float(o.background[c])) : x;
    }
  return v;
}

}  // namespace

Dataset load_dataset(const capture::Capture& cap, const LoadOptions& o) {
  Dataset d;
  d.background = o.background;
  d.metres_per_unit = cap.metres_per_unit;
  d.workspace = cap.workspace;
  d.capture_root = cap.root;
  const int n = int(cap.frames.size());
  std::vector<int> train, test;
  for (int i = 0; i < n; ++i) (is_held_out(i, o.holdout_every) ? test : train).push_back(i);
  if (int(train.size()) < o.min_train_views)
    throw InputError((cap.root / "transforms.json").string() + ": " + std::to_string(n) + " frames give " +
                     std::to_string(train.size()) + " training views (every " + std::to_string(o.holdout_every) +
                     "th held out); at least " + std::to_string(o.min_train_views) + " are needed");
  // Masks must be all or nothing: a fit that uses masks for some frames only would carve the
  // object away in the others.
  int with = 0;
  for (const auto& f : cap.frames) with += f.mask_path.has_value() || f.mask_in_alpha;
  if (with != 0 && with != n) {
    for (int i = 0; i < n; ++i) {
      const bool has = cap.frames[i].mask_path.has_value() || cap.frames[i].mask_in_alpha;
      if (!has)
        throw InputError(frame_name(cap, i) + ": mismatched masks: this frame has no mask but " +
                         std::to_string(with) + " of " + std::to_string(n) + " frames do");
    }
  }
  d.has_masks = o.use_masks && with == n;
  std::vector<int> order;
  if (o.load_train) order.insert(order.end(), train.begin(), train.end());
  if (o.load_test) order.insert(order.end(), test.begin(), test.end());
  std::vector<View> views(order.size());
  // Decode in parallel; report the error of the lowest frame so the message is deterministic.
  std::mutex mu;
  int bad = -1;
  std::string bad_msg;
  bool bad_io = false;
  tbb::parallel_for(size_t(0), order.size(), [&](size_t k) {
    try {
      views[k] = load_view(cap, order[k], o, d.has_masks);
      const auto& f = cap.frames[order[k]];
      const bool held_out = is_held_out(order[k], o.holdout_every);
      // The maps hold metres (counts x depth_unit_scale_factor); the views, the rays and the depth
      // targets are in world units (data.h), so divide by metres_per_unit.
      auto depth_world = [&](const capture::ImageU16& dm) {
        std::vector<float> z(dm.data.size());
        for (size_t p = 0; p < dm.data.size(); ++p) z[p] = float(dm.data[p] * cap.depth_unit_scale / cap.metres_per_unit);
        return z;
      };
      // Evaluation: the exact map when the capture keeps one apart from the sensor's.
      const std::optional<fs::path>& truth = f.true_depth_path ? f.true_depth_path : f.depth_path;
      if (held_out && truth) {
        const capture::ImageU16 dm = capture::read_image_u16(*truth);
        if (dm.width == views[k].width && dm.height == views[k].height) {
          views[k].depth = depth_world(dm);
        }
      }
      // Training: the sensor's map only (depth_file_path), never a held-out view's.
      if (!held_out && o.train_depth && f.depth_path) {
        const capture::ImageU16 dm = capture::read_image_u16(*f.depth_path);
        if (dm.width != views[k].width || dm.height != views[k].height)
          throw InputError(f.depth_path->string() + ": frames[" + std::to_string(order[k]) + "]: depth map is " +
                           std::to_string(dm.width) + "x" + std::to_string(dm.height) + " but the image is " +
                           std::to_string(views[k].width) + "x" + std::to_string(views[k].height));
        views[k].sensor_depth = depth_world(dm);
      }
    } catch (const Error& e) {
      std::lock_guard lock(mu);
      if (bad < 0 || order[k] < bad) {
        bad = order[k];
        bad_msg = e.what();
        bad_io = dynamic_cast<const IoError*>(&e) != nullptr;
      }
    }
  });
  if (bad >= 0) {
    if (bad_io) throw IoError(bad_msg);
    throw InputError(bad_msg);
  }
  for (size_t k = 0; k < order.size(); ++k)
    (is_held_out(order[k], o.holdout_every) ? d.test : d.train).push_back(std::move(views[k]));
  for (const View& v : d.train) d.train_depth_views += !v.sensor_depth.empty();
  return d;
}

int64_t count_pixels(const std::vector<View>& views) {
  int64_t n = 0;
  for (const auto& v : views) n += int64_t(v.width) * v.height;
  return n;
}

}  // namespace pong::reconstruct
