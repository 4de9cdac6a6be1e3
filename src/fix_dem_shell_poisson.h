/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/poisson: Poisson coupling of dem/shell bonds (paper eqs. 12-13). Owns the
   coupling's schedule (dem_shell_poisson_schedule.h) and the per-atom sums of the atoms'
   links, and communicates them; bond_style dem/shell runs the schedule.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dem/shell/poisson,FixDEMShellPoisson);
// clang-format on
#else

#ifndef LMP_FIX_DEM_SHELL_POISSON_H
#define LMP_FIX_DEM_SHELL_POISSON_H

#include "dem_shell_poisson_schedule.h"
#include "fix.h"

namespace LAMMPS_NS {

class FixDEMShellPoisson : public Fix {
 public:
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

  double **sums;    // per atom, PoissonSums::NSUM values (see DEMShell::PoissonSums)
  DEMShell::PoissonSchedule schedule;
  DEMShell::PoissonWeights weights;    // keyword weights (default tangent)
  // what the communication carries: the sums (with the tangent weights forward also the
  // normals), or the normals alone (their first round with newton_bond on)
  enum class Comm { SUMS, NORMALS };
  Comm comm_mode;

 private:
  int nmax_zeroed;    // rows of sums zeroed so far
};

}    // namespace LAMMPS_NS

#endif
#endif
