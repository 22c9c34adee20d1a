#include "core/selftest.h"

#include "core/sundials.h"

#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>

#include <cstdlib>
#include <memory>
#include <string>

namespace granular::core
{

namespace
{
int identity_residual(N_Vector u, N_Vector f, void*)
{
  N_VScale(1.0, u, f);
  return 0;
}
} // namespace

void provoke_sundials_error()
{
  SundialsContext ctx;
  std::unique_ptr<_generic_N_Vector, void (*)(N_Vector)> u(N_VNew_Serial(3, ctx), N_VDestroy);
  N_VConst(1.0, u.get());
  void* kin = KINCreate(ctx);
  struct Free
  {
    void operator()(void* k) const { KINFree(&k); }
  };
  std::unique_ptr<void, Free> guard(kin);
  KINSetErrHandlerFn(kin, record_sundials_message, nullptr);
  check_sundials(KINInit(kin, identity_residual, u.get()), "KINInit", "KIN_SUCCESS");
  // Illegal: the scaling vectors must not be NULL. KINSOL reports it through
  // the error handler, with its own message.
  const int flag = KINSol(kin, u.get(), KIN_LINESEARCH, nullptr, u.get());
  char* name = KINGetReturnFlagName(flag);
  const std::string flag_name = name ? name : "unknown";
  std::free(name);
  check_sundials(flag, "KINSol", flag_name);
}

} // namespace granular::core
