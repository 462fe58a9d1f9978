// libpng into a memory buffer.
#include "mission_png_encode.h"

#include <png.h>

#include <csetjmp>
#include <stdexcept>

namespace ecaso::render {
namespace {

// Fast zlib level with the Sub filter: mostly flat images compress well either way, and this
// keeps encoding a small share of a 1024 x 1024 render.
constexpr int kZlibLevel = 3;

void AppendToVector(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  bool out_of_memory = false;
  // An exception must not unwind through libpng's C frames; report it the libpng way instead.
  try {
    out->insert(out->end(), data, data + length);
  } catch (...) {
    out_of_memory = true;
  }
  if (out_of_memory) png_error(png, "out of memory");
}

void NoFlush(png_structp) {}

// Kept free of C++ objects with destructors: libpng reports errors by longjmp back here.
bool WriteRows(png_structp png, png_infop info, const std::uint8_t* rgba, int width, int height,
               std::vector<unsigned char>* out, std::uint8_t* row) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, AppendToVector, NoFlush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, kZlibLevel);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    // PNG rows run top-down.
    const std::uint8_t* source = rgba + static_cast<std::size_t>(height - 1 - y) * width * 4;
    for (int x = 0; x < width; ++x) {
      row[3 * x + 0] = source[4 * x + 0];
      row[3 * x + 1] = source[4 * x + 1];
      row[3 * x + 2] = source[4 * x + 2];
    }
    png_write_row(png, row);
  }
  png_write_end(png, info);
  return true;
}

}  // namespace

std::vector<unsigned char> EncodePngFromBottomUpRgba(const std::vector<std::uint8_t>& rgba, int width, int height) {
  if (width <= 0 || height <= 0 || rgba.size() != static_cast<std::size_t>(width) * height * 4) {
    throw std::runtime_error("render: PNG encoder given an image of the wrong size");
  }
  std::vector<unsigned char> out;
  out.reserve(static_cast<std::size_t>(width) * height / 4);
  std::vector<std::uint8_t> row(static_cast<std::size_t>(width) * 3);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) throw std::runtime_error("render: png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    throw std::runtime_error("render: png_create_info_struct failed");
  }
  const bool written = WriteRows(png, info, rgba.data(), width, height, &out, row.data());
  png_destroy_write_struct(&png, &info);
  if (!written) throw std::runtime_error("render: libpng failed to encode the image");
  return out;
}

}  // namespace ecaso::render
