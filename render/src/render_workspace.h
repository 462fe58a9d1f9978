// The per-thread GL context, font atlas and read-back buffer that every render reuses.
#pragma once

#include "mission_gl_context.h"
#include "mission_text.h"

#include <cstdint>
#include <vector>

namespace ecaso::render {

// Members are destroyed in reverse order: the atlas's texture goes while its context lives.
struct RenderWorkspace {
  MissionGlContext gl;
  FontAtlas fonts;
  std::vector<std::uint8_t> pixels;
};

/// This thread's workspace, created on first use and made current. Throws std::runtime_error
/// when the context or the font cannot be set up (the next call tries again).
RenderWorkspace& WorkspaceForThisThread();

/// Frees a read-back buffer too large to keep for the next render.
void TrimWorkspace(RenderWorkspace& workspace);

}  // namespace ecaso::render
