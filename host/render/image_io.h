// Image files and small 2D drawing for previews: PNG/JPEG in (stb_image), PNG out
// (stb_image_write, written atomically), dots and side-by-side layouts on RGBA8 images.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <span>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/render/renderer.h"

namespace facexfer::render {

// Reads a PNG, JPEG, BMP or TGA file into RGBA8 (alpha 255 where the file has none). Errors name
// the file and stb's reason.
Result<ImageRGBA8> read_image(const std::filesystem::path& path);
// The same from a file's bytes in memory (a material's image); `name` stands for it in messages.
Result<ImageRGBA8> decode_image(std::string_view bytes, const std::string& name);

// Writes `image` as a PNG: to a temporary file in the same folder, then renamed over `path`, so
// a failed write leaves no partial file (an old file stays as it was).
Status write_png(const ImageRGBA8& image, const std::filesystem::path& path);

// The colour target of a render as an image (alpha as rendered: 0 on background).
ImageRGBA8 color_image(const RenderImages& images);
// The same as 8-bit RGB (3 bytes per pixel, row-major), e.g. for the face detector.
std::vector<uint8_t> rgb_bytes(const RenderImages& images);

// Draws filled discs of `radius` pixels at `points` (pixel-index coordinates, see camera.h),
// clipped to the image.
void draw_points(ImageRGBA8& image, std::span<const Eigen::Vector2f> points, float radius,
                 const Eigen::Vector3f& rgb = {1.f, 0.1f, 0.1f});

// Places images left to right on one canvas (height = the tallest; the rest filled with `fill`).
ImageRGBA8 side_by_side(std::span<const ImageRGBA8> images, const Eigen::Vector3f& fill = {0.f, 0.f, 0.f});

}  // namespace facexfer::render
