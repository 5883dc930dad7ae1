#include "host/render/image_io.h"

#include "host/core/file_util.h"

#include <algorithm>
#include <cmath>

// stb as internal (static) functions of this file only: other libraries of the program (tinygltf)
// carry their own stb, and internal linkage keeps the two from clashing at link time.
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace facexfer::render {

namespace {
uint8_t to_byte(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.f, 1.f) * 255.f)); }

void append_bytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<size_t>(size));
}
}  // namespace

namespace {
// stb's RGBA8 pixels (or its failure, prefixed by `what`) as an image; frees them.
Result<ImageRGBA8> take_stb_image(stbi_uc* data, int w, int h, const std::string& what) {
  if (!data) {
    const char* why = stbi_failure_reason();
    return error(what + ": " + (why ? why : "unknown error"));
  }
  ImageRGBA8 img;
  img.width = w;
  img.height = h;
  img.pixels.assign(data, data + size_t{4} * static_cast<size_t>(w) * static_cast<size_t>(h));
  stbi_image_free(data);
  return img;
}
}  // namespace

Result<ImageRGBA8> read_image(const std::filesystem::path& path) {
  int w = 0, h = 0, channels = 0;
  stbi_uc* data = stbi_load(path.c_str(), &w, &h, &channels, 4);
  return take_stb_image(data, w, h, "reading image " + path.string());
}

Result<ImageRGBA8> decode_image(std::string_view bytes, const std::string& name) {
  int w = 0, h = 0, channels = 0;
  stbi_uc* data = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), static_cast<int>(bytes.size()),
                                        &w, &h, &channels, 4);
  return take_stb_image(data, w, h, "decoding image " + name);
}

Status write_png(const ImageRGBA8& image, const std::filesystem::path& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != size_t{4} * static_cast<size_t>(image.width) * static_cast<size_t>(image.height)) {
    return error("write_png " + path.string() + ": malformed image");
  }
  std::string bytes;
  if (!stbi_write_png_to_func(append_bytes, &bytes, image.width, image.height, 4, image.pixels.data(),
                              image.width * 4)) {
    return error("encoding PNG for " + path.string() + " failed");
  }
  return io::write_file_atomically(path, bytes);
}

ImageRGBA8 color_image(const RenderImages& images) {
  ImageRGBA8 img;
  img.width = images.width;
  img.height = images.height;
  img.pixels = images.rgba;
  return img;
}

std::vector<uint8_t> rgb_bytes(const RenderImages& images) {
  const size_t n = static_cast<size_t>(images.width) * static_cast<size_t>(images.height);
  std::vector<uint8_t> rgb(3 * n);
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = images.rgba[4 * i + k];
  }
  return rgb;
}

void draw_points(ImageRGBA8& image, std::span<const Eigen::Vector2f> points, float radius,
                 const Eigen::Vector3f& rgb) {
  const int r = static_cast<int>(std::ceil(radius));
  for (const Eigen::Vector2f& p : points) {
    const int cx = static_cast<int>(std::lround(p.x())), cy = static_cast<int>(std::lround(p.y()));
    for (int y = cy - r; y <= cy + r; ++y) {
      for (int x = cx - r; x <= cx + r; ++x) {
        if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
        const float dx = static_cast<float>(x) - p.x(), dy = static_cast<float>(y) - p.y();
        if (dx * dx + dy * dy > radius * radius) continue;
        uint8_t* px = &image.pixels[4 * (static_cast<size_t>(y) * image.width + x)];
        for (int k = 0; k < 3; ++k) px[k] = to_byte(rgb[k]);
        px[3] = 255;
      }
    }
  }
}

ImageRGBA8 side_by_side(std::span<const ImageRGBA8> images, const Eigen::Vector3f& fill) {
  ImageRGBA8 out;
  for (const ImageRGBA8& im : images) {
    out.width += im.width;
    out.height = std::max(out.height, im.height);
  }
  out.pixels.resize(size_t{4} * static_cast<size_t>(out.width) * static_cast<size_t>(out.height));
  for (size_t i = 0; i < out.pixels.size(); i += 4) {
    for (int k = 0; k < 3; ++k) out.pixels[i + k] = to_byte(fill[k]);
    out.pixels[i + 3] = 255;
  }
  int x0 = 0;
  for (const ImageRGBA8& im : images) {
    for (int y = 0; y < im.height; ++y) {
      std::copy_n(&im.pixels[4 * static_cast<size_t>(y) * im.width], 4 * static_cast<size_t>(im.width),
                  &out.pixels[4 * (static_cast<size_t>(y) * out.width + x0)]);
    }
    x0 += im.width;
  }
  return out;
}

}  // namespace facexfer::render
