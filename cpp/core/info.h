// Versions and configuration of the native stack the module was built with.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace granular::core
{

struct BuildInfo
{
  std::string version;      ///< granular
  std::string petsc;        ///< PETSc release, from the library at run time
  std::string sundials;     ///< SUNDIALS release, from the library at run time
  std::string eigen;        ///< Eigen headers compiled against
  std::string mpi;          ///< MPI library version string (first line)
  std::string petsc_scalar; ///< "real double", "complex double", ...
  int petsc_index_bits = 0; ///< 32 or 64
  int sundials_index_bits = 0;
  bool petsc_debug = false;
  std::vector<std::string> petsc_packages; ///< external packages configured
};

BuildInfo build_info();

} // namespace granular::core
