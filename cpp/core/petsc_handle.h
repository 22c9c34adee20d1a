// Ownership of PETSc objects: a handle destroyed with its owner (or when
// an exception leaves the scope that made it), unless PETSc has been
// finalised already (Python's exit handlers may finalise it before the last
// solver is collected, and then its objects are gone).
#pragma once

#include <petscsys.h>

#include <utility>

namespace granular::core
{

template <class T, PetscErrorCode (*Destroy)(T*)>
class PetscHandle
{
public:
  PetscHandle() = default;
  explicit PetscHandle(T handle) : h_(handle) {}
  ~PetscHandle() { reset(); }
  PetscHandle(const PetscHandle&) = delete;
  PetscHandle& operator=(const PetscHandle&) = delete;
  PetscHandle(PetscHandle&& o) noexcept : h_(std::exchange(o.h_, nullptr)) {}
  PetscHandle& operator=(PetscHandle&& o) noexcept
  {
    if (this != &o)
    {
      reset();
      h_ = std::exchange(o.h_, nullptr);
    }
    return *this;
  }

  /// The handle, for PETSc calls that take the object.
  operator T() const { return h_; } // NOLINT: used where PETSc takes a T
  T get() const { return h_; }
  /// Where a PETSc call that creates the object writes it (the old one
  /// destroyed first).
  T* out()
  {
    reset();
    return &h_;
  }
  /// Takes ownership of a handle made elsewhere (the old one destroyed).
  void reset(T handle = nullptr)
  {
    if (h_)
    {
      PetscBool finalized = PETSC_FALSE;
      PetscFinalized(&finalized);
      if (!finalized)
        Destroy(&h_);
    }
    h_ = handle;
  }

private:
  T h_ = nullptr;
};

} // namespace granular::core
