#include "world_impl.h"

namespace clutterpick::world {

ActionResult World::Impl::Outcome(const core::State& before) const {
  ActionResult result;
  const core::State after = State();
  result.translation_m.resize(boxes.size(), 0.0);
  for (size_t i = 0; i < boxes.size(); ++i) {
    const bool lifted_now = removed[i] && before.objects[i].present;
    if (lifted_now) result.lifted_object = static_cast<int>(i);
    if (!before.objects[i].present) continue;
    if (!lifted_now) {
      result.translation_m[i] = (after.objects[i].pos - before.objects[i].pos).norm();
      if (i == 0) continue;
      result.moving_amount_m += result.translation_m[i];
      if (config.cell.collapse.Collapsed(before.objects[i], after.objects[i], BoxTiltDeg(i),
                                         table)) {
        result.collapsed.push_back(static_cast<int>(i));
      }
    }
  }
  result.collapse = !result.collapsed.empty();
  for (size_t i = 0; i < boxes.size(); ++i) result.objects.push_back(Report(i));
  result.fault = fault;
  return result;
}

ObjectReport World::Impl::Report(int i) const {
  return {BoxPos(i), BoxYaw(i), BoxTiltDeg(i), static_cast<bool>(removed[i])};
}

ActionResult World::Impl::Rejected(const std::string& reason) const {
  ActionResult result = Outcome(State());
  result.ok = false;
  result.rejected = true;
  result.reason = reason;
  return result;
}

ActionResult World::Impl::Finish(const core::State& before, double t0, bool ok,
                                 const std::string& reason) {
  ParkRobot();
  if (!fault) SettleBoxes(config.action_settle_min_s);
  Sync();
  ActionResult result = Outcome(before);
  result.ok = ok && !fault;
  result.reason = fault ? "simulation fault" : reason;
  result.sim_time_s = d->time - t0;
  return result;
}

std::string DescribeInstability(const SettleReport& report, const std::vector<std::string>& ids) {
  if (report.fault) return "simulation fault while settling: " + *report.fault;
  if (report.stable) return "";
  return fmt::format("unstable: \"{}\" moved {:.1f} mm while settling (largest tilt {:.1f} deg){}",
                     ids[report.worst_object], report.max_shift_m * 1e3, report.max_tilt_deg,
                     report.settled ? "" : "; it did not come to rest");
}

}  // namespace clutterpick::world
