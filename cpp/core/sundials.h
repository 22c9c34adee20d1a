// SUNDIALS support shared by the solvers: the SUNContext that SUNDIALS >= 6
// needs, and the translation of SUNDIALS failures into SUNDIALSError
// carrying SUNDIALS' own message.
#pragma once

#include <mpi.h>
#include <sundials/sundials_context.h>

#include <string>

namespace granular::core
{

/// Owns a SUNContext bound to a communicator (MPI_COMM_SELF for the
/// serial 1D solvers).
class SundialsContext
{
public:
  explicit SundialsContext(MPI_Comm comm = MPI_COMM_SELF);
  ~SundialsContext();
  SundialsContext(const SundialsContext&) = delete;
  SundialsContext& operator=(const SundialsContext&) = delete;
  operator SUNContext() const { return ctx_; }

private:
  MPI_Comm comm_;
  SUNContext ctx_ = nullptr;
};

/// Error handler to install on each solver memory (KINSetErrHandlerFn,
/// IDASetErrHandlerFn): records SUNDIALS' message instead of printing it.
void record_sundials_message(int error_code, const char* module, const char* function, char* msg,
                             void* user_data);

/// Throws SUNDIALSError if flag < 0: the message names the call, the flag
/// (flag_name, e.g. from KINGetReturnFlagName) and SUNDIALS' last recorded
/// message. Returns flag otherwise (warnings are positive).
int check_sundials(int flag, const char* call, const std::string& flag_name);

/// SUNDIALS' last recorded message (consumed: a second call returns "").
std::string last_sundials_message();

} // namespace granular::core
