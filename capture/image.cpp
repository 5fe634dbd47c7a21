#include "capture/image.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <cstring>

#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::capture {
namespace {

cv::Mat decode(const std::filesystem::path& path, int flags) {
  if (!std::filesystem::exists(path)) throw IoError(path.string() + ": image not found");
  cv::Mat m = cv::imread(path.string(), flags);
  if (m.empty()) throw IoError(path.string() + ": cannot decode image");
  return m;
}

template <typename T>
std::vector<uchar> encode(const std::filesystem::path& path, const Image<T>& image, int cv_type) {
  if (image.empty() || image.width <= 0 || image.height <= 0)
    throw IoError(path.string() + ": refusing to write an empty image");
  cv::Mat m(image.height, image.width, CV_MAKETYPE(cv_type, image.channels), const_cast<T*>(image.data.data()));
  cv::Mat bgr;
  if (image.channels == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  else if (image.channels == 4) cv::cvtColor(m, bgr, cv::COLOR_RGBA2BGRA);
  else bgr = m;
  std::string ext = path.extension().string();
  if (ext.empty()) ext = ".png";
  std::vector<uchar> bytes;
  if (!cv::imencode(ext, bgr, bytes)) throw IoError(path.string() + ": cannot encode image as " + ext);
  return bytes;
}

}  // namespace

ImageU8 read_image(const std::filesystem::path& path, int channels) {
  cv::Mat m = decode(path, cv::IMREAD_UNCHANGED);
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  if (m.depth() != CV_8U) throw InputError(path.string() + ": unsupported pixel type (need 8 or 16 bit)");
  cv::Mat out;
  const int c = m.channels();
  if (channels == 1) {
    if (c == 1) out = m;
    else cv::cvtColor(m, out, c == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  } else if (channels == 3) {
    if (c == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2RGB);
    else cv::cvtColor(m, out, c == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  } else if (channels == 4) {
    if (c == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2RGBA);
    else cv::cvtColor(m, out, c == 4 ? cv::COLOR_BGRA2RGBA : cv::COLOR_BGR2RGBA);
  } else {
    throw InputError(path.string() + ": cannot read with " + std::to_string(channels) + " channels");
  }
  ImageU8 img(out.cols, out.rows, channels);
  for (int y = 0; y < out.rows; ++y)
    std::memcpy(&img.at(0, y), out.ptr(y), size_t(out.cols) * channels);
  return img;
}

void read_image_size(const std::filesystem::path& path, int* width, int* height, int* channels) {
  cv::Mat m = decode(path, cv::IMREAD_UNCHANGED);
  *width = m.cols;
  *height = m.rows;
  if (channels) *channels = m.channels();
}

ImageU16 read_image_u16(const std::filesystem::path& path) {
  cv::Mat m = decode(path, cv::IMREAD_UNCHANGED);
  if (m.depth() != CV_16U || m.channels() != 1)
    throw InputError(path.string() + ": expected a 16-bit single-channel depth image");
  ImageU16 img(m.cols, m.rows, 1);
  for (int y = 0; y < m.rows; ++y) std::memcpy(&img.at(0, y), m.ptr(y), size_t(m.cols) * 2);
  return img;
}

void write_image_atomic(const std::filesystem::path& path, const ImageU8& image) {
  const auto bytes = encode(path, image, CV_8U);
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void write_image_atomic(const std::filesystem::path& path, const ImageU16& image) {
  if (image.channels != 1) throw IoError(path.string() + ": 16-bit images must have one channel");
  const auto bytes = encode(path, image, CV_16U);
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace pong::capture
