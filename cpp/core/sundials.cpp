#include "core/sundials.h"

#include "core/error.h"

#include <string>

namespace granular::core
{
namespace
{
thread_local std::string g_last_message;
}

SundialsContext::SundialsContext(MPI_Comm comm) : comm_(comm)
{
  // SUNContext_Create keeps the pointer to the communicator: it must outlive
  // the context, hence the member.
  const int flag = SUNContext_Create(static_cast<void*>(&comm_), &ctx_);
  if (flag != 0 || !ctx_)
    throw SUNDIALSError(flag, "SUNContext_Create failed with flag " + std::to_string(flag));
}

SundialsContext::~SundialsContext()
{
  if (ctx_)
    SUNContext_Free(&ctx_);
}

void record_sundials_message(int error_code, const char* module, const char* function, char* msg, void*)
{
  g_last_message = std::string(module ? module : "SUNDIALS") + "::" + (function ? function : "?") +
                   " (code " + std::to_string(error_code) + "): " + (msg ? msg : "");
}

int check_sundials(int flag, const char* call, const std::string& flag_name)
{
  if (flag >= 0)
    return flag;
  std::string text =
      std::string("SUNDIALS error ") + flag_name + " (" + std::to_string(flag) + ") in " + call;
  if (!g_last_message.empty())
    text += ": " + g_last_message;
  g_last_message.clear();
  throw SUNDIALSError(flag, text);
}

std::string last_sundials_message()
{
  std::string m;
  m.swap(g_last_message);
  return m;
}

} // namespace granular::core
