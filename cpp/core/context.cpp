#include "core/context.h"

#include "core/error.h"

#include <petscsys.h>

#include <cstring>

namespace granular::core
{
namespace
{
// PETSc keeps pointers into argv for the life of the process: own the storage.
std::vector<std::string> g_arg_storage;
std::vector<char*> g_argv;
int g_argc = 0;
char** g_argv_ptr = nullptr;
bool g_we_initialized = false;
// Communicators whose PETSc duplicate is held (outer, inner), first seen first.
std::vector<std::pair<MPI_Comm, MPI_Comm>> g_held;

void ensure_initialized(const char* what)
{
  if (!is_initialized())
    throw Error(std::string(what) + ": PETSc is not initialised (import granular first)");
}
} // namespace

void initialize(MPI_Comm comm, const std::vector<std::string>& args)
{
  PetscBool petsc_up = PETSC_FALSE;
  GRANULAR_PETSC_CHECK(PetscInitialized(&petsc_up));
  if (petsc_up)
    return;
  int mpi_up = 0;
  MPI_Initialized(&mpi_up);
  if (!mpi_up)
    throw Error("granular: MPI must be initialised before PETSc "
                "(import mpi4py.MPI first)");

  g_arg_storage = args;
  if (g_arg_storage.empty())
    g_arg_storage.emplace_back("granular");
  g_arg_storage.emplace_back("-no_signal_handler");
  g_argv.clear();
  for (auto& a : g_arg_storage)
    g_argv.push_back(a.data());
  g_argv.push_back(nullptr);
  g_argc = static_cast<int>(g_arg_storage.size());
  g_argv_ptr = g_argv.data();

  PETSC_COMM_WORLD = comm;
  PetscErrorCode ierr = PetscInitialize(&g_argc, &g_argv_ptr, nullptr, nullptr);
  if (ierr != 0)
    throw PETScError(ierr,
                     "PetscInitialize failed with error code " + std::to_string(static_cast<int>(ierr)));
  // Errors are reported through exceptions, not printed to stderr by PETSc.
  GRANULAR_PETSC_CHECK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  g_we_initialized = true;
}

void hold_communicator(MPI_Comm comm)
{
  ensure_initialized("hold_communicator");
  for (const auto& held : g_held)
    if (held.first == comm)
      return;
  MPI_Comm inner = MPI_COMM_NULL;
  GRANULAR_PETSC_CHECK(PetscCommDuplicate(comm, &inner, nullptr));
  g_held.emplace_back(comm, inner);
}

void finalize()
{
  if (!g_we_initialized)
    return;
  PetscBool finalized = PETSC_FALSE;
  PetscFinalized(&finalized);
  if (!finalized)
  {
    // finalize() is collective, and the held list is the same on every rank.
    for (auto& held : g_held)
      PetscCommDestroy(&held.second);
    g_held.clear();
    PetscFinalize();
  }
  g_we_initialized = false;
}

bool is_initialized()
{
  PetscBool up = PETSC_FALSE, down = PETSC_FALSE;
  PetscInitialized(&up);
  PetscFinalized(&down);
  return up && !down;
}

void set_option(const std::string& name, const std::string& value)
{
  ensure_initialized("set_option");
  if (name.empty() || name[0] != '-')
    throw InvalidArgument("option name '" + name + "' must start with '-' (e.g. -ksp_type)");
  GRANULAR_PETSC_CHECK(PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()));
}

void clear_option(const std::string& name)
{
  ensure_initialized("clear_option");
  GRANULAR_PETSC_CHECK(PetscOptionsClearValue(nullptr, name.c_str()));
}

bool get_option(const std::string& name, std::string& value)
{
  ensure_initialized("get_option");
  char buffer[PETSC_MAX_PATH_LEN] = {0};
  PetscBool set = PETSC_FALSE;
  GRANULAR_PETSC_CHECK(PetscOptionsGetString(nullptr, nullptr, name.c_str(), buffer, sizeof(buffer), &set));
  value = set ? std::string(buffer) : std::string();
  return set;
}

bool get_int_option(const std::string& name, long& value)
{
  ensure_initialized("get_int_option");
  PetscInt v = 0;
  PetscBool set = PETSC_FALSE;
  GRANULAR_PETSC_CHECK(PetscOptionsGetInt(nullptr, nullptr, name.c_str(), &v, &set));
  value = static_cast<long>(v);
  return set;
}

bool get_real_option(const std::string& name, double& value)
{
  ensure_initialized("get_real_option");
  PetscReal v = 0;
  PetscBool set = PETSC_FALSE;
  GRANULAR_PETSC_CHECK(PetscOptionsGetReal(nullptr, nullptr, name.c_str(), &v, &set));
  value = static_cast<double>(v);
  return set;
}

int world_rank()
{
  int r = 0;
  MPI_Comm_rank(is_initialized() ? PETSC_COMM_WORLD : MPI_COMM_WORLD, &r);
  return r;
}

int world_size()
{
  int s = 1;
  MPI_Comm_size(is_initialized() ? PETSC_COMM_WORLD : MPI_COMM_WORLD, &s);
  return s;
}

} // namespace granular::core
