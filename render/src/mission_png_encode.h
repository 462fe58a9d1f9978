// PNG encoding with libpng, deterministic: no time or text chunks, fixed compression settings.
#pragma once

#include <cstdint>
#include <vector>

namespace ecaso::render {

/// 8-bit RGB PNG of an RGBA image whose rows run bottom-up (as glReadPixels gives them); the
/// alpha channel is dropped. Throws std::runtime_error when libpng reports an error.
std::vector<unsigned char> EncodePngFromBottomUpRgba(const std::vector<std::uint8_t>& rgba, int width, int height);

}  // namespace ecaso::render
