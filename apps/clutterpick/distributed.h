#pragma once

#include <cstdint>
#include <vector>

// The processes of one `mpirun -np N clutterpick ...` run. Started without mpirun (or with one
// process) the program is a single rank and MPI is never initialised.
namespace clutterpick::app {

using Bytes = std::vector<uint8_t>;

class Ranks {
 public:
  // Initialises MPI when the environment says mpirun (or srun) started this process.
  static Ranks& Get();
  ~Ranks();
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }

  // Every rank's bytes, in rank order, at rank 0 (elsewhere empty).
  std::vector<Bytes> GatherToRoot(const Bytes& mine) const;
  // Rank 0's bytes on every rank.
  Bytes BroadcastFromRoot(const Bytes& bytes) const;
  void Barrier() const;
  // Ends every rank with `code` (a failure on one rank must not leave the others waiting).
  [[noreturn]] void Abort(int code) const;

 private:
  Ranks();
  int rank_ = 0;
  int size_ = 1;
  bool mpi_ = false;
};

}  // namespace clutterpick::app
