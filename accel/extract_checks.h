// What `edgegroups extract` refuses before any work, shared with edgegroups-mpi
// (mpi/distributed_extract.h) so that both refuse a job alike.
#pragma once

#include "edgegroups/edgegroups.h"

namespace eg {

// Throws Error(InvalidArgument) "cannot write OUT: FORMAT cannot carry normals (write
// .ply, ...)" when the job asks for normals, face groups or per-vertex values that the
// format of job.output (with job.write) cannot carry, naming the formats that can.
void check_output_carries(const FileExtraction& job);

}  // namespace eg
