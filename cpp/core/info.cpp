#include "core/info.h"

#include <Eigen/Core>
#include <mpi.h>
#include <petscsys.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_version.h>

#include <sstream>

namespace granular::core
{

BuildInfo build_info()
{
  BuildInfo b;
  b.version = GRANULAR_VERSION;

  {
    PetscInt major = 0, minor = 0, sub = 0, release = 0;
    PetscGetVersionNumber(&major, &minor, &sub, &release);
    std::ostringstream s;
    s << major << "." << minor << "." << sub;
    b.petsc = s.str();
  }

  {
    char v[64] = {0};
    SUNDIALSGetVersion(v, sizeof(v));
    b.sundials = v;
  }

  {
    std::ostringstream s;
    s << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "." << EIGEN_MINOR_VERSION;
    b.eigen = s.str();
  }

  {
    char v[MPI_MAX_LIBRARY_VERSION_STRING] = {0};
    int len = 0;
    MPI_Get_library_version(v, &len);
    std::string full(v, static_cast<std::size_t>(len));
    b.mpi = full.substr(0, full.find_first_of("\n,"));
  }

#if defined(PETSC_USE_COMPLEX)
  std::string kind = "complex";
#else
  std::string kind = "real";
#endif
#if defined(PETSC_USE_REAL_SINGLE)
  b.petsc_scalar = kind + " single";
#elif defined(PETSC_USE_REAL___FLOAT128)
  b.petsc_scalar = kind + " quad";
#else
  b.petsc_scalar = kind + " double";
#endif
  b.petsc_index_bits = static_cast<int>(8 * sizeof(PetscInt));
  b.sundials_index_bits = static_cast<int>(8 * sizeof(sunindextype));
#if defined(PETSC_USE_DEBUG)
  b.petsc_debug = true;
#endif

  // External packages PETSc was configured with (those relevant to solvers
  // and I/O; petscconf.h defines PETSC_HAVE_<NAME> for each).
#define GRANULAR_PKG(NAME) b.petsc_packages.emplace_back(NAME);
#if defined(PETSC_HAVE_MUMPS)
  GRANULAR_PKG("MUMPS")
#endif
#if defined(PETSC_HAVE_HYPRE)
  GRANULAR_PKG("HYPRE")
#endif
#if defined(PETSC_HAVE_HDF5)
  GRANULAR_PKG("HDF5")
#endif
#if defined(PETSC_HAVE_SUPERLU)
  GRANULAR_PKG("SuperLU")
#endif
#if defined(PETSC_HAVE_SUPERLU_DIST)
  GRANULAR_PKG("SuperLU_dist")
#endif
#if defined(PETSC_HAVE_SCALAPACK)
  GRANULAR_PKG("ScaLAPACK")
#endif
#if defined(PETSC_HAVE_ML)
  GRANULAR_PKG("ML")
#endif
#if defined(PETSC_HAVE_SUITESPARSE)
  GRANULAR_PKG("SuiteSparse")
#endif
#if defined(PETSC_HAVE_PTSCOTCH)
  GRANULAR_PKG("PTScotch")
#endif
#if defined(PETSC_HAVE_ZOLTAN)
  GRANULAR_PKG("Zoltan")
#endif
#if defined(PETSC_HAVE_PARMETIS)
  GRANULAR_PKG("ParMETIS")
#endif
#if defined(PETSC_HAVE_METIS)
  GRANULAR_PKG("METIS")
#endif
#if defined(PETSC_HAVE_FFTW)
  GRANULAR_PKG("FFTW")
#endif
#if defined(PETSC_HAVE_SUNDIALS2) || defined(PETSC_HAVE_SUNDIALS)
  GRANULAR_PKG("SUNDIALS")
#endif
#if defined(PETSC_HAVE_YAML)
  GRANULAR_PKG("YAML")
#endif
#undef GRANULAR_PKG
  return b;
}

} // namespace granular::core
