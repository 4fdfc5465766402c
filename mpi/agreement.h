// Failures in a distributed extraction: every rank runs the same phases, and after each
// one all ranks agree on whether any rank failed in it. If one did, every rank throws
// the same eg::Error, carrying the lowest failing rank's code and message, so every rank
// exits non-zero and rank 0 alone prints one line. No rank is left waiting for a failed
// one: a phase either has no communication inside, or completes its communication
// before it throws. What cannot be agreed on (a failure in the middle of a transfer)
// ends the job with MPI_Abort.
#pragma once

#include <mpi.h>

#include <functional>
#include <string>

namespace eg::mpi {

// Runs `phase` on this rank, then agrees (collective over comm). Throws the agreed
// eg::Error on every rank when any rank's phase threw; a failure on a rank other than 0
// has "rank R: " in front of its message.
void agree(MPI_Comm comm, const std::function<void()>& phase);

// Ends every rank of the job now, after printing "edgegroups-mpi: rank R: what" on this
// rank: for failures that leave other ranks inside a transfer.
[[noreturn]] void abort_job(MPI_Comm comm, const std::string& what);

}  // namespace eg::mpi
