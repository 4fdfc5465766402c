#include "mpi/agreement.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "edgegroups/edgegroups.h"

namespace eg::mpi {

void agree(MPI_Comm comm, const std::function<void()>& phase) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int mine = size;  // no failure
  int code = int(ErrorCode::Internal);
  std::string message;
  try {
    phase();
  } catch (const Error& e) {
    mine = rank, code = int(e.code()), message = e.what();
  } catch (const std::bad_alloc&) {
    mine = rank, message = "out of memory";
  } catch (const std::exception& e) {
    mine = rank, message = std::string("internal error: ") + e.what();
  }
  int first = size;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == size) return;
  MPI_Bcast(&code, 1, MPI_INT, first, comm);
  std::uint64_t length = message.size();
  MPI_Bcast(&length, 1, MPI_UINT64_T, first, comm);
  message.resize(length);
  MPI_Bcast(message.data(), int(length), MPI_CHAR, first, comm);
  if (first != 0) message = "rank " + std::to_string(first) + ": " + message;
  throw Error(ErrorCode(code), message);
}

void abort_job(MPI_Comm comm, const std::string& what) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::fprintf(stderr, "edgegroups-mpi: rank %d: %s\n", rank, what.c_str());
  std::fflush(stderr);
  MPI_Abort(comm, 1);
  std::abort();  // not reached
}

}  // namespace eg::mpi
