#include "clutterpick/pomdp/rocksample.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "clutterpick/core/error.h"

namespace clutterpick::pomdp {

RockSample::RockSample(int size, int rocks) : size_(size) {
  if (size < 1)
    throw core::InputError("rocksample", "size", "must be at least 1, got " + std::to_string(size));
  if (rocks < 0 || rocks > size * size || rocks > kMaxRocks) {
    throw core::InputError("rocksample", "rocks",
                           "must be in [0, " + std::to_string(std::min(size * size, kMaxRocks)) +
                               "] for a " + std::to_string(size) + " x " + std::to_string(size) +
                               " grid, got " + std::to_string(rocks));
  }
  if (size == 7 && rocks == 8) {
    rock_cells_ = {{2, 0}, {0, 1}, {3, 1}, {6, 3}, {2, 4}, {3, 4}, {5, 5}, {1, 6}};
    start_ = {0, 3};
  } else if (size == 11 && rocks == 11) {
    rock_cells_ = {{0, 3}, {0, 7}, {1, 8}, {2, 4}, {3, 3}, {3, 8},
                   {4, 3}, {5, 8}, {6, 1}, {9, 3}, {9, 9}};
    start_ = {0, 5};
  } else {
    core::Rng layout(0);
    while (static_cast<int>(rock_cells_.size()) < rocks) {
      const Cell c{layout.UniformInt(size), layout.UniformInt(size)};
      if (std::none_of(rock_cells_.begin(), rock_cells_.end(),
                       [&](const Cell& r) { return r.x == c.x && r.y == c.y; })) {
        rock_cells_.push_back(c);
      }
    }
    start_ = {0, size / 2};
  }
  grid_.assign(static_cast<size_t>(size) * size, -1);
  for (size_t i = 0; i < rock_cells_.size(); ++i) {
    grid_[static_cast<size_t>(rock_cells_[i].y) * size + rock_cells_[i].x] = static_cast<int>(i);
  }
}

double RockSample::CheckAccuracy(const RockSampleState& state, int rock) const {
  const double d = std::hypot(state.x - rock_cells_[rock].x, state.y - rock_cells_[rock].y);
  return 0.5 * (1.0 + std::pow(2.0, -d / half_efficiency_distance_));
}

RockSampleState RockSample::SampleStartState(core::Rng& rng) const {
  RockSampleState s;
  s.x = static_cast<int8_t>(start_.x);
  s.y = static_cast<int8_t>(start_.y);
  for (int i = 0; i < rocks(); ++i) {
    if (rng.Bernoulli(0.5)) s.good |= 1u << i;
  }
  return s;
}

uint64_t RockSample::Report(const RockSampleState& state, int rock, core::Rng& rng) const {
  const bool good = (state.good >> rock) & 1u;
  const bool right = rng.Bernoulli(CheckAccuracy(state, rock));
  return good == right ? kGood : kBad;
}

StepResult RockSample::Step(Workspace&, RockSampleState& s, int action, core::Rng& rng) const {
  StepResult r;
  switch (action) {
    case kEast:
      if (s.x + 1 >= size_) return {kNone, 10.0, true};
      ++s.x;
      break;
    case kNorth:
      if (s.y + 1 < size_)
        ++s.y;
      else
        r.reward = -100.0;
      break;
    case kSouth:
      if (s.y > 0)
        --s.y;
      else
        r.reward = -100.0;
      break;
    case kWest:
      if (s.x > 0)
        --s.x;
      else
        r.reward = -100.0;
      break;
    case kSample: {
      const int rock = RockAt(s.x, s.y);
      if (rock < 0 || ((s.collected >> rock) & 1u)) {
        r.reward = -100.0;
        break;
      }
      s.collected |= 1u << rock;
      r.reward = ((s.good >> rock) & 1u) ? 10.0 : -10.0;
      s.good &= ~(1u << rock);
      break;
    }
    default: {
      const int rock = action - kFirstCheck;
      r.observation = Report(s, rock, rng);
      s.reports[rock] = static_cast<int8_t>(s.reports[rock] + (r.observation == kGood ? 1 : -1));
      s.checks[rock] = static_cast<int8_t>(std::min(100, s.checks[rock] + 1));
      if (CheckAccuracy(s, rock) >= 1.0) s.settled |= 1u << rock;
    }
  }
  return r;
}

void RockSample::LegalActions(Workspace&, const RockSampleState& s, const History&,
                              std::vector<int>* actions) const {
  if (s.y + 1 < size_) actions->push_back(kNorth);
  actions->push_back(kEast);
  if (s.y > 0) actions->push_back(kSouth);
  if (s.x > 0) actions->push_back(kWest);
  const int here = RockAt(s.x, s.y);
  if (here >= 0 && !((s.collected >> here) & 1u)) actions->push_back(kSample);
  for (int rock = 0; rock < rocks(); ++rock) {
    if (!((s.collected >> rock) & 1u)) actions->push_back(kFirstCheck + rock);
  }
}

void RockSample::PreferredActions(Workspace&, const RockSampleState& s, const History&,
                                  std::vector<int>* actions) const {
  const int here = RockAt(s.x, s.y);
  if (here >= 0 && !((s.collected >> here) & 1u) && s.reports[here] > 0) {
    actions->push_back(kSample);
    return;
  }
  bool all_bad = true, north = false, south = false, west = false, east = false;
  for (int rock = 0; rock < rocks(); ++rock) {
    if (((s.collected >> rock) & 1u) || s.reports[rock] < 0) continue;
    all_bad = false;
    north |= rock_cells_[rock].y > s.y;
    south |= rock_cells_[rock].y < s.y;
    west |= rock_cells_[rock].x < s.x;
    east |= rock_cells_[rock].x > s.x;
  }
  if (all_bad) {
    actions->push_back(kEast);
    return;
  }
  if (s.y + 1 < size_ && north) actions->push_back(kNorth);
  if (east) actions->push_back(kEast);
  if (s.y > 0 && south) actions->push_back(kSouth);
  if (s.x > 0 && west) actions->push_back(kWest);
  for (int rock = 0; rock < rocks(); ++rock) {
    if (!((s.collected >> rock) & 1u) && !((s.settled >> rock) & 1u) && s.checks[rock] < 5 &&
        std::abs(s.reports[rock]) < 2) {
      actions->push_back(kFirstCheck + rock);
    }
  }
}

int RockSample::RolloutAction(Workspace& ws, const RockSampleState& s, const History& history,
                              core::Rng& rng) const {
  std::vector<int>& choices = ws.legal_actions;
  choices.clear();
  PreferredActions(ws, s, history, &choices);
  if (choices.empty()) LegalActions(ws, s, history, &choices);
  return choices[rng.UniformInt(static_cast<int>(choices.size()))];
}

bool RockSample::Reinvigorate(Workspace&, RockSampleState* s, uint64_t simulated_observation,
                              const History& history, core::Rng& rng) const {
  if (rocks() > 0) s->good ^= 1u << rng.UniformInt(rocks());
  const HistoryEntry& last = history.back();
  if (last.action < kFirstCheck) return true;
  const int rock = last.action - kFirstCheck;
  if (Report(*s, rock, rng) != last.observation) return false;
  // The step counted the simulated report; count the real one instead.
  if (last.observation == kGood && simulated_observation == kBad) s->reports[rock] += 2;
  if (last.observation == kBad && simulated_observation == kGood) s->reports[rock] -= 2;
  return true;
}

}  // namespace clutterpick::pomdp
