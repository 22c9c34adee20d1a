// Exceptions of the native core. Each maps to one Python exception at the
// module boundary (python/granular/wrappers/module.cpp):
//   InvalidArgument -> ValueError, PETScError -> granular.PETScError,
//   SUNDIALSError -> granular.SUNDIALSError, SolverError -> granular.SolverError.
#pragma once

#include <petscsys.h>

#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace granular::core
{

/// Base of all errors raised by the library itself.
class Error : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// A parameter or input value outside its valid range. The message names the
/// parameter, the value given and the valid range.
class InvalidArgument : public std::invalid_argument
{
public:
  using std::invalid_argument::invalid_argument;
};

/// A PETSc call returned an error code; carries PETSc's own message.
class PETScError : public Error
{
public:
  PETScError(PetscErrorCode code, const std::string& message) : Error(message), code_(code) {}
  PetscErrorCode code() const noexcept { return code_; }

private:
  PetscErrorCode code_;
};

/// A SUNDIALS call returned a negative flag; carries SUNDIALS' own message.
class SUNDIALSError : public Error
{
public:
  SUNDIALSError(int flag, const std::string& message) : Error(message), flag_(flag) {}
  int flag() const noexcept { return flag_; }

private:
  int flag_;
};

/// A solver that ran but did not converge (iterations, residual, where).
/// It may carry the last iterate, as named arrays (e.g. "theta" on the
/// cell centres), so that a caller can look at where it stopped.
class SolverError : public Error
{
public:
  using Iterate = std::vector<std::pair<std::string, std::vector<double>>>;
  using Error::Error;
  SolverError(const std::string& message, Iterate last_iterate)
      : Error(message), last_iterate_(std::move(last_iterate))
  {}
  const Iterate& last_iterate() const { return last_iterate_; }

private:
  Iterate last_iterate_;
};

/// No state within a constitutive closure's range: the solid fraction
/// would have to leave [phi_min, phi_max] (the wall layer loosen past
/// phi_min, for instance). A SolverError that callers can tell apart.
class ClosureLimitError : public SolverError
{
public:
  using SolverError::SolverError;
};

/// An operating point below the least the boundaries admit: imposing it
/// would need a slip velocity against the flow. Bad input (a ValueError in
/// Python), of its own type so that callers can tell it apart.
class NegativeSlipError : public InvalidArgument
{
public:
  using InvalidArgument::InvalidArgument;
};

/// PETSc's text for an error code and the message of the error that raised
/// it ("PETSc error 63 (Argument out of range): ...").
std::string petsc_error_text(PetscErrorCode code);

/// Builds the text of a PETScError from the error code, PETSc's message for
/// it and the call that failed.
std::string petsc_error_message(PetscErrorCode code, const char* call, const char* file, int line);

/// Throws InvalidArgument("<name> = <value> is outside its valid range
/// <range>").
[[noreturn]] void throw_out_of_range(const char* name, double value, const std::string& range);

/// Throws unless ok. Inline and allocation-free when ok: laws call it for
/// every point they evaluate.
inline void require(bool ok, const char* name, double value, const char* range)
{
  if (__builtin_expect(!ok, 0))
    throw_out_of_range(name, value, range);
}

/// As above, with the range text built by `range()` only on failure (for
/// ranges that quote parameter values).
template <class RangeText, class = std::enable_if_t<std::is_invocable_v<RangeText>>>
inline void require(bool ok, const char* name, double value, RangeText&& range)
{
  if (__builtin_expect(!ok, 0))
    throw_out_of_range(name, value, range());
}

/// Formats a number for messages (shortest round-trip form).
std::string fmt(double value);

} // namespace granular::core

/// Wraps a PETSc call: a non-zero return code becomes a PETScError.
#define GRANULAR_PETSC_CHECK(call)                                                                           \
  do                                                                                                         \
  {                                                                                                          \
    PetscErrorCode granular_ierr_ = (call);                                                                  \
    if (granular_ierr_ != 0)                                                                                 \
      throw ::granular::core::PETScError(                                                                    \
          granular_ierr_, ::granular::core::petsc_error_message(granular_ierr_, #call, __FILE__, __LINE__)); \
  } while (0)
