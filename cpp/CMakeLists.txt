# The native core: one static library that both the Python extension and the
# C++ unit tests link, so that they test the same object code.
add_library(granular_core STATIC
  core/context.cpp
  core/error.cpp
  core/info.cpp
  core/sundials.cpp
  core/selftest.cpp
  rheology/friction_laws.cpp
  rheology/inertial_rheology.cpp
  rheology/well_posedness.cpp
  rheology/phi_closure.cpp
  rheology/temperature_model.cpp
  rheology/yield_stress.cpp
  rheology/monotone_cubic.cpp
  rheology/wall_laws.cpp
  dem_stochastic/force_distribution.cpp
  fv/grid1d.cpp
  fv/banded_newton.cpp
  fv/banded_ida.cpp
  fv/pseudo_transient.cpp
  fv/yield_stress_chute.cpp
  fv/vertical_chute.cpp
  fv/inclined_chute.cpp
  fv/temperature_chute.cpp
  fv/shear_cell.cpp
  fv/temperature_shear_cell.cpp
  fv/mapped_grid2d.cpp
  fv/flow2d.cpp
  fv/flow2d_residual.cpp
  fv/flow2d_jacobian.cpp
  fv/flow2d_fields.cpp
  fv/flow2d_linear_solver.cpp
  fv/flow2d_state.cpp
  fv/flow2d_steady.cpp
  fv/flow2d_transient.cpp
  rheology/generalized_newtonian.cpp
  dem_stochastic/wall_model.cpp
)
target_include_directories(granular_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(granular_core PUBLIC
  OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX
  GRANULAR_VERSION="${PROJECT_VERSION}")
target_link_libraries(granular_core PUBLIC
  MPI::MPI_C PkgConfig::PETSC Eigen3::Eigen
  SUNDIALS::kinsol_shared SUNDIALS::ida_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixband_shared SUNDIALS::sunlinsolband_shared)
# The library is linked statically into the extension and the test binary and
# exports nothing: hidden visibility and no semantic interposition let the
# compiler inline the pointwise laws into their callers even under -fPIC
# (a factor of about three on the closure's equation of state).
set_target_properties(granular_core PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
granular_warnings(granular_core)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(granular_core PRIVATE -fno-semantic-interposition)
endif()
