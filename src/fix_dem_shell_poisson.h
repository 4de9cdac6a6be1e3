/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/poisson: Poisson coupling of dem/shell bonds (paper eqs. 12-13). Owns the
   coupling's schedule (dem_shell_poisson_schedule.h), the per-atom sums of the atoms'
   links and, for the tangent weights, the atoms' reference normals (which move with the
   atoms and are in restart files), and communicates them; bond_style dem/shell runs the
   schedule.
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
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  double **sums;    // per atom, PoissonSums::NSUM values (see DEMShell::PoissonSums)
  // per atom its reference normal n0 in its body frame and 1, or zeros while it has none
  // (tangent weights, PoissonSchedule::update_reference_normals)
  double **reference_normal;
  DEMShell::PoissonSchedule schedule;
  DEMShell::PoissonWeights weights;          // keyword weights (default tangent)
  DEMShell::PoissonTransverse transverse;    // keyword transverse (default mean)
  // what the communication carries: the sums, or the reference normals (forward: made
  // ones to the ghosts; reverse: with newton_bond on, the partial sums they are made of)
  enum class Comm { SUMS, REFERENCE_NORMALS };
  Comm comm_mode;

 private:
  int nmax_zeroed;    // rows of sums and reference normals zeroed so far
};

}    // namespace LAMMPS_NS

#endif
#endif
