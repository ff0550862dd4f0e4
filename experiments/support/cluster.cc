#include "experiments/support/cluster.h"

#include <chrono>
#include <climits>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "core/check.h"

#if HOSMID_WITH_MPI
#include <mpi.h>
#endif

namespace hosmid::experiments {
namespace {

// Polling period of the waits: short next to a trial (≥ 0.1 s), long enough to cost no CPU.
constexpr auto kPollPeriod = std::chrono::milliseconds(2);

// Whether a launcher (mpirun/mpiexec of Open MPI or MPICH, srun with PMI/PMIx) started us.
bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

}  // namespace

Cluster& Cluster::Get() {
  static Cluster cluster;
  return cluster;
}

#if HOSMID_WITH_MPI

void Cluster::Start() {
  Cluster& c = Get();
  HOSMID_CHECK(!c.stopped_);
  if (c.uses_mpi_ || !LaunchedByMpi()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  HOSMID_CHECK(provided >= MPI_THREAD_FUNNELED);
  c.uses_mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
  MPI_Comm local;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, c.rank_, MPI_INFO_NULL, &local);
  MPI_Comm_size(local, &c.local_size_);
  MPI_Comm_free(&local);
}

void Cluster::Stop() {
  Cluster& c = Get();
  if (!c.uses_mpi_ || c.stopped_) return;
  c.Barrier();
  MPI_Finalize();
  c.stopped_ = true;
}

void Cluster::Abort(int code) {
  std::cout.flush();
  std::cerr.flush();
  const Cluster& c = Get();
  if (c.uses_mpi_ && !c.stopped_ && c.size_ > 1) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

void Cluster::Send(int to, int tag, const std::string& bytes) {
  HOSMID_CHECK(uses_mpi_ && to >= 0 && to < size_ && to != rank_ && tag >= 0);
  HOSMID_CHECK(bytes.size() <= static_cast<std::size_t>(INT_MAX));
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

namespace {
// Receives the message `status` announced.
std::string ReceiveProbed(const MPI_Status& status) {
  int count = 0;
  MPI_Get_count(&status, MPI_CHAR, &count);
  std::string bytes(static_cast<std::size_t>(count), '\0');
  MPI_Recv(bytes.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return bytes;
}
}  // namespace

bool Cluster::TryReceive(int* from, int* tag, std::string* bytes) {
  if (!uses_mpi_ || size_ == 1) return false;
  int arrived = 0;
  MPI_Status status;
  MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
  if (!arrived) return false;
  *from = status.MPI_SOURCE;
  *tag = status.MPI_TAG;
  *bytes = ReceiveProbed(status);
  return true;
}

void Cluster::Receive(int from, int tag, std::string* bytes) {
  HOSMID_CHECK(uses_mpi_ && from >= 0 && from < size_ && from != rank_);
  MPI_Status status;
  int arrived = 0;
  while (true) {
    MPI_Iprobe(from, tag, MPI_COMM_WORLD, &arrived, &status);
    if (arrived) break;
    std::this_thread::sleep_for(kPollPeriod);
  }
  *bytes = ReceiveProbed(status);
}

namespace {
constexpr int kBroadcastTag = 1'000'001;
constexpr int kBarrierTag = 1'000'002;
}  // namespace

void Cluster::Broadcast(std::string* bytes) {
  if (size_ == 1) return;
  if (is_root()) {
    for (int r = 1; r < size_; ++r) Send(r, kBroadcastTag, *bytes);
  } else {
    Receive(0, kBroadcastTag, bytes);
  }
}

void Cluster::Barrier() {
  if (size_ == 1) return;
  // Every rank reports to rank 0, which then releases them: sleeping waits, unlike a
  // spinning MPI_Barrier.
  std::string empty;
  if (is_root()) {
    for (int r = 1; r < size_; ++r) Receive(r, kBarrierTag, &empty);
    for (int r = 1; r < size_; ++r) Send(r, kBarrierTag, empty);
  } else {
    Send(0, kBarrierTag, empty);
    Receive(0, kBarrierTag, &empty);
  }
}

#else  // !HOSMID_WITH_MPI: one rank.

void Cluster::Start() {
  Cluster& c = Get();
  HOSMID_CHECK(!c.stopped_);
  static bool warned = false;
  if (LaunchedByMpi() && !warned) {
    warned = true;
    std::cerr << "warning: started by an MPI launcher, but this build has no MPI "
                 "(HOSMID_WITH_MPI=OFF): every process runs the whole experiment\n";
  }
}

void Cluster::Stop() { Get().stopped_ = true; }

void Cluster::Abort(int code) {
  std::cout.flush();
  std::cerr.flush();
  std::exit(code);
}

void Cluster::Send(int, int, const std::string&) { HOSMID_CHECK(false && "a single rank sends to no one"); }

bool Cluster::TryReceive(int*, int*, std::string*) { return false; }

void Cluster::Receive(int, int, std::string*) { HOSMID_CHECK(false && "a single rank receives from no one"); }

void Cluster::Broadcast(std::string*) {}

void Cluster::Barrier() {}

#endif

}  // namespace hosmid::experiments
