#include <hdf5.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>

#include "clutterpick/core/error.h"
#include "clutterpick/eval/data_generation.h"
#include "clutterpick/model/dataset.h"
#include "clutterpick/model/mlp_model.h"
#include "clutterpick/model/model_eval.h"
#include "clutterpick/model/transition_model.h"

namespace clutterpick::model {
namespace {

namespace fs = std::filesystem;
using core::Vec2;
using core::Vec3;

fs::path TempFile(const std::string& name) { return fs::path(::testing::TempDir()) / name; }

eval::GenerationConfig SmallSim(long samples, unsigned long seed) {
  eval::GenerationConfig config;
  config.samples = samples;
  config.seed = seed;
  return config;
}

// A few simulated samples, made once for the whole program.
const std::vector<Sample>& SimSamples() {
  static const std::vector<Sample> samples = [] {
    const eval::GenerationConfig config = SmallSim(8, 11);
    std::vector<Sample> out;
    for (long i = 0; i < config.samples; ++i) out.push_back(*eval::SimSample(config, i));
    return out;
  }();
  return samples;
}

void ExpectSameState(const core::State& a, const core::State& b, double tolerance) {
  ASSERT_EQ(a.size(), b.size());
  for (int k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.objects[k].present, b.objects[k].present) << k;
    if (!a.objects[k].present) continue;
    EXPECT_LE((a.objects[k].pos - b.objects[k].pos).norm(), tolerance) << "slot " << k;
    EXPECT_LE(core::YawDistance(a.objects[k].yaw, b.objects[k].yaw), 1e-6 + tolerance * 10)
        << "slot " << k;
    EXPECT_LE((a.objects[k].size - b.objects[k].size).norm(), 1e-12) << "slot " << k;
  }
}

TEST(DatasetTest, SimulatedSamplesSlideTheMovedBoxAndKeepSlotOrder) {
  for (const Sample& s : SimSamples()) {
    ASSERT_EQ(s.before.size(), kSlots);
    ASSERT_TRUE(s.before.objects[0].present);
    // The moved box went some way along the commanded direction.
    const Vec2 moved = (s.after.objects[0].pos - s.before.objects[0].pos).head<2>();
    const Vec2 direction(std::cos(s.action.angle_rad), std::sin(s.action.angle_rad));
    EXPECT_GT(moved.dot(direction), 0.005);
    // The others follow by distance from the moved box (after the held one).
    double last = 0.0;
    for (int k = s.action.supported ? 2 : 1; k < kSlots && s.before.objects[k].present; ++k) {
      const double d = (s.before.objects[k].pos - s.before.objects[0].pos).head<2>().norm();
      EXPECT_GE(d, last - 1e-12);
      last = d;
    }
  }
}

TEST(DatasetTest, RoundTripsThroughHdf5Unchanged) {
  Dataset data;
  data.samples = SimSamples();
  data.attributes = {{"kind", "sim"}, {"seed", "11"}};
  const fs::path file = TempFile("roundtrip.h5");
  SaveDataset(data, file);
  const Dataset back = LoadDataset(file);
  ASSERT_EQ(back.samples.size(), data.samples.size());
  EXPECT_EQ(back.attributes.at("kind"), "sim");
  EXPECT_EQ(back.attributes.at("seed"), "11");
  for (size_t i = 0; i < data.samples.size(); ++i) {
    ExpectSameState(back.samples[i].before, data.samples[i].before, 0.0);
    ExpectSameState(back.samples[i].after, data.samples[i].after, 0.0);
    // The file stores the direction's cos and sin; the angle read back is within an ulp.
    for (int c = 0; c < kActionColumns; ++c) {
      EXPECT_NEAR(ActionColumns(back.samples[i])[c], ActionColumns(data.samples[i])[c], 1e-15);
    }
    EXPECT_EQ(back.samples[i].action.supported, data.samples[i].action.supported);
  }
  // Saved again, the file reads back bit for bit the same.
  const fs::path again = TempFile("roundtrip_again.h5");
  SaveDataset(back, again);
  const Dataset twice = LoadDataset(again);
  for (size_t i = 0; i < data.samples.size(); ++i) {
    EXPECT_EQ(ActionColumns(twice.samples[i]), ActionColumns(back.samples[i]));
    ExpectSameState(twice.samples[i].after, back.samples[i].after, 0.0);
  }
}

TEST(DatasetTest, GenerationResumesAnInterruptedFileWithoutDuplicatingRows) {
  const eval::GenerationConfig config = SmallSim(5, 21);
  const fs::path whole = TempFile("whole.h5");
  const fs::path resumed = TempFile("resumed.h5");
  fs::remove(whole);
  fs::remove(resumed);
  eval::GenerateDataset(config, whole);
  // An interrupted run: two complete rows, then half-written rows past the count.
  {
    DatasetWriter writer(resumed, config.Attributes());
    const Dataset first = LoadDataset(whole);
    writer.Append({first.samples[0], first.samples[1]});
  }
  {
    const hid_t file = H5Fopen(resumed.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t set = H5Dopen2(file, "action", H5P_DEFAULT);
    hsize_t extent[2] = {4, kActionColumns};
    H5Dset_extent(set, extent);  // two garbage rows that no count vouches for
    H5Dclose(set);
    H5Fclose(file);
  }
  eval::GenerateDataset(config, resumed);
  const Dataset a = LoadDataset(whole);
  const Dataset b = LoadDataset(resumed);
  ASSERT_EQ(b.samples.size(), 5u);
  for (size_t i = 0; i < a.samples.size(); ++i) {
    ExpectSameState(b.samples[i].before, a.samples[i].before, 0.0);
    ExpectSameState(b.samples[i].after, a.samples[i].after, 0.0);
  }
  // Resuming with other parameters is refused, naming the parameter.
  eval::GenerationConfig other = config;
  other.seed = 22;
  try {
    eval::GenerateDataset(other, resumed);
    FAIL() << "a file of another seed was resumed";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.path(), "seed");
  }
}

TEST(DatasetTest, AMissingColumnOrAForeignFileIsOneClearError) {
  Dataset data;
  data.samples = {SimSamples().front()};
  const fs::path file = TempFile("missing_column.h5");
  SaveDataset(data, file);
  {
    const hid_t h = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(h, "state_after", H5P_DEFAULT);
    H5Fclose(h);
  }
  try {
    LoadDataset(file);
    FAIL() << "loaded a dataset without state_after";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.path(), "state_after");
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos);
  }
  const fs::path text = TempFile("not_hdf5.h5");
  std::ofstream(text) << "hello";
  EXPECT_THROW(LoadDataset(text), core::InputError);
}

// The outcome of physics turns with the scene: a hand-made calm pile (a box on the target,
// held), slid, then the whole scene turned a quarter and moved, slid again.
TEST(DatasetTest, ATransformedSampleObeysPhysicsInvariance) {
  core::State pile;
  pile.objects.resize(kSlots);
  for (auto& o : pile.objects) o.present = false;
  pile.objects[0] = {Vec3(0.0, 0.0, 0.02), 0.0, Vec3(0.14, 0.09, 0.04), true};
  pile.objects[1] = {Vec3(0.04, 0.0, 0.065), 0.2, Vec3(0.06, 0.06, 0.05), true};
  pile.objects[2] = {Vec3(-0.15, 0.08, 0.025), 0.4, Vec3(0.08, 0.06, 0.05), true};
  const SlideAction action{0.0, 0.03, true};
  const PhysicsModel physics;
  const core::State after = physics.PredictSlots({pile}, {action}, nullptr).front();
  const Sample recorded{pile, after, action};
  const Sample turned = eval::Transformed(recorded, 0.5 * std::numbers::pi, Vec2(0.03, -0.02));
  ASSERT_TRUE(eval::InsideTable(turned, Vec2(0.6, 0.5)));
  const core::State replayed =
      physics.PredictSlots({turned.before}, {turned.action}, nullptr).front();
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT((replayed.objects[k].pos - turned.after.objects[k].pos).norm(), 0.003) << k;
  }
  // And the slide did something: the target moved about 3 cm, the held box stayed.
  EXPECT_NEAR((after.objects[0].pos - pile.objects[0].pos).norm(), 0.03, 0.005);
  EXPECT_LT((after.objects[1].pos - pile.objects[1].pos).norm(), 0.005);
}

TEST(TransitionModelTest, TheStaticModelMovesOnlyTheTargetByTheCommandedVector) {
  const StaticModel model;
  const core::State state = SimSamples().front().before;
  const SlideAction action{0.5, 0.03, false};
  const core::State after = model.PredictSlots({state}, {action}, nullptr).front();
  EXPECT_NEAR(
      (after.objects[0].pos - state.objects[0].pos - 0.03 * Vec3(std::cos(0.5), std::sin(0.5), 0))
          .norm(),
      0.0, 1e-12);
  for (int k = 1; k < kSlots; ++k) EXPECT_EQ(after.objects[k].pos, state.objects[k].pos);
}

TEST(TransitionModelTest, TrainingOnATinyDatasetDrivesTheLossDownDeterministically) {
  TrainConfig config;
  config.epochs = 150;
  config.batch_size = 4;
  config.learning_rate = 1e-3;
  config.seed = 5;
  std::vector<EpochLoss> history;
  const MlpModel model = MlpModel::Train(SimSamples(), config, &history);
  ASSERT_EQ(history.size(), 150u);
  EXPECT_LT(history.back().train, 0.2 * history.front().train);
  // The same seed gives the same network.
  const MlpModel again = MlpModel::Train(SimSamples(), config, nullptr);
  const Sample& s = SimSamples().front();
  const core::State a = model.PredictSlots({s.before}, {s.action}, nullptr).front();
  const core::State b = again.PredictSlots({s.before}, {s.action}, nullptr).front();
  ExpectSameState(a, b, 0.0);
  // Saved and loaded, it predicts the same.
  const fs::path file = TempFile("tiny.pt");
  model.Save(file);
  const MlpModel loaded = MlpModel::Load(file);
  ExpectSameState(loaded.PredictSlots({s.before}, {s.action}, nullptr).front(), a, 0.0);
  EXPECT_DOUBLE_EQ(loaded.target_sigma_m(), model.target_sigma_m());
}

TEST(TransitionModelTest, BatchedAndSinglePredictionsAgree) {
  TrainConfig config;
  config.epochs = 3;
  const MlpModel mlp = MlpModel::Train(SimSamples(), config, nullptr);
  const StaticModel fixed;
  std::vector<core::State> states;
  std::vector<core::Slide> slides;
  for (const Sample& s : SimSamples()) {
    core::State state = s.before;  // slot order is a valid State order: target first
    states.push_back(state);
    slides.push_back(
        {static_cast<int>(states.size() % 16), 0.03, s.action.supported ? 1 : core::kNoSupport});
  }
  for (const TransitionModel* model :
       {static_cast<const TransitionModel*>(&mlp), static_cast<const TransitionModel*>(&fixed)}) {
    const std::vector<core::State> batch = model->PredictBatch(states, slides, nullptr);
    for (size_t i = 0; i < states.size(); ++i) {
      ExpectSameState(model->Predict(states[i], slides[i], nullptr), batch[i], 1e-6);
    }
  }
}

TEST(TransitionModelTest, BadModelFilesAreOneClearError) {
  // Not there, not a model, truncated.
  EXPECT_THROW(MlpModel::Load(TempFile("nothing.pt")), core::InputError);
  const fs::path text = TempFile("text.pt");
  std::ofstream(text) << "not a model";
  EXPECT_THROW(MlpModel::Load(text), core::InputError);
  TrainConfig config;
  config.epochs = 1;
  const fs::path good = TempFile("good.pt");
  MlpModel::Train(SimSamples(), config, nullptr).Save(good);
  const fs::path truncated = TempFile("truncated.pt");
  fs::copy_file(good, truncated, fs::copy_options::overwrite_existing);
  fs::resize_file(truncated, fs::file_size(good) / 2);
  try {
    MlpModel::Load(truncated);
    FAIL() << "loaded half a model";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(truncated.string()), std::string::npos);
  }
  // A model built for another input size.
  torch::serialize::OutputArchive archive;
  archive.write("clutterpick_format", torch::tensor({int64_t{1}}));
  archive.write("input_size", torch::tensor({int64_t{80}}));
  const fs::path wrong = TempFile("wrong_size.pt");
  archive.save_to(wrong.string());
  try {
    MlpModel::Load(wrong);
    FAIL() << "loaded a model of 80 inputs";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.path(), "input_size");
    EXPECT_NE(std::string(e.what()).find("80"), std::string::npos);
  }
}

}  // namespace
}  // namespace clutterpick::model
