#include <GL/osmesa.h>

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "execute/render_internal.h"

namespace pong::execute {

struct OffscreenRenderer::Impl {
  OSMesaContext gl = nullptr;
  std::vector<unsigned char> colour_buffer;  // OSMesa's window-system framebuffer (unused by mjFB_OFFSCREEN)
  int width = 0, height = 0;
  mjvScene scene;
  mjrContext context;
  mjvOption option;
  mjvCamera camera;
};

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width < 16 || height < 16 || width > m->vis.global.offwidth || height > m->vis.global.offheight)
    throw InputError("frames: size " + std::to_string(width) + "x" + std::to_string(height) + " outside 16.." +
                     std::to_string(m->vis.global.offwidth) + "x" + std::to_string(m->vis.global.offheight));
  Impl& r = *impl_;
  r.width = width;
  r.height = height;
  r.gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 8, nullptr);
  if (!r.gl) throw ResourceError("frames: OSMesaCreateContextExt failed (headless OpenGL unavailable)");
  r.colour_buffer.resize(static_cast<size_t>(width) * height * 4);
  if (!OSMesaMakeCurrent(r.gl, r.colour_buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(r.gl);
    throw ResourceError("frames: OSMesaMakeCurrent failed");
  }
  mjv_defaultScene(&r.scene);
  mjr_defaultContext(&r.context);
  mjv_defaultOption(&r.option);
  mjv_defaultCamera(&r.camera);
  mjv_makeScene(m, &r.scene, 4000);
  mjr_makeContext(m, &r.context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &r.context);
  if (r.context.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&r.context);
    mjv_freeScene(&r.scene);
    OSMesaDestroyContext(r.gl);
    throw ResourceError("frames: MuJoCo's offscreen framebuffer is not available");
  }
}

OffscreenRenderer::~OffscreenRenderer() {
  mjr_freeContext(&impl_->context);
  mjv_freeScene(&impl_->scene);
  OSMesaDestroyContext(impl_->gl);
}

void OffscreenRenderer::render_png(const mjModel* m, mjData* d, const Eigen::Vector3d& lookat, double distance,
                                   double azimuth_deg, double elevation_deg, const std::filesystem::path& png) {
  Impl& r = *impl_;
  r.camera.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) r.camera.lookat[k] = lookat[k];
  r.camera.distance = distance;
  r.camera.azimuth = azimuth_deg;
  r.camera.elevation = elevation_deg;
  mjv_updateScene(m, d, &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
  const mjrRect viewport{0, 0, r.width, r.height};
  mjr_render(viewport, &r.scene, &r.context);
  std::vector<unsigned char> rgb(static_cast<size_t>(r.width) * r.height * 3);
  mjr_readPixels(rgb.data(), nullptr, viewport, &r.context);
  // OpenGL rows run bottom-up; OpenCV wants top-down BGR.
  cv::Mat img(r.height, r.width, CV_8UC3);
  for (int y = 0; y < r.height; ++y) {
    const unsigned char* src = rgb.data() + static_cast<size_t>(r.height - 1 - y) * r.width * 3;
    unsigned char* dst = img.ptr<unsigned char>(y);
    for (int x = 0; x < r.width; ++x) {
      dst[3 * x] = src[3 * x + 2];
      dst[3 * x + 1] = src[3 * x + 1];
      dst[3 * x + 2] = src[3 * x];
    }
  }
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw IoError(png.string() + ": PNG encoding failed");
  write_file_atomic(png, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace pong::execute
