/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/poisson: Poisson coupling of dem/shell bonds (paper eqs. 12-13).
   Holds, per atom, the direction-weighted sums of the strains and curvatures of the
   atom's links, and communicates them; bond_style dem/shell fills and uses them.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dem/shell/poisson,FixDEMShellPoisson);
// clang-format on
#else

#ifndef LMP_FIX_DEM_SHELL_POISSON_H
#define LMP_FIX_DEM_SHELL_POISSON_H

#include "fix.h"

namespace LAMMPS_NS {

class FixDEMShellPoisson : public Fix {
 public:
  /* per-atom sums over the atom's links k (unit direction t_k, strain eps_k, curvature
     kappa_k): sum t t^T, sum eps t t^T and sum kappa t t^T, each a symmetric tensor in a
     block of two 4-vectors, diagonal xx yy zz and off-diagonal xy xz yz, each with a
     fourth slot whose content is not used (the bond style adds whole vectors), so that
     the bond style adds them four at a time; the sums of 1, eps and kappa are the
     traces (|t_k| = 1, to rounding) */
  enum { DIRS = 0, EPS_DIRS = 8, KAPPA_DIRS = 16, BLOCK = 8, OFF_DIAGONAL = 4, NSUM = 24 };
  // the six tensor components of a block, which are communicated (3 x 6 values)
  enum { NCOMM = 18 };
  static constexpr int COMPONENTS[6] = {0, 1, 2, 4, 5, 6};

  FixDEMShellPoisson(class LAMMPS *, int, char **);
  ~FixDEMShellPoisson() override;
  int setmask() override;
  void init() override;
  void grow_arrays(int) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  double **sums;

 private:
  int nmax_zeroed;    // rows of sums zeroed so far
};

}    // namespace LAMMPS_NS

#endif
#endif
