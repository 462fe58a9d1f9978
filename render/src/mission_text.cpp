// FreeType glyphs packed on shelves into one alpha texture.
#include "mission_text.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ecaso::render {
namespace {

constexpr int kAtlasSide = 2048;
constexpr int kGlyphGap = 1;  // px between glyphs, so nearest sampling never bleeds
constexpr int kMinPixelSize = 4;
constexpr int kMaxPixelSize = 256;
constexpr char32_t kReplacement = 0xFFFD;

std::string BoldSibling(const std::string& regular_path) {
  const std::string suffix = ".ttf";
  if (regular_path.size() <= suffix.size() ||
      regular_path.compare(regular_path.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return {};
  }
  return regular_path.substr(0, regular_path.size() - suffix.size()) + "-Bold" + suffix;
}

std::uint64_t GlyphKey(FontWeight weight, int pixel_size, char32_t codepoint) {
  return (static_cast<std::uint64_t>(weight == FontWeight::kBold) << 48) |
         (static_cast<std::uint64_t>(pixel_size) << 32) | static_cast<std::uint64_t>(codepoint);
}

}  // namespace

std::u32string DecodeUtf8(std::string_view text) {
  std::u32string decoded;
  decoded.reserve(text.size());
  std::size_t i = 0;
  while (i < text.size()) {
    const auto lead = static_cast<unsigned char>(text[i]);
    int continuation = 0;
    char32_t codepoint = 0;
    if (lead < 0x80) {
      codepoint = lead;
    } else if ((lead & 0xE0) == 0xC0) {
      codepoint = lead & 0x1F;
      continuation = 1;
    } else if ((lead & 0xF0) == 0xE0) {
      codepoint = lead & 0x0F;
      continuation = 2;
    } else if ((lead & 0xF8) == 0xF0) {
      codepoint = lead & 0x07;
      continuation = 3;
    } else {
      decoded.push_back(kReplacement);
      ++i;
      continue;
    }
    bool well_formed = i + continuation < text.size();
    for (int k = 1; well_formed && k <= continuation; ++k) {
      const auto byte = static_cast<unsigned char>(text[i + k]);
      if ((byte & 0xC0) != 0x80) {
        well_formed = false;
        break;
      }
      codepoint = (codepoint << 6) | (byte & 0x3F);
    }
    if (!well_formed) {
      decoded.push_back(kReplacement);
      ++i;
      continue;
    }
    decoded.push_back(codepoint);
    i += continuation + 1;
  }
  return decoded;
}

FontAtlas::FontAtlas() : atlas_side_(kAtlasSide) {
  if (FT_Init_FreeType(&library_) != 0) throw std::runtime_error("render: FreeType initialisation failed");
  const std::string regular_path = ECASO_FONT_PATH;
  if (FT_New_Face(library_, regular_path.c_str(), 0, &regular_) != 0) {
    FT_Done_FreeType(library_);
    throw std::runtime_error("render: cannot load font " + regular_path);
  }
  const std::string bold_path = BoldSibling(regular_path);
  if (bold_path.empty() || FT_New_Face(library_, bold_path.c_str(), 0, &bold_) != 0) bold_ = nullptr;

  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  // Zero-filled so that the gaps between glyphs are transparent.
  const std::vector<std::uint8_t> zeros(static_cast<std::size_t>(atlas_side_) * atlas_side_, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_ALPHA8, atlas_side_, atlas_side_, 0, GL_ALPHA, GL_UNSIGNED_BYTE, zeros.data());
}

FontAtlas::~FontAtlas() {
  if (texture_ != 0) glDeleteTextures(1, &texture_);
  if (bold_ != nullptr) FT_Done_Face(bold_);
  if (regular_ != nullptr) FT_Done_Face(regular_);
  if (library_ != nullptr) FT_Done_FreeType(library_);
}

FT_Face FontAtlas::FaceFor(FontWeight weight, int pixel_size) {
  FT_Face face = (weight == FontWeight::kBold && bold_ != nullptr) ? bold_ : regular_;
  // FreeType caches the size object; setting the same size again is cheap.
  FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixel_size));
  return face;
}

void FontAtlas::Reset() {
  if (before_reset_) before_reset_();
  glyphs_.clear();
  shelf_x_ = shelf_y_ = shelf_height_ = 0;
}

const AtlasGlyph& FontAtlas::Glyph(FontWeight weight, int pixel_size, char32_t codepoint) {
  pixel_size = std::clamp(pixel_size, kMinPixelSize, kMaxPixelSize);
  const std::uint64_t key = GlyphKey(weight, pixel_size, codepoint);
  if (const auto found = glyphs_.find(key); found != glyphs_.end()) return found->second;

  FT_Face face = FaceFor(weight, pixel_size);
  FT_UInt index = FT_Get_Char_Index(face, codepoint);
  if (index == 0) index = FT_Get_Char_Index(face, kReplacement);
  AtlasGlyph glyph;
  if (FT_Load_Glyph(face, index, FT_LOAD_RENDER) != 0) return glyphs_.emplace(key, glyph).first->second;

  const FT_GlyphSlot slot = face->glyph;
  const FT_Bitmap& bitmap = slot->bitmap;
  glyph.advance = static_cast<double>(slot->advance.x) / 64.0;
  glyph.bitmap_left = slot->bitmap_left;
  glyph.bitmap_top = slot->bitmap_top;
  const int glyph_width = static_cast<int>(bitmap.width);
  const int glyph_rows = static_cast<int>(bitmap.rows);
  if (glyph_width > 0 && glyph_rows > 0 && bitmap.pixel_mode == FT_PIXEL_MODE_GRAY) {
    if (shelf_x_ + glyph_width + kGlyphGap > atlas_side_) {
      shelf_x_ = 0;
      shelf_y_ += shelf_height_ + kGlyphGap;
      shelf_height_ = 0;
    }
    if (shelf_y_ + glyph_rows + kGlyphGap > atlas_side_) {
      Reset();
      // Rasterising again: the reset callback may have drawn text and changed the face's size.
      return Glyph(weight, pixel_size, codepoint);
    }
    staging_.resize(static_cast<std::size_t>(glyph_width) * glyph_rows);
    for (int row = 0; row < glyph_rows; ++row) {
      std::copy_n(bitmap.buffer + static_cast<std::ptrdiff_t>(row) * bitmap.pitch, glyph_width,
                  staging_.begin() + static_cast<std::ptrdiff_t>(row) * glyph_width);
    }
    glBindTexture(GL_TEXTURE_2D, texture_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexSubImage2D(GL_TEXTURE_2D, 0, shelf_x_, shelf_y_, glyph_width, glyph_rows, GL_ALPHA, GL_UNSIGNED_BYTE,
                    staging_.data());
    const float side = static_cast<float>(atlas_side_);
    glyph.u0 = static_cast<float>(shelf_x_) / side;
    glyph.v0 = static_cast<float>(shelf_y_) / side;
    glyph.u1 = static_cast<float>(shelf_x_ + glyph_width) / side;
    glyph.v1 = static_cast<float>(shelf_y_ + glyph_rows) / side;
    glyph.bitmap_width = glyph_width;
    glyph.bitmap_rows = glyph_rows;
    shelf_x_ += glyph_width + kGlyphGap;
    shelf_height_ = std::max(shelf_height_, glyph_rows);
  }
  return glyphs_.emplace(key, glyph).first->second;
}

double FontAtlas::Advance(FontWeight weight, int pixel_size, std::u32string_view text) {
  double width = 0.0;
  for (const char32_t codepoint : text) width += Glyph(weight, pixel_size, codepoint).advance;
  return width;
}

double FontAtlas::CapHeight(FontWeight weight, int pixel_size) {
  return Glyph(weight, pixel_size, U'H').bitmap_top;
}

}  // namespace ecaso::render
