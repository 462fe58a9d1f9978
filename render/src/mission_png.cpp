// RenderMissionPng: one GL context and font atlas per thread, reused across renders.
#include "ecaso/render/mission_png.h"

#include "ecaso/render/mission_layout.h"
#include "mission_canvas.h"
#include "mission_gl_context.h"
#include "mission_png_encode.h"
#include "mission_scene.h"
#include "mission_text.h"
#include "render_workspace.h"

#include <memory>
#include <stdexcept>
#include <string>

namespace ecaso::render {
namespace {

constexpr std::size_t kKeepPixelBytes = std::size_t{2048} * 2048 * 4;

// Per thread, so concurrent renders share no GL or FreeType state; a failed creation leaves
// the pointer empty and the next call tries again.
thread_local std::unique_ptr<RenderWorkspace> this_thread_workspace;

std::string DescribeErrors(const std::vector<FieldError>& errors) {
  std::string message = "invalid render options:";
  for (const FieldError& error : errors) message += " " + error.message + ";";
  message.pop_back();
  return message;
}

}  // namespace

RenderWorkspace& WorkspaceForThisThread() {
  if (!this_thread_workspace) {
    this_thread_workspace = std::make_unique<RenderWorkspace>();
  } else {
    this_thread_workspace->gl.MakeCurrent();
  }
  return *this_thread_workspace;
}

void TrimWorkspace(RenderWorkspace& workspace) {
  workspace.gl.TrimTargets();
  if (workspace.pixels.size() > kKeepPixelBytes) workspace.pixels = {};
}

std::vector<unsigned char> RenderMissionPng(const Scenario& scenario, const MissionResult& result,
                                            const RenderOptions& options) {
  const std::vector<FieldError> errors = ValidateRenderOptions(options);
  if (!errors.empty()) throw std::invalid_argument(DescribeErrors(errors));
  return RenderValidatedMissionPng(scenario, result, options);
}

std::vector<unsigned char> RenderValidatedMissionPng(const Scenario& scenario, const MissionResult& result,
                                                     const RenderOptions& options) {
  RenderWorkspace& workspace = WorkspaceForThisThread();
  const MissionLayout layout = ComputeMissionLayout(ComputeWorldBox(scenario, result), options.width, options.height,
                                                    ComputeProfileExtent(scenario, result));
  workspace.gl.BeginFrame(options.width, options.height);
  {
    Canvas canvas(workspace.fonts, options.width, options.height);
    PaintMission(canvas, scenario, result, options, layout);
    canvas.Flush();
  }
  workspace.gl.EndFrame(workspace.pixels);
  workspace.gl.TrimTargets();
  std::vector<unsigned char> png = EncodePngFromBottomUpRgba(workspace.pixels, options.width, options.height);
  // Like the GL targets, a huge read-back buffer is not kept for the next render.
  if (workspace.pixels.size() > kKeepPixelBytes) workspace.pixels = {};
  return png;
}

}  // namespace ecaso::render
