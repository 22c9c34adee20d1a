// The process-wide PETSc context. PETSc is initialised once, on top of an MPI
// that the caller (mpi4py, on the Python side) has already initialised, with
// PETSC_COMM_WORLD set to the communicator handed over.
#pragma once

#include <mpi.h>

#include <string>
#include <vector>

namespace granular::core
{

/// Initialises PETSc on `comm` with the given command-line arguments (argv[0]
/// first). Does nothing if PETSc is already initialised. MPI must already be
/// initialised. Signal handlers are not installed (Python owns signals).
void initialize(MPI_Comm comm, const std::vector<std::string>& args);

/// Finalises PETSc if this module initialised it. Safe to call twice.
void finalize();

/// True between initialize() and finalize().
bool is_initialized();

/// Sets a value in the global PETSc options database. `name` starts with '-'
/// and already carries any options prefix; an empty value sets a flag.
void set_option(const std::string& name, const std::string& value);

/// Removes an option from the global database (no error if absent).
void clear_option(const std::string& name);

/// True and the value if the option is set (value empty for a bare flag).
bool get_option(const std::string& name, std::string& value);

/// The option as an integer or a real; false if unset. A value that does not
/// parse raises PETScError with PETSc's message.
bool get_int_option(const std::string& name, long& value);
bool get_real_option(const std::string& name, double& value);

/// Keeps PETSc's inner communicator of `comm` alive until finalize(). PETSc
/// duplicates a communicator (collectively) for its first object on it and
/// frees the duplicate with the last one: were that left to the objects,
/// a solver that Python frees on one rank before another would make the
/// next object creation collective on some ranks only, and the run hang.
/// Collective on `comm` the first time it is seen; then a lookup.
void hold_communicator(MPI_Comm comm);

/// Rank and size of PETSC_COMM_WORLD.
int world_rank();
int world_size();

} // namespace granular::core
