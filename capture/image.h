// Plain image types for the pipeline (OpenCV stays inside .cpp files), and PNG/JPEG I/O.
// Pixels are row-major, interleaved channels, row 0 at the top of the image.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace pong::capture {

template <typename T>
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<T> data;  // height * width * channels

  Image() = default;
  Image(int w, int h, int c, T fill = T{}) : width(w), height(h), channels(c), data(size_t(w) * h * c, fill) {}
  T& at(int x, int y, int c = 0) { return data[(size_t(y) * width + x) * channels + c]; }
  const T& at(int x, int y, int c = 0) const { return data[(size_t(y) * width + x) * channels + c]; }
  bool empty() const { return data.empty(); }
};

using ImageU8 = Image<uint8_t>;    // RGB(A) or mask
using ImageU16 = Image<uint16_t>;  // depth counts
using ImageF = Image<float>;

// Reads an image file. `channels` 3 gives RGB (alpha dropped), 4 RGBA (opaque alpha added if
// absent), 1 grey. Throws IoError naming the file if missing or undecodable.
ImageU8 read_image(const std::filesystem::path& path, int channels = 3);
// Reads only the size of an image (decodes it; OpenCV has no header-only read). Throws like read_image.
void read_image_size(const std::filesystem::path& path, int* width, int* height, int* channels);
// Reads a 16-bit single-channel PNG (depth). Throws IoError / InputError (wrong bit depth).
ImageU16 read_image_u16(const std::filesystem::path& path);

// Writes PNG (or JPEG by extension) through a temporary file + rename. Channels 1, 3 (RGB) or 4 (RGBA).
void write_image_atomic(const std::filesystem::path& path, const ImageU8& image);
void write_image_atomic(const std::filesystem::path& path, const ImageU16& image);

}  // namespace pong::capture
