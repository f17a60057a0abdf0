#!/bin/bash
# A clutterpick study or dataset on a Slurm cluster: N tasks, one MPI rank each, two threads
# per rank. Submit from a clone that has been built (make), with the output on a filesystem
# every node sees:
#
#   sbatch --ntasks=64 scripts/slurm_study.sh evaluate --scenes piles/ --out study/
#   sbatch --ntasks=64 scripts/slurm_study.sh dataset --kind sim --samples 100000 --out data/sim_100k.h5
#
# A run killed by the time limit is resumed by submitting the same line again: finished
# episodes (study/episodes.partial/) and dataset rows are kept.
#SBATCH --job-name=clutterpick
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=clutterpick-%j.log
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
program=${CLUTTERPICK:-$here/build/clutterpick}
threads=${SLURM_CPUS_PER_TASK:-2}
# One LibTorch and OpenBLAS thread per worker thread: the ranks share each node's cores.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
# Open MPI started by srun (or mpirun inside the allocation) finds its ranks from Slurm.
exec srun --mpi=pmix "$program" "$@" --threads "$threads"
