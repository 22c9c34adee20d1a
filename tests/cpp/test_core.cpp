#include <catch2/catch.hpp>

#include "core/context.h"
#include "core/error.h"
#include "core/info.h"
#include "core/petsc_handle.h"

#include <petscsys.h>
#include <petscvec.h>

#include <string>

using namespace granular::core;

TEST_CASE("require names the parameter, value and range", "[core]")
{
  REQUIRE_NOTHROW(require(true, "d", 1.0, "(0, inf) m"));
  try
  {
    require(false, "d", -2.5, "(0, inf) m");
    FAIL("no exception");
  }
  catch (const InvalidArgument& e)
  {
    const std::string msg = e.what();
    CHECK(msg.find("d = -2.5") != std::string::npos);
    CHECK(msg.find("(0, inf) m") != std::string::npos);
  }
}

TEST_CASE("PETSc error codes become PETScError with PETSc's message", "[core]")
{
  REQUIRE(is_initialized());
  set_option("-granular_test_int", "not_a_number");
  auto bad_call = [] {
    PetscInt v = 0;
    PetscBool set = PETSC_FALSE;
    GRANULAR_PETSC_CHECK(PetscOptionsGetInt(nullptr, nullptr, "-granular_test_int", &v, &set));
  };
  try
  {
    bad_call();
    FAIL("no exception");
  }
  catch (const PETScError& e)
  {
    const std::string msg = e.what();
    CHECK(e.code() != 0);
    CHECK(msg.find("PetscOptionsGetInt") != std::string::npos);
    CHECK(msg.find("not_a_number") != std::string::npos);
  }
  clear_option("-granular_test_int");
}

TEST_CASE("options database round trip", "[core]")
{
  std::string value;
  CHECK_FALSE(get_option("-granular_test_flag", value));
  set_option("-granular_test_ksp_type", "gmres");
  REQUIRE(get_option("-granular_test_ksp_type", value));
  CHECK(value == "gmres");
  clear_option("-granular_test_ksp_type");
  CHECK_FALSE(get_option("-granular_test_ksp_type", value));
  CHECK_THROWS_AS(set_option("no_dash", "1"), InvalidArgument);
}

TEST_CASE("PETSC_COMM_WORLD is the communicator handed over", "[core]")
{
  int size = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  CHECK(world_size() == size);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  CHECK(world_rank() == rank);
}

TEST_CASE("build information", "[core]")
{
  const BuildInfo b = build_info();
  CHECK(b.version == GRANULAR_VERSION);
  CHECK(b.petsc.rfind(std::to_string(PETSC_VERSION_MAJOR) + "." + std::to_string(PETSC_VERSION_MINOR), 0) ==
        0);
  CHECK_FALSE(b.sundials.empty());
  CHECK_FALSE(b.eigen.empty());
  CHECK_FALSE(b.mpi.empty());
  CHECK((b.petsc_index_bits == 32 || b.petsc_index_bits == 64));
  CHECK(b.petsc_scalar.find("double") != std::string::npos);
}

#include "core/selftest.h"
#include "core/sundials.h"

TEST_CASE("SUNDIALS failures become SUNDIALSError with SUNDIALS' message", "[core]")
{
  try
  {
    provoke_sundials_error();
    FAIL("no exception");
  }
  catch (const SUNDIALSError& e)
  {
    const std::string msg = e.what();
    CHECK(e.flag() < 0);
    CHECK(msg.find("KIN_ILL_INPUT") != std::string::npos);
    CHECK(msg.find("KINSol") != std::string::npos);
    INFO(msg);
    CHECK(msg.find("uscale = NULL illegal") != std::string::npos); // SUNDIALS' own text
  }
  CHECK(check_sundials(0, "none", "KIN_SUCCESS") == 0);
  CHECK(check_sundials(1, "none", "KIN_INITIAL_GUESS_OK") == 1);
}

TEST_CASE("PETSc handles own their object: destroyed with the handle, moved not copied", "[core]")
{
  using Handle = granular::core::PetscHandle<Vec, VecDestroy>;
  Vec raw = nullptr;
  {
    Handle v;
    GRANULAR_PETSC_CHECK(VecCreateSeq(PETSC_COMM_SELF, 4, v.out()));
    raw = v;
    // A second owner through PETSc's own count: the handle's destruction
    // must bring it back to one.
    GRANULAR_PETSC_CHECK(PetscObjectReference(reinterpret_cast<PetscObject>(raw)));
    PetscInt refs = 0;
    GRANULAR_PETSC_CHECK(PetscObjectGetReference(reinterpret_cast<PetscObject>(raw), &refs));
    CHECK(refs == 2);
    Handle moved(std::move(v));
    CHECK(v.get() == nullptr);
    CHECK(moved.get() == raw);
  }
  PetscInt refs = 0;
  GRANULAR_PETSC_CHECK(PetscObjectGetReference(reinterpret_cast<PetscObject>(raw), &refs));
  CHECK(refs == 1);
  GRANULAR_PETSC_CHECK(VecDestroy(&raw));
}
