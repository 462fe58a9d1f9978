// The query string of POST /v1/missions: include=image and the render options, by name.
#pragma once

#include "ecaso/render/mission_animation.h"
#include "ecaso/render/mission_png.h"
#include "ecaso/validation.h"

#include <map>
#include <string>
#include <vector>

namespace ecaso::http {

/// POST /v1/missions query parameters: include=image plus the render options.
struct MissionQuery {
  bool include_image = false;
  render::RenderOptions render;
  /// Accept: image/gif. Its size and background are the picture's width, height and background.
  render::AnimationOptions animation;
  /// false: the service may lower animation.max_frames so that the GIF fits --max-response.
  bool frames_given = false;
};
struct MissionQueryParse {
  MissionQuery query;
  std::vector<FieldError> errors;  ///< unknown, repeated or malformed parameters, by name
};
MissionQueryParse ParseMissionQuery(const std::multimap<std::string, std::string>& params);

/// The animation's options from a parsed query, and their errors (frames, frame_ms, trail, and a
/// width or height beyond the animation's limit), by the query's names.
std::vector<FieldError> AnimationErrors(const MissionQuery& query);

}  // namespace ecaso::http
