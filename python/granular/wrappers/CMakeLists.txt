# The private compiled module granular._cpp (one submodule per C++ namespace).
find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
if(NOT pybind11_DIR)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m pybind11 --cmakedir
    OUTPUT_VARIABLE _pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _pybind11_rc ERROR_QUIET)
  if(_pybind11_rc EQUAL 0)
    set(pybind11_DIR "${_pybind11_dir}")
  endif()
endif()
find_package(pybind11 2.12 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "granular: pybind11 not found; `pip install pybind11` "
                      "(pip install . fetches it into the build environment)")
endif()

pybind11_add_module(_cpp MODULE
  module.cpp
  core.cpp
  rheology.cpp
  wall_laws.cpp
  dem.cpp
  fv.cpp
  fv_problems.cpp
  fv_yield_stress.cpp
  fv_temperature_shear_cell.cpp
  fv_flow2d.cpp
)
target_link_libraries(_cpp PRIVATE granular_core)
granular_warnings(_cpp)
install(TARGETS _cpp LIBRARY DESTINATION granular)
