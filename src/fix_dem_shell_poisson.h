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
     kappa_k): count, sum t t^T, sum eps, sum eps t t^T, sum kappa, sum kappa t t^T;
     tensors as xx yy zz xy xz yz */
  enum { COUNT = 0, DIRS = 1, EPS = 7, EPS_DIRS = 8, KAPPA = 14, KAPPA_DIRS = 15, NSUM = 21 };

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

  void clear(int);
  // adds a link's strain and curvature along direction t to atom i's sums
  void add(int i, const double *t, double eps, double kappa)
  {
    double *s = sums[i];
    const double tt[6] = {t[0] * t[0], t[1] * t[1], t[2] * t[2],
                          t[0] * t[1], t[0] * t[2], t[1] * t[2]};
    s[COUNT] += 1.0;
    s[EPS] += eps;
    s[KAPPA] += kappa;
    for (int k = 0; k < 6; k++) {
      s[DIRS + k] += tt[k];
      s[EPS_DIRS + k] += eps * tt[k];
      s[KAPPA_DIRS + k] += kappa * tt[k];
    }
  }

  double **sums;
};

}    // namespace LAMMPS_NS

#endif
#endif
