#include "clutterpick/eval/world_json.h"

#include <cmath>

#include "clutterpick/eval/episode_json.h"

namespace clutterpick::eval {

using nlohmann::ordered_json;

namespace {

double Round(double x, int decimals) { return RoundDecimals(x, decimals); }

ordered_json Position(const core::Vec3& p) {
  return ordered_json::array({Round(p.x(), 4), Round(p.y(), 4), Round(p.z(), 4)});
}

}  // namespace

ordered_json ObjectPoseJson(const std::string& id, const world::ObjectReport& o, bool with_tilt) {
  ordered_json object;
  object["id"] = id;
  object["removed"] = o.lifted;
  object["pos_m"] = o.lifted ? ordered_json(nullptr) : Position(o.pos);
  object["yaw_rad"] = o.lifted ? ordered_json(nullptr) : ordered_json(Round(o.yaw, 4));
  if (with_tilt) {
    object["tilt_rad"] =
        o.lifted ? ordered_json(nullptr) : ordered_json(Round(o.tilt_deg * M_PI / 180.0, 4));
  }
  return object;
}

ordered_json ActionResultJson(const std::string& text, const world::ActionResult& result,
                              const std::vector<std::string>& ids) {
  ordered_json step;
  step["action"] = text;
  step["ok"] = result.ok;
  step["rejected"] = result.rejected;
  step["reason"] = result.ok ? ordered_json(nullptr) : ordered_json(result.reason);
  step["fault"] = result.fault ? ordered_json(*result.fault) : ordered_json(nullptr);
  step["collapse"] = result.collapse;
  ordered_json collapsed = ordered_json::array();
  for (int i : result.collapsed) collapsed.push_back(ids[i]);
  step["collapsed"] = collapsed;
  step["moving_amount_m"] = Round(result.moving_amount_m, 5);
  ordered_json translation = ordered_json::object();
  for (size_t i = 0; i < ids.size(); ++i) translation[ids[i]] = Round(result.translation_m[i], 5);
  step["translation_m"] = translation;
  ordered_json objects = ordered_json::array();
  for (size_t i = 0; i < ids.size(); ++i)
    objects.push_back(ObjectPoseJson(ids[i], result.objects[i], true));
  step["objects"] = objects;
  return step;
}

}  // namespace clutterpick::eval
