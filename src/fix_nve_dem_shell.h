/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix nve/dem/shell: velocity-Verlet for finite-size spheres with orientation
   (atom_style bpm/sphere), the physics of fix nve/bpm/sphere with the orientation
   advanced by the exact rotation of the step instead of a Richardson iteration.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(nve/dem/shell,FixNVEDEMShell);
// clang-format on
#else

#ifndef LMP_FIX_NVE_DEM_SHELL_H
#define LMP_FIX_NVE_DEM_SHELL_H

#include "fix.h"

namespace LAMMPS_NS {

class FixNVEDEMShell : public Fix {
 public:
  FixNVEDEMShell(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void reset_dt() override;

 protected:
  double dtv, dtf;
};

}    // namespace LAMMPS_NS

#endif
#endif
