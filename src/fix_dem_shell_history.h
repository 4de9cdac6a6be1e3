/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Internal fix DEMSHELL_HISTORY_SYNC of bond_style dem/shell. The bond style keeps its
   per-bond history in a dense array in evaluation order between neighbour-list builds
   and the per-atom, per-slot store (fix property/atom) only as the copy that travels
   with the atoms; this fix writes the dense array back whenever the per-atom copy is
   about to be used: before atoms migrate (which includes every step that writes a
   restart file) and at the end of a run. Before atoms migrate it also has the bond style
   take broken bonds out of the atoms' bond lists. Its scalar, f_DEMSHELL_HISTORY_SYNC, is
   the energy the broken bonds took away (cumulative), for energy balances.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(DEMSHELL_HISTORY_SYNC,FixDEMShellHistorySync);
// clang-format on
#else

#ifndef LMP_FIX_DEM_SHELL_HISTORY_H
#define LMP_FIX_DEM_SHELL_HISTORY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixDEMShellHistorySync : public Fix {
 public:
  FixDEMShellHistorySync(class LAMMPS *, int, char **);
  int setmask() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void min_pre_exchange() override;
  void post_run() override;
  double compute_scalar() override;

  class BondDEMShell *bond;    // set by the bond style that created the fix
};

}    // namespace LAMMPS_NS

#endif
#endif
