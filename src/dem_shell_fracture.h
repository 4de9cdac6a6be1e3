/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The fracture ledger of bond_style dem/shell: bonds break (they stop acting at once, on
   every rank that holds them), wait in a pending list and leave their atoms' lists
   before the atoms next migrate; and the energy the broken bonds took away.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_FRACTURE_H
#define DEMSHELL_FRACTURE_H

#include "dem_shell_order.h"
#include "pointers.h"

#include <vector>

namespace LAMMPS_NS {
class Fix;
class FixDEMShellHistory;
}    // namespace LAMMPS_NS

namespace DEMShell {

class Fracture : protected LAMMPS_NS::Pointers {
 public:
  explicit Fracture(LAMMPS_NS::LAMMPS *);
  // broken pairs also leave the special lists (fix update/special/bonds), or nullptr
  void set_contact(LAMMPS_NS::Fix *update_special_bonds) { update_special = update_special_bonds; }
  // the bond breaks now, taking `energy` away (counted on the rank of its first atom)
  void break_bond(const BondEntry &bond, double energy);
  // bonds broken before this step leave their atoms' lists and history slots
  void remove_broken(LAMMPS_NS::FixDEMShellHistory &store);
  // energy the broken bonds took away, summed over ranks (cumulative)
  double energy() const;
  // restart files keep the energy of the bonds already removed (rank 0 writes it)
  double removed_energy() const { return removed_total; }
  void restore(double removed);

 private:
  // bonds this rank broke and has not yet removed: atom IDs and the step of the break
  struct BrokenBond {
    LAMMPS_NS::tagint first, second;
    LAMMPS_NS::bigint step;
    double energy;
  };
  std::vector<BrokenBond> pending;
  LAMMPS_NS::Fix *update_special;
  // energy the broken bonds took away: all on this rank (bonds whose first, lower-ID
  // atom is local), those already removed, and the latter's total over the ranks, which
  // restart files keep (bonds of the restart step break again in the continuation)
  double broken_local, removed_local, removed_total;
};

}    // namespace DEMShell

#endif
