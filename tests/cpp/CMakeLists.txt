# One test binary (Catch2 2.x from Debian), run by ctest serially and under
# mpirun -n 2.
find_package(Catch2 2 CONFIG QUIET)
if(NOT Catch2_FOUND)
  granular_missing("Catch2 2.x (CMake config)" "catch2")
endif()

add_executable(granular_tests
  main.cpp
  test_core.cpp
  test_friction_laws.cpp
  test_well_posedness.cpp
  test_inertial_rheology.cpp
  test_phi_closure.cpp
  test_temperature_models.cpp
  test_dem.cpp
  test_wall_laws.cpp
  test_banded_newton.cpp
  test_temperature_chute.cpp
  test_time_integration.cpp
  test_ergun.cpp
  test_mapped_grid2d.cpp
  test_dual.cpp
)
target_link_libraries(granular_tests PRIVATE granular_core Catch2::Catch2)
granular_warnings(granular_tests)

add_test(NAME cpp_unit_serial COMMAND granular_tests)
add_test(NAME cpp_unit_mpi2
  COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe
          ${MPIEXEC_PREFLAGS} $<TARGET_FILE:granular_tests> ${MPIEXEC_POSTFLAGS})
set_tests_properties(cpp_unit_mpi2 PROPERTIES
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
