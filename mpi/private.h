/* libcompsched-mpi's private header: what its files share.  Not installed. */
#ifndef COMPSCHED_MPI_PRIVATE_H
#define COMPSCHED_MPI_PRIVATE_H

#include <compsched/status.h>

/* CS_OK when the libcompsched.so this process runs with has the private
 * tier this library was compiled against (core.h, cs__private_abi()); else
 * CS_EDEPENDENCY with both revisions named.  Call it before any other
 * cs__ function: only cs__private_abi() and cs__fail() are the same in
 * every revision. */
enum cs_status cs__mpi_check_abi(int rank, struct cs_err *err);

#endif
