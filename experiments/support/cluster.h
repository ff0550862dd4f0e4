#ifndef HOSMID_EXPERIMENTS_SUPPORT_CLUSTER_H_
#define HOSMID_EXPERIMENTS_SUPPORT_CLUSTER_H_

// The processes an experiment runs on: the ranks of `mpirun -np N` (MPI_COMM_WORLD), or
// this process alone. The one place that includes mpi.h (cluster.cc, when built with
// HOSMID_WITH_MPI); experiments see ranks, a size and byte messages, nothing of MPI.
//
// MPI is initialized only when a launcher started the process (mpirun/mpiexec or srun
// set OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK or PMI_SIZE): a binary run by hand is
// a cluster of one rank, with or without MPI in the build. Threads: MPI_THREAD_FUNNELED —
// only the thread that called Cluster::Start may use Send, TryReceive, Receive,
// Broadcast and Barrier. Waiting (Receive, Broadcast on a non-root rank, Barrier) sleeps
// between polls instead of spinning, so idle ranks leave the cores to busy ones.

#include <string>

namespace hosmid::experiments {

class Cluster {
 public:
  /// The process's cluster; Start must have been called (RunMain does), otherwise it is
  /// a single rank.
  static Cluster& Get();

  /// Joins the MPI job if a launcher started the process (see above). Idempotent.
  static void Start();
  /// Leaves the MPI job (MPI_Finalize after a barrier). Idempotent; Start again is an error.
  static void Stop();
  /// Ends every rank of the job with `code` (MPI_Abort), or this process (std::exit).
  [[noreturn]] static void Abort(int code);

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Ranks on this machine (MPI_COMM_TYPE_SHARED), ≥ 1.
  int local_size() const { return local_size_; }
  bool is_root() const { return rank_ == 0; }
  /// True when MPI was initialized (even for a job of one rank).
  bool uses_mpi() const { return uses_mpi_; }

  /// Sends `bytes` to another rank `to` with a message tag ≥ 0 (blocking until the buffer
  /// may be reused).
  void Send(int to, int tag, const std::string& bytes);
  /// A message from any rank with any tag, if one has arrived: returns true and fills the
  /// sender, tag and bytes; false (immediately) otherwise.
  bool TryReceive(int* from, int* tag, std::string* bytes);
  /// Waits for the message from `from` with `tag`.
  void Receive(int from, int tag, std::string* bytes);
  /// Rank 0's `bytes` on every rank.
  void Broadcast(std::string* bytes);
  void Barrier();

 private:
  Cluster() = default;
  int rank_ = 0;
  int size_ = 1;
  int local_size_ = 1;
  bool uses_mpi_ = false;
  bool stopped_ = false;
};

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_CLUSTER_H_
