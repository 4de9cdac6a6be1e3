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
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void pre_force(int) override {}
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;

 private:
  double fraction;    // time step = fraction x estimate
  int every;          // re-estimate every this many steps; 0: at setup only
  class BondDEMShell *bond;
  double critical, gershgorin, dt_set, seconds;
  int iterations;
  bigint contacts, estimates;

  void estimate_and_set();
};

}    // namespace LAMMPS_NS

#endif
#endif
