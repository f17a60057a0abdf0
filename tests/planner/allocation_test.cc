// The planner's hot loop allocates nothing: a slide simulated in the clutter POMDP, once its
// buffers have grown, under a counting global operator new (this program's own).
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <new>

#include <gtest/gtest.h>

#include "clutterpick/model/mlp_model.h"
#include "clutterpick/planner/clutter_problem.h"
#include "common/piles.h"

namespace {

std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace clutterpick::planner {
namespace {

using test_piles::Object;

// A pile with every relation a slide's step evaluates: a box on the target (carried and
// covering it), one across the target's edge and a neighbour, one beside it, one on that.
core::State Pile() {
  return core::State{
      {Object(0.0, 0.0, 0.02, 0.12, 0.08, 0.04), Object(0.02, 0.0, 0.06, 0.06, 0.06, 0.04),
       Object(0.09, 0.05, 0.06, 0.10, 0.06, 0.04, 0.3), Object(0.12, 0.05, 0.02, 0.08, 0.08, 0.04),
       Object(-0.12, 0.0, 0.02, 0.06, 0.10, 0.04), Object(-0.12, 0.0, 0.06, 0.05, 0.05, 0.04)}};
}

// Allocations over `repeats` passes of every slide action of `problem` on `pile`, after one
// pass that lets the buffers grow.
long SlideStepAllocations(const ClutterProblem& problem, const core::State& pile, int repeats) {
  core::Rng rng(7);
  core::State state = pile;
  ClutterWorkspace ws = problem.NewWorkspace();
  auto pass = [&] {
    for (int a = 0; a < problem.NumActions(); ++a) {
      if (!problem.actions().IsSlide(a)) continue;
      state = pile;  // assignment reuses the state's buffer
      problem.Step(ws, state, a, rng);
    }
  };
  pass();
  g_allocations = 0;
  g_counting = true;
  for (int r = 0; r < repeats; ++r) pass();
  g_counting = false;
  return g_allocations.load();
}

TEST(AllocationTest, ASlideStepAllocatesNothingOnceWarm) {
  // The static model: everything the step does is the planner's own code (the model's slot
  // order and encoding, the occlusion, the support graph, the predicted observation).
  const core::State pile = Pile();
  const model::StaticModel model;
  const cell::CellConfig cell;
  const ClutterProblem problem({pile}, model, ClutterConfig{}, cell, core::Table{});
  EXPECT_EQ(SlideStepAllocations(problem, pile, 3), 0);
}

TEST(AllocationTest, WithTheNetworkASlideStepAllocatesNothingOnceWarm) {
  // The shipped network runs on packed weights and per-thread buffers: once warm, neither the
  // network's calls nor the planner's part (the input encoding, applying the outputs and the
  // rest of the step) allocate.
  const auto network = model::MlpModel::Load(
      std::filesystem::path(CLUTTERPICK_SOURCE_DIR) / "models" / "default.pt", cell::CellConfig{});
  const core::State pile = Pile();
  const cell::CellConfig cell;
  const ClutterProblem problem({pile}, network, ClutterConfig{}, cell, core::Table{});
  std::vector<core::State> slots(1, model::ToSlots(pile, model::SlotOrder(pile, 0, 1)));
  std::vector<model::SlideAction> actions{{0.0, 0.03, true}};
  std::vector<core::State> out;
  core::Rng rng(7);
  model::Workspace ws;
  network.PredictSlotsInto(slots, actions, &rng, ws, &out);
  g_allocations = 0;
  g_counting = true;
  for (int c = 0; c < 100; ++c) network.PredictSlotsInto(slots, actions, &rng, ws, &out);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  // The network's noise makes every pass's predicted states new, so a buffer may still grow
  // once in a while (the static model's test counts exactly); an allocation per step would be
  // one per network call, some two hundred here.
  EXPECT_LE(SlideStepAllocations(problem, pile, 1), 2);
}

TEST(AllocationTest, TheNetworksInputEncodingAllocatesNothingOnceWarm) {
  // The encoding plans the hands' contacts on every call (cell::SupportContact, PressContact).
  const core::State pile = Pile();
  float input[model::kInputSize];
  const cell::CellConfig cell;
  std::vector<core::State> slots;
  for (int support : {core::kNoSupport, 1, 2, 3}) {
    slots.push_back(model::ToSlots(pile, model::SlotOrder(pile, 0, support)));
  }
  auto pass = [&] {
    for (size_t i = 0; i < slots.size(); ++i) {
      for (int d = 0; d < core::kSlideDirections; ++d) {
        model::EncodeInput(slots[i], {core::SlideDirectionAngle(d), 0.03, i > 0}, input, cell);
      }
    }
  };
  pass();
  g_allocations = 0;
  g_counting = true;
  pass();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace clutterpick::planner
