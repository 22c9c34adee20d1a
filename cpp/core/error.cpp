#include "core/error.h"

#include <sstream>

namespace granular::core
{

std::string petsc_error_text(PetscErrorCode code)
{
  const char* text = nullptr;
  char* specific = nullptr;
  PetscErrorMessage(code, &text, &specific);
  std::ostringstream s;
  s << "PETSc error " << static_cast<int>(code) << " (" << (text ? text : "unknown error") << ")";
  if (specific && *specific)
    s << ": " << specific;
  return s.str();
}

std::string petsc_error_message(PetscErrorCode code, const char* call, const char* file, int line)
{
  return petsc_error_text(code) + " in " + call + " at " + file + ":" + std::to_string(line);
}

std::string fmt(double value)
{
  std::ostringstream s;
  s.precision(12);
  s << value;
  return s.str();
}

void throw_out_of_range(const char* name, double value, const std::string& range)
{
  throw InvalidArgument(std::string(name) + " = " + fmt(value) + " is outside its valid range " + range);
}

} // namespace granular::core
