#include "clutterpick/planner/clutter_problem.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "clutterpick/core/error.h"
#include "clutterpick/core/hash.h"
#include "clutterpick/perception/observation_model.h"

namespace clutterpick::planner {

namespace {

constexpr int kDirections = core::kSlideDirections;

// Where observation keys start (not FNV's basis: changing it would renumber every key).
constexpr uint64_t kKeySeed = 1469598103934665603ull;

// One object's part of an observation key: hidden, or the grid cell of its visible centre and
// its yaw bin (FNV-1a steps over 64-bit words).
uint64_t MixSeen(uint64_t hash, bool visible, const core::Vec2& center, double yaw,
                 const core::ObservationGrid& grid) {
  if (!visible) return core::HashMix(hash, static_cast<uint64_t>(-1));
  const std::array<int, 2> cell = grid.Cell(center);
  return core::HashMix(
      hash, static_cast<uint64_t>((static_cast<int64_t>(cell[0]) << 40) ^
                                  (static_cast<int64_t>(cell[1]) << 16) ^ grid.YawBin(yaw)));
}

// Which directions' commanded move, the other boxes staying put, uncovers some of the target
// (occlusion below `occlusion`, the target's now); returns how many do.
int UncoveringDirections(const core::State& state, double occlusion, double distance_m,
                         bool uncovering[kDirections]) {
  core::Vec2 shifts[kDirections];
  double after[kDirections];
  for (int d = 0; d < kDirections; ++d) shifts[d] = distance_m * core::SlideDirectionVector(d);
  core::ShiftedOcclusionRatios(state, 0, shifts, kDirections, after);
  int count = 0;
  for (int d = 0; d < kDirections; ++d) {
    // The margin is far beyond the rounding by which the shifted ratios may differ from
    // OcclusionRatio's (1e-12), so both give the same answer.
    uncovering[d] = after[d] < occlusion - 1e-6;
    count += uncovering[d];
  }
  return count;
}

// A hash of every object's pose, size and presence, and of `object` (a cache's index).
uint64_t StateHash(const core::State& state, int object) {
  uint64_t hash = 0x9e3779b97f4a7c15ull ^ static_cast<uint64_t>(object);
  auto mix = [&hash](double value) {
    hash = (hash ^ std::bit_cast<uint64_t>(value)) * 0xff51afd7ed558ccdull;
    hash ^= hash >> 32;
  };
  for (const core::ObjectState& o : state.objects) {
    mix(o.present ? 1.0 : 0.0);
    mix(o.pos.x());
    mix(o.pos.y());
    mix(o.pos.z());
    mix(o.yaw);
    mix(o.size.x());
    mix(o.size.y());
    mix(o.size.z());
  }
  return hash;
}

// The state graspability's search, with the cell's gripper and grasp rule.
perception::GraspabilityConfig GraspabilityOf(const ClutterConfig& config) {
  perception::GraspabilityConfig graspability = config.graspability;
  graspability.gripper = config.cell.hands.gripper;
  graspability.rule = config.cell.grasp;
  return graspability;
}

}  // namespace

int HighestBox(const core::State& state, const std::function<bool(int)>& allowed) {
  int chosen = -1;
  for (int k = 1; k < state.size(); ++k) {
    if (!state.objects[k].present || !allowed(k)) continue;
    if (chosen < 0 || state.objects[k].Top() > state.objects[chosen].Top()) chosen = k;
  }
  return chosen;
}

int HighestBoxOverTarget(const core::State& state, const std::function<bool(int)>& allowed) {
  int chosen = -1;
  for (int k = 1; k < state.size(); ++k) {
    if (!cell::LiesAboveTarget(state, k) || !allowed(k)) continue;
    if (chosen < 0 || state.objects[k].Top() > state.objects[chosen].Top()) chosen = k;
  }
  return chosen;
}

ActionSpace::ActionSpace(int objects, std::vector<double> slide_distances_m)
    : objects_(objects), distances_m_(std::move(slide_distances_m)) {
  if (objects < 1) throw core::InputError("planner", "objects", "a state has at least the target");
  if (distances_m_.empty()) throw core::InputError("planner", "slide_distances_m", "is empty");
  for (size_t i = 0; i < distances_m_.size(); ++i) {
    if (!(distances_m_[i] > 0.0)) {
      throw core::InputError("planner", "slide_distances_m", "must be positive");
    }
    if (std::find(distances_m_.begin(), distances_m_.begin() + static_cast<std::ptrdiff_t>(i),
                  distances_m_[i]) != distances_m_.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw core::InputError("planner", "slide_distances_m", "repeats a length");
    }
  }
}

int ActionSpace::Encode(const core::Action& action) const {
  if (const auto* slide = std::get_if<core::Slide>(&action)) {
    int length = -1;
    for (size_t i = 0; i < distances_m_.size(); ++i) {
      if (std::abs(distances_m_[i] - slide->distance_m) < 1e-9) length = static_cast<int>(i);
    }
    if (length < 0) {
      throw core::InputError("planner", "slide", "a slide length the planner does not offer");
    }
    const int block = slide->support == core::kNoSupport ? 0 : slide->support;
    return slide->direction + kDirections * (block + objects_ * length);
  }
  if (const auto* remove = std::get_if<core::Remove>(&action)) return slides() + remove->object;
  return slides() + objects_;
}

core::Action ActionSpace::Decode(int index) const {
  if (IsSlide(index)) {
    const int block = (index / kDirections) % objects_;
    const int length = index / (kDirections * objects_);
    return core::Slide{index % kDirections, distances_m_[length],
                       block == 0 ? core::kNoSupport : block};
  }
  if (IsRemove(index)) return core::Remove{index - slides()};
  return core::Grasp{};
}

void CountingModel::PredictSlotsInto(const std::vector<core::State>& slots,
                                     const std::vector<model::SlideAction>& actions,
                                     core::Rng* noise, model::Workspace& ws,
                                     std::vector<core::State>* out) const {
  calls_ += static_cast<long>(slots.size());
  inner_.PredictSlotsInto(slots, actions, noise, ws, out);
}

ClutterProblem::ClutterProblem(std::vector<core::State> particles,
                               const model::TransitionModel& model, const ClutterConfig& config,
                               bool removing)
    : particles_(std::move(particles)),
      model_(model),
      config_(config),
      removing_(removing),
      actions_(particles_.empty() ? 1 : particles_.front().size(), config.slide_distances_m),
      camera_(cell::CameraIntrinsics::FromConfig(config.cell.camera)),
      grasp_(GraspabilityOf(config)) {
  if (particles_.empty()) throw core::InputError("planner", "belief", "has no particles");
  for (const core::State& p : particles_) {
    if (p.size() != actions_.objects()) {
      throw core::InputError("planner", "belief", "particles differ in their number of objects");
    }
  }
}

double ClutterProblem::RewardRange() const {
  // Best: a successful grasp. Worst: a slide scoring -2 that also collapses, or a failure.
  const double worst = std::max(2.0 + config_.collapse_penalty, config_.failure_penalty);
  return config_.grasp_reward + worst;
}

core::State ClutterProblem::SampleStartState(core::Rng& rng) const {
  return particles_[rng.UniformInt(static_cast<int>(particles_.size()))];
}

bool ClutterProblem::Removing(const pomdp::History& history) const {
  const auto below_root =
      history.begin() + static_cast<std::ptrdiff_t>(std::min(root_steps_, history.size()));
  return removing_ || std::any_of(below_root, history.end(), [&](const auto& entry) {
           return actions_.IsRemove(entry.action);
         });
}

ClutterProblem::CachedGrasp& ClutterProblem::GraspSlot(const core::State& state, int object) const {
  constexpr size_t kCacheSlots = 4096;
  if (grasp_cache_.empty()) grasp_cache_.resize(kCacheSlots);
  CachedGrasp& slot = grasp_cache_[StateHash(state, object) % kCacheSlots];
  if (slot.object != object || !(slot.state == state)) {
    slot.evaluation =
        grasp_.EvaluateOnState(state, object, /*decide_only=*/true,
                               object == 0 ? std::optional(TargetOcclusion(state)) : std::nullopt);
    slot.object = object;
    slot.state = state;
    slot.drops.reset();
  }
  return slot;
}

const perception::GraspEvaluation& ClutterProblem::EvaluateGrasp(const core::State& state,
                                                                 int object) const {
  return GraspSlot(state, object).evaluation;
}

bool ClutterProblem::LiftingDrops(const core::State& state, int object) const {
  CachedGrasp& slot = GraspSlot(state, object);
  if (!slot.drops) {
    slot.drops = !cell::ToppledByRemoving(state, object, config_.cell.support).empty();
  }
  return *slot.drops;
}

double ClutterProblem::TargetOcclusion(const core::State& state) const {
  if (!(occlusion_memo_.state == state)) {
    occlusion_memo_.state = state;
    occlusion_memo_.occlusion = core::OcclusionRatio(state);
  }
  return occlusion_memo_.occlusion;
}

bool ClutterProblem::Graspable(const core::State& state, int object) const {
  return state.objects[object].present && EvaluateGrasp(state, object).graspable;
}

double ClutterProblem::GraspSuccess(const core::State& state, int object) const {
  if (!state.objects[object].present) return 0.0;
  const perception::GraspEvaluation& grasp = EvaluateGrasp(state, object);
  if (grasp.graspable) return 1.0;
  if (!config_.graded_grasp || grasp.occlusion >= config_.cell.grasp.max_occlusion) return 0.0;
  return std::clamp((grasp.score - config_.graded_from_score) /
                        (config_.graded_sure_score - config_.graded_from_score),
                    0.0, 1.0);
}

bool ClutterProblem::SlideFeasible(const core::State& state, const core::Slide& slide) const {
  const core::Vec2 direction = core::SlideDirectionVector(slide.direction);
  std::optional<core::Vec3> supporter;
  if (slide.support != core::kNoSupport) {
    const auto contact = cell::SupportContact(state, slide.support, direction, config_.cell.hands);
    if (!contact) return false;
    supporter = contact->first;
  }
  return cell::PressContact(state, 0, direction, slide.distance_m, supporter, config_.cell.hands)
      .has_value();
}

bool Grippable(const core::State& state, int k, const cell::GripperConfig& gripper,
               double max_occlusion) {
  return state.objects[k].present && cell::FitsJaws(state.objects[k], gripper) &&
         core::OcclusionRatio(state, k) <= max_occlusion;
}

bool ClutterProblem::Removable(const core::State& state, int k) const {
  return Grippable(state, k, config_.cell.hands.gripper, config_.removable_max_occlusion);
}

bool ClutterProblem::FeasibleOnBelief(const core::Slide& slide) const {
  // Particles spread over the belief: the world refuses a slide its true pile does not allow,
  // and the hidden extents are what the particles disagree on.
  const size_t count = particles_.size();
  const size_t checked = std::min<size_t>(count, config_.feasibility_particles);
  for (size_t i = 0; i < checked; ++i) {
    if (!SlideFeasible(particles_[i * count / checked], slide)) return false;
  }
  return true;
}

void ClutterProblem::SetRoot(std::vector<core::State> particles, bool removing, size_t root_steps) {
  if (particles.empty()) throw core::InputError("planner", "belief", "has no particles");
  particles_ = std::move(particles);
  removing_ = removing;
  root_steps_ = root_steps;
}

uint64_t ClutterProblem::ObservationKeyOf(const core::Observation& observation,
                                          const std::vector<core::Rgb>& colors) const {
  uint64_t hash = kKeySeed;
  for (const core::Rgb& color : colors) {
    const core::ObservedBox* box = observation.FindColor(color);
    hash = box ? MixSeen(hash, true, box->center, box->yaw, config_.grid)
               : MixSeen(hash, false, core::Vec2::Zero(), 0.0, config_.grid);
  }
  return hash;
}

uint64_t ClutterProblem::ObservationKey(const core::State& state) const {
  thread_local std::vector<perception::PredictedBox> seen;
  perception::PredictObservationInto(state, camera_, &seen);
  uint64_t hash = kKeySeed;
  for (const perception::PredictedBox& box : seen) {
    hash = MixSeen(hash, box.visible, box.center, box.yaw, config_.grid);
  }
  return hash;
}

pomdp::StepResult ClutterProblem::Step(core::State& state, int action, core::Rng& rng) const {
  return StepObserving(state, action, rng, /*observe=*/true);
}

pomdp::StepResult ClutterProblem::RolloutStep(core::State& state, int action,
                                              core::Rng& rng) const {
  return StepObserving(state, action, rng, /*observe=*/false);
}

pomdp::StepResult ClutterProblem::StepObserving(core::State& state, int action, core::Rng& rng,
                                                bool observe) const {
  pomdp::StepResult result;
  if (actions_.IsGrasp(action)) {
    // The expected reward (exact, so no sampling noise enters the search).
    const double success = GraspSuccess(state);
    result.reward = success * config_.grasp_reward - (1.0 - success) * config_.failure_penalty;
    // Beyond the paper, whose success forgives it: lifting the target from under a box that
    // rests on it drops that box, a collapse like a remove's.
    if (config_.clean_grasp && success > 0.0 && LiftingDrops(state, 0)) {
      result.reward -= success * config_.collapse_penalty;
    }
    result.terminal = true;
    return result;
  }
  if (actions_.IsRemove(action)) {
    const int object = std::get<core::Remove>(actions_.Decode(action)).object;
    // Graded as the grasp is, but sampled: a failed remove leaves the box where it was, and the
    // search branches on which happened.
    const double success = GraspSuccess(state, object);
    if (success >= 1.0 || (success > 0.0 && rng.Bernoulli(success))) {
      // A box resting on the one lifted away, or balanced by it, falls: a collapse.
      const bool drops = LiftingDrops(state, object);
      state.objects[object].present = false;
      if (drops && config_.collapse_penalty > 0.0) {
        result.reward = -config_.collapse_penalty;
        result.terminal = true;
        return result;
      }
    } else {
      result.reward = -config_.failure_penalty;
    }
    if (observe) result.observation = ObservationKey(state);
    return result;
  }
  const core::Slide slide = std::get<core::Slide>(actions_.Decode(action));
  const double occlusion_before = TargetOcclusion(state);
  // Per thread, so that the state's buffers are reused (the engine's hot loop allocates nothing).
  thread_local core::State next;
  thread_local model::Workspace ws;
  model_.PredictInto(state, slide, &rng, ws, &next);
  double moved = 0.0;
  bool collapse = false;
  for (int k = 1; k < state.size(); ++k) {
    if (!state.objects[k].present) continue;
    const core::Vec3 shift = next.objects[k].pos - state.objects[k].pos;
    moved += shift.norm();
    if (-shift.z() > config_.cell.collapse.drop_m) collapse = true;
  }
  // The network predicts a box's median outcome, and a fall is the minority outcome of almost
  // every situation it is in (docs/model.md): a box predicted to stay where physics cannot keep
  // it is one that falls. So a predicted state in which the slide has brought a box's load over
  // its tipping line is a collapse too, by the same test as a remove's.
  // Only worth the margins when a collapse costs something.
  for (int k = 1; k < state.size() && !collapse && config_.collapse_penalty > 0.0; ++k) {
    if (state.objects[k].present && next.objects[k].present) {
      // The held box is not dragged: the hand keeps it still, as a remove leaves the others.
      const double line = k == slide.support ? config_.cell.support.remove_topple_line_m
                                             : config_.cell.support.slide_topple_line_m;
      collapse = cell::BroughtPastTippingLine(state, next, k, line, config_.cell.support);
    }
  }
  const double occlusion_after = TargetOcclusion(next);
  const double occlusion_reward = std::clamp(
      (occlusion_before - occlusion_after) / std::max(occlusion_before, 0.01) - 1.0, -1.0, 0.0);
  const double moving_reward = -std::min(1.0, moved / config_.moving_scale_m);
  result.reward = config_.occlusion_weight * occlusion_reward + moving_reward;
  if (collapse && config_.collapse_penalty > 0.0) {
    result.reward -= config_.collapse_penalty;
    result.terminal = true;
  }
  std::swap(state, next);
  if (observe && !result.terminal) result.observation = ObservationKey(state);
  return result;
}

void ClutterProblem::LegalActions(const core::State& state, const pomdp::History& history,
                                  std::vector<int>* actions) const {
  const int n = state.size();
  if (!state.objects[0].present) return;
  const bool at_root = history.size() == root_steps_;
  // Below the root the paper's rule holds in the tree as in the real loop: a graspable target
  // is grasped (the agent grasps without searching), so nothing else is worth a visit there.
  if (!at_root && Graspable(state, 0)) {
    actions->push_back(actions_.Encode(core::Grasp{}));
    return;
  }
  // Below the root only the actions that can matter (a search of 1000 simulations tries every
  // action of a node once before it repeats any, so 17 n + 1 of them would leave the tree one
  // level deep): slides that uncover the target, holding nothing or a box lying on it, and
  // removes of boxes on or beside it.
  const core::OrientedRect target = state.objects[0].Geometry().Footprint();
  core::OrientedRect around = target;
  around.half_extent += core::Vec2::Constant(config_.nearby_m);
  // Holding matters only for a box the slide can move: at the root one lying over the target,
  // riding on such a box, or within nearby_m of the target (it may be pushed); below it, one
  // lying over the target.
  auto relevant_support = [&](int k) {
    if (cell::LiesAboveTarget(state, k)) return true;
    if (!at_root) return false;
    if (core::RectOverlapArea(state.objects[k].Geometry().Footprint(), around) > 0.0) return true;
    for (int j = 1; j < n; ++j) {
      if (j != k && cell::LiesAboveTarget(state, j) &&
          cell::RestsOn(state, k, j, config_.cell.support)) {
        return true;
      }
    }
    return false;
  };
  // Removes only of boxes on or beside the target, at the root too: taking a box away from
  // elsewhere changes nothing for the target, and a remove costs nothing in the paper's rewards.
  auto relevant_remove = [&](int k) {
    return core::RectOverlapArea(state.objects[k].Geometry().Footprint(), around) > 0.0;
  };
  // After a remove, only removes or the grasp (the paper's rule, in the tree as in rollouts).
  const bool removing = Removing(history);
  // The pusher presses on the target's visible top.
  const double occlusion = TargetOcclusion(state);
  if (occlusion < 0.999 && !removing) {
    // The root offers every direction; below it, only those that uncover the target (all of
    // them when none does).
    for (const double distance : config_.slide_distances_m) {
      bool uncovering[kDirections];
      const int uncovering_count =
          at_root ? 0 : UncoveringDirections(state, occlusion, distance, uncovering);
      for (int support = -1; support < n; ++support) {
        if (support == 0) continue;
        if (support > 0 && (!config_.allow_support || !state.objects[support].present ||
                            !relevant_support(support))) {
          continue;
        }
        for (int direction = 0; direction < kDirections; ++direction) {
          // Nothing covers the target: any direction may free it from its neighbours.
          if (uncovering_count > 0 && !uncovering[direction]) continue;
          const core::Slide slide{direction, distance, support};
          if (at_root && !FeasibleOnBelief(slide)) continue;
          actions->push_back(actions_.Encode(slide));
        }
      }
    }
  }
  if (config_.allow_remove) {
    for (int k = 1; k < n; ++k) {
      // At the root, also only boxes some grasp fits (the fingers find room beside them).
      if (state.objects[k].present && relevant_remove(k) && Removable(state, k) &&
          (!at_root || GraspSuccess(state, k) > 0.0)) {
        actions->push_back(actions_.Encode(core::Remove{k}));
      }
    }
  }
  actions->push_back(actions_.Encode(core::Grasp{}));
}

void ClutterProblem::PreferredActions(const core::State& state, const pomdp::History& history,
                                      std::vector<int>* actions) const {
  (void)history;
  if (Graspable(state, 0)) {
    actions->push_back(actions_.Encode(core::Grasp{}));
    return;
  }
  // Otherwise the highest removable box over the target, simple's order, as POMCP's domain
  // knowledge: the search leaves that order on evidence only (a remove's value is a handful of
  // sampled outcomes; docs/decisions.md).
  if (!config_.allow_remove) return;
  const int highest = HighestBoxOverTarget(state, [&](int k) { return Removable(state, k); });
  if (highest > 0) actions->push_back(actions_.Encode(core::Remove{highest}));
}

int ClutterProblem::RolloutAction(const core::State& state, const pomdp::History& history,
                                  core::Rng& rng) const {
  if (!state.objects[0].present) return -1;
  const int grasp = actions_.Encode(core::Grasp{});
  // Graspable, or (graded) uncovered with some grasp that fits: nothing a rollout's random
  // slide does is worth more than trying.
  if (GraspSuccess(state) > 0.0) return grasp;
  const int n = state.size();
  if (Removing(history)) {
    // Only removes of boxes above the target, or the grasp (the paper's rule); of the removes,
    // the highest box's, as the simple baseline takes them: chosen uniformly, a rollout lifted a
    // lower box from under a higher one about as often as not (docs/decisions.md).
    const int chosen = HighestBoxOverTarget(state, [&](int k) { return Removable(state, k); });
    return chosen > 0 ? actions_.Encode(core::Remove{chosen}) : grasp;
  }
  const double occlusion = TargetOcclusion(state);
  if (occlusion >= 0.999) return grasp;
  // A direction that uncovers some of the target, uniformly among them.
  bool uncovering[kDirections];
  const double distance = config_.slide_distances_m.front();
  UncoveringDirections(state, occlusion, distance, uncovering);
  int direction = -1, candidates = 0;
  for (int d = 0; d < kDirections; ++d) {
    if (uncovering[d] && rng.UniformInt(++candidates) == 0) direction = d;
  }
  if (direction < 0) direction = rng.UniformInt(kDirections);
  // Hold, half of the time, the box above the target that covers most of it (the one a slide
  // would drag along).
  int support = core::kNoSupport;
  if (config_.allow_support && rng.Bernoulli(0.5)) {
    double best = 0.0;
    const core::OrientedRect target = state.objects[0].Geometry().Footprint();
    for (int k = 1; k < n; ++k) {
      if (!cell::LiesAboveTarget(state, k)) continue;
      const double overlap = core::RectOverlapArea(state.objects[k].Geometry().Footprint(), target);
      if (overlap > best) {
        best = overlap;
        support = k;
      }
    }
  }
  return actions_.Encode(core::Slide{direction, distance, support});
}

}  // namespace clutterpick::planner
