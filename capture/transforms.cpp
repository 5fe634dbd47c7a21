#include "capture/transforms.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include "capture/image.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::capture {
namespace {

constexpr const char* kSplits[] = {"train", "val", "test"};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Python's json module writes NaN / Infinity / -Infinity for non-finite floats, which strict JSON
// parsers (nlohmann included) reject as a syntax error somewhere in a long file. Turning those
// tokens into strings lets the reader say which frame and field holds the NaN instead.
std::string quote_non_finite_tokens(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 16);
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) out += text[++i];
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
      out += c;
      continue;
    }
    bool replaced = false;
    for (const char* token : {"-Infinity", "Infinity", "-NaN", "NaN"}) {
      const size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0) {
        out += '"';
        out += token;
        out += '"';
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

bool is_non_finite_token(const Json& v) {
  if (!v.is_string()) return false;
  const auto& s = v.get_ref<const std::string&>();
  return s == "NaN" || s == "-NaN" || s == "Infinity" || s == "-Infinity";
}

// A number field; NaN / Infinity arrive here as strings (see quote_non_finite_tokens).
double number_field(const JsonReader& r) {
  if (is_non_finite_token(r.raw()))
    r.fail("not a finite number (" + r.raw().get<std::string>() + ")");
  return r.number();
}

// ---- Image headers (size without decoding) ----

struct ImageHeader {
  int width = 0, height = 0, channels = 0;
};

uint32_t be32(const unsigned char* p) { return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3]; }
uint16_t be16(const unsigned char* p) { return uint16_t((p[0] << 8) | p[1]); }

bool png_header(std::ifstream& in, ImageHeader* h) {
  unsigned char b[26];
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(b), sizeof b)) return false;
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(sig, sig + 8, b) || std::string(reinterpret_cast<char*>(b + 12), 4) != "IHDR") return false;
  h->width = int(be32(b + 16));
  h->height = int(be32(b + 20));
  switch (b[25]) {
    case 0: h->channels = 1; break;
    case 2: h->channels = 3; break;
    case 3: h->channels = 3; break;  // palette (a tRNS chunk could add alpha; rare in captures)
    case 4: h->channels = 2; break;
    case 6: h->channels = 4; break;
    default: return false;
  }
  return h->width > 0 && h->height > 0;
}

bool jpeg_header(std::ifstream& in, ImageHeader* h) {
  unsigned char b[8];
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(b), 2) || b[0] != 0xFF || b[1] != 0xD8) return false;
  // Walk the marker segments up to the first start-of-frame (SOF0..SOF15 except DHT, JPG, DAC).
  for (int guard = 0; guard < 1000; ++guard) {
    if (!in.read(reinterpret_cast<char*>(b), 1)) return false;
    if (b[0] != 0xFF) return false;
    unsigned char marker = 0xFF;
    while (marker == 0xFF)
      if (!in.read(reinterpret_cast<char*>(&marker), 1)) return false;
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // no length
    if (marker == 0xD9 || marker == 0xDA) return false;  // end of image / start of scan before a SOF
    if (!in.read(reinterpret_cast<char*>(b), 2)) return false;
    const int len = be16(b);
    if (len < 2) return false;
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (!in.read(reinterpret_cast<char*>(b), 6)) return false;
      h->height = be16(b + 1);
      h->width = be16(b + 3);
      h->channels = b[5];
      return h->width > 0 && h->height > 0;
    }
    in.seekg(len - 2, std::ios::cur);
  }
  return false;
}

// Size and channel count from the file header (PNG, JPEG); other formats are decoded.
// Throws IoError naming the file when it is missing or unreadable.
ImageHeader read_header(const fs::path& path) {
  ImageHeader h;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      if (!fs::exists(path)) throw IoError(path.string() + ": image not found");
      throw IoError(path.string() + ": cannot open image");
    }
    if (png_header(in, &h)) return h;
    in.clear();
    if (jpeg_header(in, &h)) return h;
  }
  read_image_size(path, &h.width, &h.height, &h.channels);
  return h;
}

// ---- Paths ----

fs::path normal_folder(fs::path p) {
  p = p.lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  if (p == ".") p.clear();
  return p;
}

fs::path resolve(const fs::path& root, const std::string& raw) {
  const fs::path p(raw);
  if (p.is_absolute()) return p.lexically_normal();
  return (root / p).lexically_normal();
}

// Blender writes file_path without extension ("./train/r_0"); instant-ngp tries image extensions
// in turn, and so do we (in every layout, so our own outputs of such captures read back).
fs::path resolve_image(const fs::path& root, const std::string& raw) {
  fs::path p = resolve(root, raw);
  std::error_code ec;
  if (fs::exists(p, ec)) return p;
  static const std::set<std::string> known = {".png", ".jpg", ".jpeg", ".exr", ".bmp", ".tif", ".tiff",
                                              ".webp", ".PNG", ".JPG", ".JPEG"};
  if (!p.has_extension() || !known.count(p.extension().string())) {
    for (const char* ext : {".png", ".jpg", ".jpeg", ".exr", ".bmp", ".tif", ".tiff", ".webp", ".PNG", ".JPG", ".JPEG"}) {
      fs::path q = p;
      q += ext;
      if (fs::exists(q, ec)) return q;
    }
    p += ".png";  // so that messages name a concrete file
  }
  return p;
}

// `path` relative to `root` for writing into the JSON; absolute when it cannot be expressed so.
std::string relative_to_root(const fs::path& path, const fs::path& root) {
  if (root.empty()) return path.lexically_normal().generic_string();
  if (path.is_absolute() == root.is_absolute()) {
    const fs::path rel = path.lexically_normal().lexically_relative(root.lexically_normal());
    if (!rel.empty()) return rel.generic_string();
  }
  std::error_code ec;
  const fs::path a = fs::absolute(path, ec).lexically_normal();
  const fs::path rel = a.lexically_relative(fs::absolute(root, ec).lexically_normal());
  return rel.empty() ? a.generic_string() : rel.generic_string();
}

// ---- Keys we interpret (everything else is kept in `extra`) ----

const std::set<std::string>& intrinsic_keys() {
  static const std::set<std::string> k = {"w", "h", "fl_x", "fl_y", "cx", "cy", "camera_angle_x", "camera_angle_y",
                                          "x_fov", "y_fov", "k1", "k2", "k3", "k4", "p1", "p2", "camera_model",
                                          "is_fisheye"};
  return k;
}
const std::set<std::string>& frame_keys() {
  static const std::set<std::string> k = [] {
    std::set<std::string> s = intrinsic_keys();
    for (const char* key : {"file_path", "transform_matrix", "mask_path", "depth_file_path", "depth_path",
                            "pong_true_depth_file_path", "normal_path", "pong_mask_in_alpha"})
      s.insert(key);
    return s;
  }();
  return k;
}
const std::set<std::string>& top_keys() {
  static const std::set<std::string> k = [] {
    std::set<std::string> s = intrinsic_keys();
    for (const char* key : {"frames", "pong_metres_per_unit", "depth_unit_scale_factor", "integer_depth_scale",
                            "pong_workspace_min", "pong_workspace_max", "pong_source_layout"})
      s.insert(key);
    return s;
  }();
  return k;
}

// ---- The reader ----

struct SourceFile {
  fs::path path;
  std::string split;  // from the file name transforms_<split>.json, else empty
};

std::vector<SourceFile> find_sources(const fs::path& input) {
  std::error_code ec;
  if (!fs::exists(input, ec)) throw IoError(input.string() + ": not found");
  auto split_of = [](const fs::path& p) -> std::string {
    const std::string name = p.filename().string();
    for (const char* s : kSplits)
      if (name == std::string("transforms_") + s + ".json") return s;
    return "";
  };
  if (!fs::is_directory(input, ec)) return {{input, split_of(input)}};
  const fs::path dir = normal_folder(input);
  if (fs::exists(dir / "transforms.json", ec)) return {{dir / "transforms.json", ""}};
  std::vector<SourceFile> out;
  for (const char* s : kSplits) {
    const fs::path p = dir / (std::string("transforms_") + s + ".json");
    if (fs::exists(p, ec)) out.push_back({p, s});
  }
  if (out.empty())
    throw IoError((dir.empty() ? fs::path(".") : dir).string() +
                  ": no transforms.json (nor transforms_train.json / transforms_val.json / transforms_test.json) in "
                  "this folder");
  return out;
}

class Parser {
 public:
  Parser(const ReadOptions& options, ReadReport* report) : options_(options), report_(report) {}

  Capture run(const fs::path& input);

 private:
  // Records a problem; with no report (read_capture) an error is thrown and warnings are dropped.
  void problem(Severity severity, const fs::path& file, int frame, const std::string& message, bool io = false) {
    if (!report_) {
      if (severity == Severity::kWarning) return;
      if (io) throw IoError(message);
      throw InputError(message);
    }
    // A top-level fault is met once per frame that uses it: report it once.
    if (!seen_.insert(message).second) return;
    report_->problems.push_back({severity, file, frame, message, io});
  }
  void error(const fs::path& file, int frame, const std::string& message, bool io = false) {
    problem(Severity::kError, file, frame, message, io);
  }
  // Runs `f`; an InputError / IoError it throws (a JsonReader complaint) becomes a problem.
  template <typename F>
  bool guard(const fs::path& file, int frame, F&& f) {
    try {
      f();
      return true;
    } catch (const IoError& e) {
      error(file, frame, e.what(), true);
    } catch (const InputError& e) {
      error(file, frame, e.what());
    }
    return false;
  }

  struct FileState {
    SourceFile source;
    JsonReader doc;
    std::string layout;
    bool written_by_pong = false;  // pong_source_layout / pong_metres_per_unit present: sniff nothing
  };

  void read_frames(FileState& fs_, Capture& capture);
  void read_intrinsics(const FileState& file, const JsonReader& frame, int i, int index, Frame& out,
                       const std::optional<ImageHeader>& header, bool focal_missing_everywhere);
  void read_splits(const FileState& file, Capture& capture, size_t first, size_t last);
  void check_duplicates(const Capture& capture);
  void check_files(const Capture& capture);
  std::string frame_label(int index) const;

  const ReadOptions& options_;
  ReadReport* report_;
  std::vector<fs::path> frame_json_;
  std::vector<int> frame_index_;
  size_t num_files_ = 0;
  std::set<std::string> seen_;
};

std::string Parser::frame_label(int index) const {
  std::string label = "frames[" + std::to_string(frame_index_[index]) + "]";
  if (num_files_ > 1) label += " of " + frame_json_[index].filename().string();
  return label;
}

std::string detect_layout(const JsonReader& doc, bool* written_by_pong) {
  const Json& j = doc.raw();
  *written_by_pong = j.contains("pong_source_layout") || j.contains("pong_metres_per_unit");
  if (j.contains("pong_source_layout") && j["pong_source_layout"].is_string()) {
    const std::string l = j["pong_source_layout"];
    if (l == "nerfstudio" || l == "instant-ngp" || l == "blender") return l;
  }
  if (*written_by_pong) return "nerfstudio";
  const Json* frame0 = nullptr;
  if (j.contains("frames") && j["frames"].is_array() && !j["frames"].empty() && j["frames"][0].is_object())
    frame0 = &j["frames"][0];
  auto any = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (j.contains(k) || (frame0 && frame0->contains(k))) return true;
    return false;
  };
  if (any({"camera_model", "applied_transform", "ply_file_path", "depth_file_path", "mask_path"})) return "nerfstudio";
  if (any({"aabb_scale", "sharpness", "is_fisheye", "scale", "offset", "x_fov", "fl_x", "w"})) return "instant-ngp";
  if (j.contains("camera_angle_x")) return "blender";  // and nothing else: NeRF-synthetic
  return "nerfstudio";
}

Capture Parser::run(const fs::path& input) {
  std::vector<SourceFile> sources;
  try {
    sources = find_sources(input);
  } catch (const IoError& e) {
    error(input, -1, e.what(), true);
    return {};
  }
  num_files_ = sources.size();
  Capture capture;
  capture.root = normal_folder(sources.front().path.parent_path());
  capture.extra = Json::object();

  std::vector<FileState> files;
  for (const auto& src : sources) {
    if (report_) report_->json_files.push_back(src.path);
    std::optional<JsonReader> doc;
    guard(src.path, -1, [&] { doc = JsonReader::from_string(quote_non_finite_tokens(read_file(src.path)), src.path.string()); });
    if (!doc) continue;
    if (!doc->raw().is_object()) {
      error(src.path, -1, src.path.string() + ": expected a JSON object at the top level");
      continue;
    }
    FileState st{src, *doc, "", false};
    st.layout = detect_layout(st.doc, &st.written_by_pong);
    files.push_back(std::move(st));
  }
  if (files.empty()) return capture;
  if (report_) report_->parsed = true;
  capture.layout = sources.size() > 1 ? "blender" : files.front().layout;
  if (files.front().written_by_pong) capture.layout = files.front().layout;

  // Top-level scalars come from the first file (the Blender split files repeat them).
  const JsonReader& top = files.front().doc;
  const fs::path& top_file = files.front().source.path;
  guard(top_file, -1, [&] {
    if (auto r = top.find("pong_metres_per_unit")) {
      capture.metres_per_unit = number_field(*r);
      if (capture.metres_per_unit <= 0) r->fail("must be positive (got " + fmt(capture.metres_per_unit) + ")");
      if (report_) report_->has_metric_scale = true;
    }
  });
  bool depth_scale_given = false;
  guard(top_file, -1, [&] {
    for (const char* key : {"depth_unit_scale_factor", "integer_depth_scale"}) {
      if (auto r = top.find(key)) {
        capture.depth_unit_scale = number_field(*r);
        if (capture.depth_unit_scale <= 0) r->fail("must be positive (got " + fmt(capture.depth_unit_scale) + ")");
        depth_scale_given = true;
        break;
      }
    }
  });
  guard(top_file, -1, [&] {
    const bool has_min = top.has("pong_workspace_min"), has_max = top.has("pong_workspace_max");
    if (has_min != has_max) top.at(has_min ? "pong_workspace_max" : "pong_workspace_min");  // "missing"
    if (has_min) {
      const Eigen::Vector3d lo = top.at("pong_workspace_min").vector(3);
      const Eigen::Vector3d hi = top.at("pong_workspace_max").vector(3);
      if ((hi.array() < lo.array()).any()) top.at("pong_workspace_max").fail("below pong_workspace_min");
      capture.workspace = Eigen::AlignedBox3d(lo, hi);
    }
  });
  for (const auto& f : files) {
    for (auto it = f.doc.raw().begin(); it != f.doc.raw().end(); ++it) {
      if (top_keys().count(it.key())) continue;
      if (!capture.extra.contains(it.key())) capture.extra[it.key()] = it.value();
    }
  }

  for (auto& f : files) {
    const size_t first = capture.frames.size();
    read_frames(f, capture);
    read_splits(f, capture, first, capture.frames.size());
  }

  // nerfstudio's depth default is millimetres; ours (0.1 mm) is always written explicitly.
  if (!depth_scale_given) {
    const bool any_depth = std::any_of(capture.frames.begin(), capture.frames.end(),
                                       [](const Frame& fr) { return fr.depth_path.has_value(); });
    if (any_depth) {
      capture.depth_unit_scale = 1e-3;
      problem(Severity::kWarning, top_file, -1,
              top_file.string() + ": depth_unit_scale_factor: not given; depth maps are assumed to be in "
              "millimetres (1e-3, nerfstudio's default)");
    }
  }

  check_duplicates(capture);
  if (options_.require_files) check_files(capture);
  if (report_) {
    report_->frame_json = frame_json_;
    report_->frame_index_in_json = frame_index_;
  }
  return capture;
}

void Parser::read_frames(FileState& file, Capture& capture) {
  const fs::path& path = file.source.path;
  std::vector<JsonReader> frames;
  if (!guard(path, -1, [&] { frames = file.doc.at("frames").items(); })) return;
  if (frames.empty()) {
    error(path, -1, path.string() + ": frames: empty frame list");
    return;
  }
  // Image headers are read when the JSON lacks the size (Blender, some instant-ngp files) or, for
  // Blender, to see whether the images carry an alpha mask. A frame whose image is missing borrows
  // the size of the first readable one (check reports the missing file).
  const bool blender = file.layout == "blender" && !file.written_by_pong;
  auto size_given = [&](const JsonReader& fr, const char* key) { return fr.has(key) || file.doc.has(key); };

  std::vector<std::optional<ImageHeader>> headers(frames.size());
  std::optional<ImageHeader> common;
  std::optional<std::string> first_header_error;
  std::vector<Frame> out(frames.size());
  std::vector<bool> path_ok(frames.size(), false);
  for (size_t i = 0; i < frames.size(); ++i) {
    const JsonReader& fr = frames[i];
    if (!fr.raw().is_object()) continue;
    path_ok[i] = guard(path, int(capture.frames.size() + i), [&] {
      out[i].file_path = fr.at("file_path").string();
      if (out[i].file_path.empty()) fr.at("file_path").fail("empty");
      out[i].image_path = resolve_image(capture.root, out[i].file_path);
    });
    if (!path_ok[i]) continue;
    const bool need = blender || !size_given(fr, "w") || !size_given(fr, "h");
    if (!need) continue;
    try {
      headers[i] = read_header(out[i].image_path);
      if (!common) common = headers[i];
    } catch (const Error& e) {
      if (!first_header_error) first_header_error = e.what();
    }
  }

  // With no focal length anywhere, one error for the file says it better than one per frame.
  auto has_focal = [](const Json& j) {
    return j.is_object() && (j.contains("fl_x") || j.contains("fl_y") || j.contains("camera_angle_x") ||
                             j.contains("camera_angle_y") || j.contains("x_fov") || j.contains("y_fov"));
  };
  bool focal_missing_everywhere = !has_focal(file.doc.raw());
  for (const auto& fr : frames) focal_missing_everywhere = focal_missing_everywhere && !has_focal(fr.raw());
  if (focal_missing_everywhere)
    error(path, -1, path.string() + ": missing intrinsics: no fl_x, fl_y or camera_angle_x at the top level or in any frame");

  for (size_t i = 0; i < frames.size(); ++i) {
    const int index = int(capture.frames.size());
    frame_json_.push_back(path);
    frame_index_.push_back(int(i));
    const JsonReader& fr = frames[i];
    Frame& frame = out[i];
    frame.split = file.source.split;
    if (!fr.raw().is_object()) {
      error(path, index, path.string() + ": " + frame_label(index) + ": expected an object");
      frame.c2w_gl = Eigen::Matrix4d::Constant(std::nan(""));
      capture.frames.push_back(std::move(frame));
      continue;
    }
    // Pose. NaN until read, so that frames without a usable pose never look like duplicates.
    frame.c2w_gl = Eigen::Matrix4d::Constant(std::nan(""));
    guard(path, index, [&] {
      const JsonReader tm = fr.at("transform_matrix");
      const auto rows = tm.items();
      if (rows.size() != 3 && rows.size() != 4)
        tm.fail("expected a 4x4 matrix, got " + std::to_string(rows.size()) + " rows");
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      for (size_t r = 0; r < rows.size(); ++r) {
        const auto cells = rows[r].items();
        if (cells.size() != 4) rows[r].fail("expected 4 numbers, got " + std::to_string(cells.size()));
        for (size_t c = 0; c < 4; ++c) {
          const Json& v = cells[c].raw();
          if (v.is_null() || is_non_finite_token(v)) {
            tm.fail("contains " + (v.is_null() ? std::string("null") : v.get<std::string>()) + " (row " +
                    std::to_string(r) + ", column " + std::to_string(c) + "): not a valid transform");
          }
          m(r, c) = cells[c].number();
        }
      }
      frame.c2w_gl = m;
      const Eigen::Matrix3d R = m.block<3, 3>(0, 0);
      const double tol = options_.rigid_tolerance;
      const Eigen::RowVector4d last = m.row(3);
      if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tol)
        tm.fail("not a rigid transform (last row is [" + fmt(last[0]) + ", " + fmt(last[1]) + ", " + fmt(last[2]) +
                ", " + fmt(last[3]) + "], expected [0, 0, 0, 1])");
      const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
      if (ortho > tol) tm.fail("not a rigid transform (rotation not orthonormal, |R^T R - I| = " + fmt(ortho) + ")");
      if (R.determinant() < 0)
        tm.fail("not a rigid transform (rotation is a reflection, det R = " + fmt(R.determinant()) + ")");
    });
    // Auxiliary files.
    guard(path, index, [&] {
      if (auto r = fr.find("mask_path")) frame.mask_path = resolve(capture.root, r->string());
    });
    guard(path, index, [&] {
      if (auto r = fr.find("depth_file_path")) frame.depth_path = resolve(capture.root, r->string());
      else if (auto d = fr.find("depth_path")) frame.depth_path = resolve(capture.root, d->string());
    });
    guard(path, index, [&] {
      if (auto r = fr.find("pong_true_depth_file_path")) frame.true_depth_path = resolve(capture.root, r->string());
    });
    guard(path, index, [&] {
      if (auto r = fr.find("normal_path")) frame.normal_path = resolve(capture.root, r->string());
    });
    guard(path, index, [&] {
      if (auto r = fr.find("pong_mask_in_alpha")) frame.mask_in_alpha = r->boolean();
      else if (blender && headers[i]) frame.mask_in_alpha = headers[i]->channels == 4 || headers[i]->channels == 2;
    });
    // Intrinsics.
    std::optional<ImageHeader> header = headers[i] ? headers[i] : common;
    if (!header && path_ok[i] && (!size_given(fr, "w") || !size_given(fr, "h"))) {
      error(frame.image_path, index,
            frame.image_path.string() + ": " + frame_label(index) + ": image size unknown: w and h are not in " + path.filename().string() +
                " and no image header could be read (" + first_header_error.value_or("no image") + ")",
            true);
    } else {
      guard(path, index, [&] { read_intrinsics(file, fr, int(i), index, frame, header, focal_missing_everywhere); });
    }
    // Everything else is kept.
    frame.extra = Json::object();
    for (auto it = fr.raw().begin(); it != fr.raw().end(); ++it)
      if (!frame_keys().count(it.key()) ||
          (it.key() == "depth_path" && fr.has("depth_file_path")))  // the one we did not use
        frame.extra[it.key()] = it.value();
    capture.frames.push_back(std::move(frame));
  }
}

void Parser::read_intrinsics(const FileState& file, const JsonReader& frame, int i, int index, Frame& out,
                             const std::optional<ImageHeader>& header, bool focal_missing_everywhere) {
  const JsonReader& top = file.doc;
  // A frame's own value wins over the top-level one (nerfstudio multi-camera exports, Polycam).
  auto pick = [&](const char* key) -> std::optional<JsonReader> {
    if (auto r = frame.find(key)) return r;
    return top.find(key);
  };
  Intrinsics& k = out.intrinsics;
  auto size = [&](const char* key, int from_header) {
    if (auto r = pick(key)) {
      const int64_t v = r->integer();
      if (v <= 0) r->fail("must be positive (got " + std::to_string(v) + ")");
      return int(v);
    }
    return from_header;
  };
  k.width = size("w", header ? header->width : 0);
  k.height = size("h", header ? header->height : 0);

  // Focal length per axis, frame level first, then top level; within a level instant-ngp's order:
  // x_fov (degrees), fl_x, camera_angle_x (radians).
  auto focal = [&](const JsonReader& level, char axis, int pixels) -> std::optional<double> {
    const std::string a(1, axis);
    if (auto r = level.find(a + "_fov")) {
      const double deg = number_field(*r);
      if (!(deg > 0 && deg < 180)) r->fail("field of view must be in (0, 180) degrees (got " + fmt(deg) + ")");
      return 0.5 * pixels / std::tan(0.5 * deg * M_PI / 180.0);
    }
    if (auto r = level.find("fl_" + a)) {
      const double f = number_field(*r);
      if (!(f > 0)) r->fail("focal length must be positive (got " + fmt(f) + ")");
      return f;
    }
    if (auto r = level.find("camera_angle_" + a)) {
      const double angle = number_field(*r);
      if (!(angle > 0 && angle < M_PI)) r->fail("must be in (0, pi) radians (got " + fmt(angle) + ")");
      return 0.5 * pixels / std::tan(0.5 * angle);
    }
    return std::nullopt;
  };
  std::optional<double> fx = focal(frame, 'x', k.width), fy = focal(frame, 'y', k.height);
  if (!fx) fx = focal(top, 'x', k.width);
  if (!fy) fy = focal(top, 'y', k.height);
  if (!fx && !fy) {
    if (focal_missing_everywhere) return;  // reported once for the whole file
    frame.fail("missing intrinsics: no fl_x, fl_y or camera_angle_x in the frame or at the top level");
  }
  k.fx = fx ? *fx : *fy;
  k.fy = fy ? *fy : *fx;
  auto number = [&](const char* key, double fallback) {
    if (auto r = pick(key)) return number_field(*r);
    return fallback;
  };
  k.cx = number("cx", 0.5 * k.width);
  k.cy = number("cy", 0.5 * k.height);
  k.k1 = number("k1", 0);
  k.k2 = number("k2", 0);
  k.k3 = number("k3", 0);
  k.k4 = number("k4", 0);
  k.p1 = number("p1", 0);
  k.p2 = number("p2", 0);
  if (auto r = pick("camera_model")) {
    const std::string m = r->string();
    if (m == "PINHOLE" || m == "SIMPLE_PINHOLE") k.model = CameraModel::kPinhole;
    else if (m == "OPENCV") k.model = CameraModel::kOpenCV;
    else if (m == "OPENCV_FISHEYE") k.model = CameraModel::kOpenCVFisheye;
    else r->fail("unsupported camera model '" + m + "' (supported: PINHOLE, SIMPLE_PINHOLE, OPENCV, OPENCV_FISHEYE)");
    if (k.model == CameraModel::kPinhole && k.distorted()) {
      // nerfstudio applies the coefficients of a "PINHOLE" camera as OpenCV distortion; so do we.
      k.model = CameraModel::kOpenCV;
      problem(Severity::kWarning, file.source.path, index,
              r->file() + ": " + r->field() + ": PINHOLE with non-zero distortion coefficients: read as OPENCV");
    }
  } else {
    bool fisheye = false;
    if (auto r = pick("is_fisheye")) fisheye = r->boolean();
    k.model = fisheye ? CameraModel::kOpenCVFisheye : (k.distorted() ? CameraModel::kOpenCV : CameraModel::kPinhole);
  }
  if (k.model == CameraModel::kOpenCVFisheye && (k.p1 != 0 || k.p2 != 0))
    problem(Severity::kWarning, file.source.path, index,
            file.source.path.string() + ": frames[" + std::to_string(i) +
                "]: p1 / p2 are non-zero but OPENCV_FISHEYE has no tangential distortion: they are ignored");
}

void Parser::read_splits(const FileState& file, Capture& capture, size_t first, size_t last) {
  // nerfstudio's {train,val,test}_filenames lists become per-frame splits when every name matches
  // exactly one frame and no frame is listed twice; otherwise the lists stay in `extra` untouched.
  const Json& j = file.doc.raw();
  bool any = false;
  for (const char* s : kSplits) any = any || j.contains(std::string(s) + "_filenames");
  if (!any) return;
  std::map<fs::path, std::vector<size_t>> by_path;
  for (size_t i = first; i < last; ++i) {
    const Frame& f = capture.frames[i];
    if (f.file_path.empty()) continue;
    by_path[resolve(capture.root, f.file_path)].push_back(i);
    if (f.image_path != resolve(capture.root, f.file_path)) by_path[f.image_path].push_back(i);
  }
  std::vector<std::string> split(last - first);
  for (const char* s : kSplits) {
    const std::string key = std::string(s) + "_filenames";
    if (!j.contains(key)) continue;
    if (!j[key].is_array()) return;
    for (const auto& name : j[key]) {
      if (!name.is_string()) return;
      auto it = by_path.find(resolve(capture.root, name.get<std::string>()));
      if (it == by_path.end() || it->second.size() != 1) return;
      std::string& dst = split[it->second.front() - first];
      if (!dst.empty()) return;
      dst = s;
    }
  }
  for (size_t i = first; i < last; ++i) capture.frames[i].split = split[i - first];
  for (const char* s : kSplits) capture.extra.erase(std::string(s) + "_filenames");
}

void Parser::check_duplicates(const Capture& capture) {
  // Within one split only: nerfstudio lists may put one image in val and test on purpose.
  std::map<std::pair<std::string, fs::path>, int> seen_image;
  for (int i = 0; i < int(capture.frames.size()); ++i) {
    const Frame& f = capture.frames[i];
    if (f.file_path.empty()) continue;
    auto [it, inserted] = seen_image.emplace(std::make_pair(f.split, f.image_path), i);
    if (!inserted)
      error(frame_json_[i], i,
            frame_json_[i].string() + ": " + frame_label(i) + ".file_path: same image as " + frame_label(it->second) +
                " (" + f.file_path + "): duplicate frame");
  }
  for (int i = 0; i < int(capture.frames.size()); ++i) {
    const Frame& a = capture.frames[i];
    if (!a.c2w_gl.allFinite()) continue;
    for (int j = 0; j < i; ++j) {
      const Frame& b = capture.frames[j];
      if (b.split != a.split || !b.c2w_gl.allFinite()) continue;
      const double scale = 1.0 + a.c2w_gl.block<3, 1>(0, 3).cwiseAbs().maxCoeff();
      if ((a.c2w_gl - b.c2w_gl).cwiseAbs().maxCoeff() <= 1e-9 * scale) {
        error(frame_json_[i], i,
              frame_json_[i].string() + ": " + frame_label(i) + ".transform_matrix: same pose as " + frame_label(j) +
                  ": duplicate frame");
        break;
      }
    }
  }
}

void Parser::check_files(const Capture& capture) {
  std::error_code ec;
  for (int i = 0; i < int(capture.frames.size()); ++i) {
    const Frame& f = capture.frames[i];
    auto need = [&](const std::optional<fs::path>& p, const char* what) {
      if (!p || p->empty()) return;
      if (!fs::is_regular_file(*p, ec))
        error(*p, i, p->string() + ": " + frame_label(i) + ": " + what + (fs::exists(*p, ec) ? " is not a file" : " not found"),
              true);
    };
    if (!f.file_path.empty()) need(f.image_path, "image");
    need(f.mask_path, "mask");
    need(f.depth_path, "depth map");
    need(f.true_depth_path, "true depth map");
    need(f.normal_path, "normal map");
  }
}

// ---- Writer helpers ----

void put_distortion(Json& j, const Intrinsics& k) {
  switch (k.model) {
    case CameraModel::kOpenCV:
      j["k1"] = k.k1, j["k2"] = k.k2, j["p1"] = k.p1, j["p2"] = k.p2;
      if (k.k3 != 0) j["k3"] = k.k3;
      if (k.k4 != 0) j["k4"] = k.k4;
      break;
    case CameraModel::kOpenCVFisheye:
      j["k1"] = k.k1, j["k2"] = k.k2, j["k3"] = k.k3, j["k4"] = k.k4;
      if (k.p1 != 0) j["p1"] = k.p1;
      if (k.p2 != 0) j["p2"] = k.p2;
      break;
    case CameraModel::kPinhole:
      for (const auto& [name, v] : std::initializer_list<std::pair<const char*, double>>{
               {"k1", k.k1}, {"k2", k.k2}, {"k3", k.k3}, {"k4", k.k4}, {"p1", k.p1}, {"p2", k.p2}})
        if (v != 0) j[name] = v;
      break;
  }
}

}  // namespace

std::string camera_model_name(CameraModel model) {
  switch (model) {
    case CameraModel::kPinhole: return "PINHOLE";
    case CameraModel::kOpenCV: return "OPENCV";
    case CameraModel::kOpenCVFisheye: return "OPENCV_FISHEYE";
  }
  return "PINHOLE";
}

fs::path find_transforms_file(const fs::path& file_or_folder) { return find_sources(file_or_folder).front().path; }

Capture read_capture(const fs::path& file_or_folder, const ReadOptions& options) {
  Parser parser(options, nullptr);
  return parser.run(file_or_folder);
}

Capture read_capture_lenient(const fs::path& file_or_folder, const ReadOptions& options, ReadReport* report) {
  ReadReport local;
  if (!report) report = &local;
  *report = ReadReport{};
  Parser parser(options, report);
  try {
    return parser.run(file_or_folder);
  } catch (const Error& e) {  // not expected: every step is guarded; keep the promise not to throw
    report->problems.push_back({Severity::kError, file_or_folder, -1, e.what(), false});
    return {};
  }
}

Json capture_to_json(const Capture& c) {
  if (c.frames.empty()) throw InputError("capture: no frames to write");
  if (!(c.metres_per_unit > 0) || !std::isfinite(c.metres_per_unit))
    throw InputError("capture: metres_per_unit must be positive and finite (got " + fmt(c.metres_per_unit) + ")");
  if (!(c.depth_unit_scale > 0) || !std::isfinite(c.depth_unit_scale))
    throw InputError("capture: depth_unit_scale must be positive and finite (got " + fmt(c.depth_unit_scale) + ")");
  if (!c.extra.is_object()) throw InputError("capture: extra must be a JSON object");

  Json out = Json::object();
  for (auto it = c.extra.begin(); it != c.extra.end(); ++it)
    if (!top_keys().count(it.key())) out[it.key()] = it.value();

  const bool any_split = std::any_of(c.frames.begin(), c.frames.end(), [](const Frame& f) { return !f.split.empty(); });
  if (any_split)
    for (const char* s : kSplits) out.erase(std::string(s) + "_filenames");

  // A group is written once at the top level when every frame agrees, else in every frame.
  const Intrinsics& k0 = c.frames.front().intrinsics;
  auto uniform = [&](auto&& same) {
    return std::all_of(c.frames.begin(), c.frames.end(), [&](const Frame& f) { return same(f.intrinsics, k0); });
  };
  const bool u_w = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.width == b.width; });
  const bool u_h = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.height == b.height; });
  const bool u_fx = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.fx == b.fx; });
  const bool u_fy = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.fy == b.fy; });
  const bool u_cx = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.cx == b.cx; });
  const bool u_cy = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.cy == b.cy; });
  const bool u_model = uniform([](const Intrinsics& a, const Intrinsics& b) { return a.model == b.model; });
  const bool u_dist = u_model && uniform([](const Intrinsics& a, const Intrinsics& b) {
                        return a.k1 == b.k1 && a.k2 == b.k2 && a.k3 == b.k3 && a.k4 == b.k4 && a.p1 == b.p1 && a.p2 == b.p2;
                      });
  auto put_intrinsics = [&](Json& j, const Intrinsics& k, bool top) {
    if (u_w == top) j["w"] = k.width;
    if (u_h == top) j["h"] = k.height;
    if (u_fx == top) j["fl_x"] = k.fx;
    if (u_fy == top) j["fl_y"] = k.fy;
    if (u_cx == top) j["cx"] = k.cx;
    if (u_cy == top) j["cy"] = k.cy;
    if (u_model == top) j["camera_model"] = camera_model_name(k.model);
    if (u_dist == top) put_distortion(j, k);
  };
  put_intrinsics(out, k0, true);

  out["pong_metres_per_unit"] = c.metres_per_unit;
  out["depth_unit_scale_factor"] = c.depth_unit_scale;
  if (c.workspace) {
    out["pong_workspace_min"] = to_json_vector(c.workspace->min());
    out["pong_workspace_max"] = to_json_vector(c.workspace->max());
  }
  if (c.layout != "nerfstudio") out["pong_source_layout"] = c.layout;

  Json frames = Json::array();
  std::map<std::string, Json> split_lists;
  for (size_t i = 0; i < c.frames.size(); ++i) {
    const Frame& f = c.frames[i];
    const std::string where = "capture: frames[" + std::to_string(i) + "]";
    const Intrinsics& k = f.intrinsics;
    if (!f.c2w_gl.allFinite()) throw InputError(where + ".transform_matrix: not finite: refusing to write");
    if (!(std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy) &&
          std::isfinite(k.k1) && std::isfinite(k.k2) && std::isfinite(k.k3) && std::isfinite(k.k4) &&
          std::isfinite(k.p1) && std::isfinite(k.p2)))
      throw InputError(where + ": intrinsics not finite: refusing to write");
    if (!f.extra.is_object()) throw InputError(where + ": extra must be a JSON object");
    Json j = Json::object();
    for (auto it = f.extra.begin(); it != f.extra.end(); ++it)
      if (!frame_keys().count(it.key()) || it.key() == "depth_path") j[it.key()] = it.value();
    std::string file_path = f.file_path;
    if (file_path.empty()) {
      if (f.image_path.empty()) throw InputError(where + ": neither file_path nor image_path is set");
      file_path = relative_to_root(f.image_path, c.root);
    }
    j["file_path"] = file_path;
    j["transform_matrix"] = to_json(f.c2w_gl);
    if (f.mask_path) j["mask_path"] = relative_to_root(*f.mask_path, c.root);
    if (f.depth_path) j["depth_file_path"] = relative_to_root(*f.depth_path, c.root);
    if (f.true_depth_path) j["pong_true_depth_file_path"] = relative_to_root(*f.true_depth_path, c.root);
    if (f.normal_path) j["normal_path"] = relative_to_root(*f.normal_path, c.root);
    if (f.mask_in_alpha) j["pong_mask_in_alpha"] = true;
    put_intrinsics(j, k, false);
    if (!f.split.empty()) {
      if (f.split != "train" && f.split != "val" && f.split != "test")
        throw InputError(where + ".split: unknown split '" + f.split + "' (train, val or test)");
      split_lists[f.split].push_back(file_path);
    }
    frames.push_back(std::move(j));
  }
  for (auto& [name, list] : split_lists) out[name + "_filenames"] = std::move(list);
  out["frames"] = std::move(frames);
  return out;
}

void write_capture(const Capture& capture, const fs::path& transforms_json_path) {
  write_json_atomic(transforms_json_path, capture_to_json(capture), 2);
}

bool same_capture(const Capture& a, const Capture& b, std::string* difference) {
  auto differ = [&](const std::string& what) {
    if (difference) *difference = what + " differs";
    return false;
  };
  if (a.root != b.root) return differ("root (" + a.root.string() + " vs " + b.root.string() + ")");
  if (a.layout != b.layout) return differ("layout (" + a.layout + " vs " + b.layout + ")");
  if (a.metres_per_unit != b.metres_per_unit) return differ("metres_per_unit");
  if (a.depth_unit_scale != b.depth_unit_scale) return differ("depth_unit_scale");
  if (a.workspace.has_value() != b.workspace.has_value()) return differ("workspace");
  if (a.workspace && (a.workspace->min() != b.workspace->min() || a.workspace->max() != b.workspace->max()))
    return differ("workspace");
  if (a.extra != b.extra) return differ("extra (" + a.extra.dump() + " vs " + b.extra.dump() + ")");
  if (a.frames.size() != b.frames.size()) return differ("number of frames");
  for (size_t i = 0; i < a.frames.size(); ++i) {
    const Frame& x = a.frames[i];
    const Frame& y = b.frames[i];
    const std::string f = "frames[" + std::to_string(i) + "].";
    if (x.file_path != y.file_path) return differ(f + "file_path (" + x.file_path + " vs " + y.file_path + ")");
    if (x.image_path != y.image_path) return differ(f + "image_path (" + x.image_path.string() + " vs " + y.image_path.string() + ")");
    if (!(x.intrinsics == y.intrinsics)) return differ(f + "intrinsics");
    if (x.c2w_gl != y.c2w_gl) return differ(f + "c2w_gl");
    if (x.mask_path != y.mask_path) return differ(f + "mask_path");
    if (x.depth_path != y.depth_path) return differ(f + "depth_path");
    if (x.true_depth_path != y.true_depth_path) return differ(f + "true_depth_path");
    if (x.normal_path != y.normal_path) return differ(f + "normal_path");
    if (x.mask_in_alpha != y.mask_in_alpha) return differ(f + "mask_in_alpha");
    if (x.split != y.split) return differ(f + "split");
    if (x.extra != y.extra) return differ(f + "extra (" + x.extra.dump() + " vs " + y.extra.dump() + ")");
  }
  return true;
}

}  // namespace pong::capture
