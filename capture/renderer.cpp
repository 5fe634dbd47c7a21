#include "capture/renderer.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <vector>

#include "datasets/core/error.h"
#include "datasets/core/random.h"

namespace pong::capture {
namespace {

constexpr unsigned kObjectGeom = 0;
constexpr unsigned kTableGeom = 1;

uint8_t to_srgb8(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
  return static_cast<uint8_t>(std::lround(s * 255.0f));
}

// Table albedo: a two-tone checkerboard of 2 cm squares with fine grain, so the background has
// texture for pose estimation but stays distinct from objects.
Eigen::Vector3f table_albedo(double x, double y) {
  const int cx = static_cast<int>(std::floor(x / 0.02)), cy = static_cast<int>(std::floor(y / 0.02));
  const bool dark = ((cx + cy) & 1) != 0;
  const float grain = 0.06f * static_cast<float>(std::sin(x * 900.0 + 3.0 * std::sin(y * 170.0)));
  Eigen::Vector3f base = dark ? Eigen::Vector3f(0.36f, 0.25f, 0.16f) : Eigen::Vector3f(0.58f, 0.44f, 0.30f);
  return (base * (1.0f + grain)).cwiseMax(0.0f);
}

struct Hit {
  bool any = false;
  unsigned geom = RTC_INVALID_GEOMETRY_ID;
  double t = 0;
  Eigen::Vector3d point, normal;  // shading normal (outward, faces the ray)
  Eigen::Vector3f albedo;
};

}  // namespace

void RenderOptions::check() const {
  if (samples_per_pixel != 1 && samples_per_pixel != 4)
    throw InputError("render: samples_per_pixel: must be 1 or 4, got " + std::to_string(samples_per_pixel));
  if (!std::isfinite(table_z)) throw InputError("render: table_z: not finite");
  if (!(table_half_extent_m > 0)) throw InputError("render: table_half_extent_m: must be positive");
  if (!(image_noise_sigma >= 0) || !std::isfinite(image_noise_sigma))
    throw InputError("render: image_noise_sigma: must be >= 0");
  if (key_light_dir.norm() < 1e-9 || fill_light_dir.norm() < 1e-9)
    throw InputError("render: light directions must be non-zero");
  if (ambient < 0 || key_intensity < 0 || fill_intensity < 0)
    throw InputError("render: light intensities must be >= 0");
}

struct Renderer::Impl {
  RenderOptions opt;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> vertex_normals;
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> colors;
  std::vector<Eigen::Vector3f> face_normals;
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> faces;
  double scene_scale = 1.0;  // for ray offsets

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  Hit trace(const Eigen::Vector3d& org, const Eigen::Vector3d& dir) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = float(org.x()); rh.ray.org_y = float(org.y()); rh.ray.org_z = float(org.z());
    rh.ray.dir_x = float(dir.x()); rh.ray.dir_y = float(dir.y()); rh.ray.dir_z = float(dir.z());
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xffffffffu;
    rh.ray.flags = 0;
    rh.ray.time = 0.0f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    Hit h;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
    h.any = true;
    h.geom = rh.hit.geomID;
    h.t = rh.ray.tfar;
    h.point = org + h.t * dir;
    if (h.geom == kTableGeom) {
      h.normal = Eigen::Vector3d::UnitZ();
      if (dir.z() > 0) h.normal = -h.normal;  // seen from below
      h.albedo = table_albedo(h.point.x(), h.point.y());
      return h;
    }
    const unsigned f = rh.hit.primID;
    const float u = rh.hit.u, v = rh.hit.v, w = 1.0f - u - v;  // p = w v0 + u v1 + v v2
    const int i0 = faces(f, 0), i1 = faces(f, 1), i2 = faces(f, 2);
    Eigen::Vector3f n = w * vertex_normals.row(i0) + u * vertex_normals.row(i1) + v * vertex_normals.row(i2);
    const Eigen::Vector3f ng = face_normals[f];
    // Interpolated normals can tilt away from the viewer at silhouettes; fall back to the face's.
    if (n.squaredNorm() < 1e-20f || n.dot(dir.cast<float>()) > 0) n = ng;
    h.normal = n.normalized().cast<double>();
    h.albedo = colors.rows() > 0 ? Eigen::Vector3f(w * colors.row(i0) + u * colors.row(i1) + v * colors.row(i2))
                                 : opt.object_grey;
    return h;
  }

  bool occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = float(org.x()); r.org_y = float(org.y()); r.org_z = float(org.z());
    r.dir_x = float(dir.x()); r.dir_y = float(dir.y()); r.dir_z = float(dir.z());
    r.tnear = 0.0f;
    r.tfar = std::numeric_limits<float>::infinity();
    r.mask = 0xffffffffu;
    r.flags = 0;
    r.time = 0.0f;
    rtcOccluded1(scene, &ctx, &r);
    return r.tfar < 0;  // Embree sets tfar = -inf on a hit
  }

  Eigen::Vector3f shade(const Hit& h) const {
    if (!h.any) return opt.background;
    const Eigen::Vector3d key = opt.key_light_dir.normalized(), fill = opt.fill_light_dir.normalized();
    double light = opt.ambient;
    const double nk = h.normal.dot(key);
    if (nk > 0) {
      const Eigen::Vector3d origin = h.point + h.normal * (1e-5 * scene_scale);
      if (!opt.shadows || !occluded(origin, key)) light += opt.key_intensity * nk;
    }
    light += opt.fill_intensity * std::max(0.0, h.normal.dot(fill));
    return h.albedo * static_cast<float>(light);
  }
};

Renderer::Renderer(const TriangleMesh& mesh, const RenderOptions& options) : impl_(std::make_unique<Impl>()) {
  options.check();
  auto& m = *impl_;
  m.opt = options;
  if (mesh.num_faces() == 0 || mesh.num_vertices() < 3) throw InputError("render: the mesh has no triangles");
  if (!mesh.vertices.allFinite()) throw InputError("render: the mesh has non-finite vertices");
  if (mesh.faces.minCoeff() < 0 || mesh.faces.maxCoeff() >= mesh.num_vertices())
    throw InputError("render: the mesh has face indices out of range");
  m.faces = mesh.faces;
  if (mesh.has_colors()) m.colors = mesh.colors;

  // Area-weighted vertex normals for smooth shading; faces are CCW seen from outside.
  const Eigen::Index nv = mesh.num_vertices(), nf = mesh.num_faces();
  m.vertex_normals.setZero(nv, 3);
  m.face_normals.resize(nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);  // length = 2 x area
    for (int k = 0; k < 3; ++k) m.vertex_normals.row(mesh.faces(f, k)) += n.cast<float>().transpose();
    const double len = n.norm();
    m.face_normals[f] = len > 0 ? Eigen::Vector3f((n / len).cast<float>()) : Eigen::Vector3f::UnitZ();
  }
  for (Eigen::Index i = 0; i < nv; ++i) {
    const float len = m.vertex_normals.row(i).norm();
    if (len > 0) m.vertex_normals.row(i) /= len;
  }
  m.scene_scale = std::max(1e-3, (mesh.bbox_max() - mesh.bbox_min()).norm());

  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw Error("render: cannot create an Embree device");
  m.scene = rtcNewScene(m.device);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  auto* ib = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nf));
  for (Eigen::Index i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(mesh.vertices(i, k));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ib[3 * f + k] = static_cast<unsigned>(mesh.faces(f, k));
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(m.scene, geom, kObjectGeom);
  rtcReleaseGeometry(geom);

  if (options.table) {
    const float h = static_cast<float>(options.table_half_extent_m), z = static_cast<float>(options.table_z);
    RTCGeometry table = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* tv = static_cast<float*>(
        rtcSetNewGeometryBuffer(table, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
    auto* ti = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(table, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2));
    const float corners[12] = {-h, -h, z, h, -h, z, h, h, z, -h, h, z};
    std::copy(corners, corners + 12, tv);
    const unsigned tris[6] = {0, 1, 2, 0, 2, 3};
    std::copy(tris, tris + 6, ti);
    rtcCommitGeometry(table);
    rtcAttachGeometryByID(m.scene, table, kTableGeom);
    rtcReleaseGeometry(table);
  }
  rtcCommitScene(m.scene);
  if (rtcGetDeviceError(m.device) != RTC_ERROR_NONE) throw Error("render: Embree failed to build the scene");
}

Renderer::~Renderer() = default;

const RenderOptions& Renderer::options() const { return impl_->opt; }

RenderedView Renderer::render(const Intrinsics& k, const Eigen::Matrix4d& c2w_gl, int view_index) const {
  if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0))
    throw InputError("render: intrinsics: image size and focal lengths must be positive");
  if (k.distorted()) throw InputError("render: intrinsics: distorted cameras are not supported (pinhole only)");
  if (!c2w_gl.allFinite()) throw InputError("render: camera pose is not finite");
  const auto& m = *impl_;
  const int W = k.width, H = k.height;
  RenderedView out{ImageU8(W, H, 3), ImageU8(W, H, 1), ImageF(W, H, 1), ImageF(W, H, 3)};
  const Eigen::Matrix3d R = c2w_gl.block<3, 3>(0, 0);
  const Eigen::Vector3d eye = c2w_gl.block<3, 1>(0, 3);
  const Eigen::Vector3d forward = -R.col(2);  // OpenGL cameras look down -z
  // Pixel (u, v) (top-left origin) -> ray direction in OpenGL camera axes: x right, y up, -z forward.
  auto ray_dir = [&](double u, double v) {
    const Eigen::Vector3d d_cam((u - k.cx) / k.fx, -(v - k.cy) / k.fy, -1.0);
    return (R * d_cam).normalized();
  };
  static constexpr double kOffsets[4][2] = {{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}};
  const uint64_t view_key = mix64(m.opt.seed ^ mix64(static_cast<uint64_t>(view_index) + 0x1234567ULL));

  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      for (int x = 0; x < W; ++x) {
        const Eigen::Vector3d dc = ray_dir(x + 0.5, y + 0.5);
        const Hit centre = m.trace(eye, dc);
        if (centre.any) {
          out.mask.at(x, y) = centre.geom == kObjectGeom ? 255 : 0;
          out.depth.at(x, y) = static_cast<float>(centre.t * dc.dot(forward));
          for (int c = 0; c < 3; ++c) out.normal.at(x, y, c) = static_cast<float>(centre.normal[c]);
        }
        Eigen::Vector3f colour;
        if (m.opt.samples_per_pixel == 1) {
          colour = m.shade(centre);
        } else {
          colour.setZero();
          for (const auto& o : kOffsets) colour += m.shade(m.trace(eye, ray_dir(x + o[0], y + o[1])));
          colour *= 0.25f;
        }
        for (int c = 0; c < 3; ++c) {
          double value = to_srgb8(colour[c]);
          if (m.opt.image_noise_sigma > 0) {
            const uint64_t key = view_key ^ mix64((static_cast<uint64_t>(y) * W + x) * 3 + c);
            value = std::clamp(std::round(value + m.opt.image_noise_sigma * normal_from_key(key)), 0.0, 255.0);
          }
          out.rgb.at(x, y, c) = static_cast<uint8_t>(value);
        }
      }
    }
  });
  return out;
}

}  // namespace pong::capture
