/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/timestep: sets the time step to a fraction of bond_style dem/shell's
   estimate of the critical step (largest frequency of the linearised lattice with its
   contacts, by Lanczos iteration) at the setup of each run and, optionally, every N
   steps, as the stiffest part of the structure changes.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dem/shell/timestep,FixDEMShellTimestep);
// clang-format on
#else

#ifndef LMP_FIX_DEM_SHELL_TIMESTEP_H
#define LMP_FIX_DEM_SHELL_TIMESTEP_H

#include "fix.h"

namespace LAMMPS_NS {

class FixDEMShellTimestep : public Fix {
 public:
  FixDEMShellTimestep(class LAMMPS *, int, char **);
  ~FixDEMShellTimestep() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void pre_force(int) override {}
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  // the warm start's vector rides with the atoms and into restart files
  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;

 private:
  double fraction;    // time step = fraction x estimate
  int every;          // re-estimate every this many steps; 0: at setup only
  double stiffen;     // ... and when the bonds' stiffening has grown by this factor since
                      // the estimate (0: not)
  int check;          // looked at every this many steps
  bool warm_start;    // Lanczos from the last estimate's top Ritz vector (lanczos_largest);
                      // by default with every > 0
  /* per atom, that vector (zero before the first estimate), and the one the last
     estimate started from: a restart written at an estimate's step stores the latter, so
     that the continuation's setup makes that estimate again the same way */
  double **ritz;
  int nmax_ritz;
  class BondDEMShell *bond;
  double critical, gershgorin, dt_set, seconds;
  int iterations;
  bigint contacts, estimates;

  void estimate_and_set();
};

}    // namespace LAMMPS_NS

#endif
#endif
