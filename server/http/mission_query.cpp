#include "mission_query.h"

#include "json_bounded.h"

#include <algorithm>
#include <cctype>
#include <string_view>

namespace ecaso::http {
namespace {

bool IsBoolText(const std::string& text, bool& value) {
  if (text == "true" || text == "1") return value = true, true;
  if (text == "false" || text == "0") return value = false, true;
  return false;
}

}  // namespace

MissionQueryParse ParseMissionQuery(const std::multimap<std::string, std::string>& params) {
  MissionQueryParse out;
  auto& options = out.query.render;
  for (auto it = params.begin(); it != params.end(); it = params.upper_bound(it->first)) {
    const std::string& name = it->first;
    if (params.count(name) > 1) {
      out.errors.push_back({name, "query parameter " + name + " is given more than once"});
      continue;
    }
    const std::string& text = it->second;
    if (name == "include") {
      if (text == "image") out.query.include_image = true;
      else out.errors.push_back({name, "include must be \"image\" (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
    } else if (name == "width" || name == "height") {
      int& side = name == "width" ? options.width : options.height;
      const bool digits = !text.empty() && text.size() <= 6 &&
                          std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
      if (!digits) {
        out.errors.push_back({name, name + " must be an integer number of pixels in [" +
                                        std::to_string(render::kMinImageSide) + ", " +
                                        std::to_string(render::kMaxImageSide) + "] (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
      } else {
        side = std::stoi(text);
      }
    } else if (name == "show_gps" || name == "show_estimates" || name == "show_safety") {
      bool& flag = name == "show_gps" ? options.show_gps : name == "show_estimates" ? options.show_estimates
                                                                                    : options.show_safety;
      if (!IsBoolText(text, flag)) {
        out.errors.push_back({name, name + " must be true or false (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
      }
    } else if (name == "background") {
      if (const auto background = render::ParseBackground(text)) options.background = *background;
      else out.errors.push_back({name, "background must be \"light\" or \"dark\" (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
    } else if (name == "frames" || name == "frame_ms" || name == "trail") {
      int& value = name == "frames" ? out.query.animation.max_frames
                   : name == "frame_ms" ? out.query.animation.frame_ms
                                        : out.query.animation.trail_steps;
      const bool digits = !text.empty() && text.size() <= 6 &&
                          std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
      if (!digits) {
        out.errors.push_back({name, name + " must be a non-negative integer (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
      } else {
        value = std::stoi(text);
        if (name == "frames") out.query.frames_given = true;
      }
    } else if (name == "view") {
      if (const auto view = render::ParseView(text)) options.view = *view;
      else out.errors.push_back({name, "view must be \"auto\", \"detail\" or \"fleet\" (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
    } else if (name == "focus") {
      if (text.empty() || text.size() > render::kMaxFocusLength) {
        out.errors.push_back({name, "focus must be a UAV id of 1 to " + std::to_string(render::kMaxFocusLength) + " bytes"});
      } else {
        options.focus = text;
      }
    } else if (name == "window") {
      if (const auto window = render::ParseWindow(text)) options.window = *window;
      else out.errors.push_back({name, "window must be T0,T1 in seconds with 0 <= T0 < T1 (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
    } else {
      const std::string quoted = json::Excerpt(std::string_view(name));
      out.errors.push_back({quoted, "unknown query parameter " + quoted +
                                      "; expected include, width, height, show_gps, show_estimates, "
                                      "show_safety, background, view, focus, window, frames, frame_ms or trail"});
    }
  }
  // Range checks belong to the renderer; take its verdict only for fields that parsed.
  for (auto& error : render::ValidateRenderOptions(options)) {
    const bool already_named = std::any_of(out.errors.begin(), out.errors.end(),
                                           [&](const FieldError& e) { return e.path == error.path; });
    if (!already_named) out.errors.push_back(std::move(error));
  }
  out.query.animation.width = options.width;
  out.query.animation.height = options.height;
  out.query.animation.background = options.background;
  return out;
}

std::vector<FieldError> AnimationErrors(const MissionQuery& query) {
  return render::ValidateAnimationOptions(query.animation);
}

}  // namespace ecaso::http
