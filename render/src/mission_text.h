// Text from FreeType: glyphs rasterised once per pixel size into an alpha texture atlas.
#pragma once

#include <GL/gl.h>

#include <ft2build.h>
#include FT_FREETYPE_H

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace ecaso::render {

enum class FontWeight { kRegular, kBold };

struct AtlasGlyph {
  // Texture coordinates of the glyph's bitmap in the atlas.
  float u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int bitmap_width = 0;  ///< px
  int bitmap_rows = 0;   ///< px
  int bitmap_left = 0;   ///< px from the pen to the bitmap's left edge
  int bitmap_top = 0;    ///< px from the baseline up to the bitmap's top edge
  double advance = 0.0;  ///< px
};

/// Decodes UTF-8; malformed bytes become U+FFFD so that any string can be drawn.
std::u32string DecodeUtf8(std::string_view text);

/// Not thread-safe: one per thread, used while its GL context is current.
class FontAtlas {
 public:
  /// Loads ECASO_FONT_PATH (and its -Bold sibling when present) and creates the atlas texture.
  /// Throws std::runtime_error when the font cannot be loaded.
  FontAtlas();
  FontAtlas(const FontAtlas&) = delete;
  FontAtlas& operator=(const FontAtlas&) = delete;
  ~FontAtlas();

  /// The glyph, rasterising it into the atlas on first use. When the atlas is full it calls
  /// before_reset (so that pending quads can be drawn), then starts the atlas afresh.
  const AtlasGlyph& Glyph(FontWeight weight, int pixel_size, char32_t codepoint);
  double Advance(FontWeight weight, int pixel_size, std::u32string_view text);
  /// Distance from the baseline up to the top of capital letters, px.
  double CapHeight(FontWeight weight, int pixel_size);

  GLuint texture() const { return texture_; }
  void set_before_reset(std::function<void()> before_reset) { before_reset_ = std::move(before_reset); }

 private:
  FT_Face FaceFor(FontWeight weight, int pixel_size);
  void Reset();

  FT_Library library_ = nullptr;
  FT_Face regular_ = nullptr;
  FT_Face bold_ = nullptr;  // the regular face when no bold file exists
  GLuint texture_ = 0;
  int atlas_side_ = 0;
  int shelf_x_ = 0;
  int shelf_y_ = 0;
  int shelf_height_ = 0;
  std::unordered_map<std::uint64_t, AtlasGlyph> glyphs_;
  std::vector<std::uint8_t> staging_;
  std::function<void()> before_reset_;
};

}  // namespace ecaso::render
