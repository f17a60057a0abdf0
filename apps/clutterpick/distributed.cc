#include "distributed.h"

#include <mpi.h>

#include <cstdlib>

namespace clutterpick::app {
namespace {

// mpirun (Open MPI, MPICH's hydra) and srun --mpi=pmix say so in the environment; a Slurm job's
// own variables do not, since a plain run inside an allocation is still one process.
bool LaunchedInParallel() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

}  // namespace

Ranks& Ranks::Get() {
  static Ranks ranks;
  return ranks;
}

Ranks::Ranks() {
  if (!LaunchedInParallel()) return;
  MPI_Init(nullptr, nullptr);
  mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Ranks::~Ranks() {
  if (mpi_) MPI_Finalize();
}

std::vector<Bytes> Ranks::GatherToRoot(const Bytes& mine) const {
  if (!mpi_ || size_ == 1) return {mine};
  const int length = static_cast<int>(mine.size());
  std::vector<int> lengths(size_), offsets(size_);
  MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  long total = 0;
  for (int r = 0; r < size_; ++r) {
    offsets[r] = static_cast<int>(total);
    total += lengths[r];
  }
  Bytes all(root() ? total : 0);
  MPI_Gatherv(mine.data(), length, MPI_BYTE, all.data(), lengths.data(), offsets.data(), MPI_BYTE,
              0, MPI_COMM_WORLD);
  if (!root()) return {};
  std::vector<Bytes> out(size_);
  for (int r = 0; r < size_; ++r) {
    out[r].assign(all.begin() + offsets[r], all.begin() + offsets[r] + lengths[r]);
  }
  return out;
}

Bytes Ranks::BroadcastFromRoot(const Bytes& bytes) const {
  if (!mpi_ || size_ == 1) return bytes;
  long length = static_cast<long>(bytes.size());
  MPI_Bcast(&length, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  Bytes out = root() ? bytes : Bytes(length);
  MPI_Bcast(out.data(), static_cast<int>(length), MPI_BYTE, 0, MPI_COMM_WORLD);
  return out;
}

void Ranks::Barrier() const {
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
}

void Ranks::Abort(int code) const {
  if (mpi_ && size_ > 1) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace clutterpick::app
