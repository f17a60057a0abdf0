#pragma once

#include <cstdint>
#include <vector>

#include "clutterpick/eval/episode.h"
#include "clutterpick/model/dataset.h"

namespace clutterpick::eval {

// An episode in full as bytes (CBOR): every field, doubles bit for bit and the depth previews,
// so that an episode run elsewhere (another MPI rank, or an earlier run being resumed) gives
// the same tables, results.json and report as one run here. Throws std::runtime_error on
// bytes that are not such a record.
std::vector<uint8_t> EpisodeToBytes(const EpisodeResult& episode);
EpisodeResult EpisodeFromBytes(const std::vector<uint8_t>& bytes);

// A dataset row the same way, for rows made on another rank.
std::vector<uint8_t> SampleToBytes(const model::Sample& sample);
model::Sample SampleFromBytes(const std::vector<uint8_t>& bytes);

}  // namespace clutterpick::eval
