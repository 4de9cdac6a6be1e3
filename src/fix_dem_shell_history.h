/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Internal fix DEMSHELL_HISTORY_SYNC: the per-bond history store of bond_style dem/shell.
   Each atom carries a slot per bond of its list (history, then the partner's ID) in a fix
   property/atom, which moves it with the atom (migration, sorting, restart files).
   Between neighbour-list builds the store keeps the rows of the rank's bonds densely, in
   the bond style's evaluation order, and writes them back to the slots whenever these
   are about to be used: before atoms migrate (which includes every step that writes a
   restart file) and at the end of a run; broken bonds then leave the atoms' lists (the
   fracture ledger, dem_shell_fracture.h). For energy balances its scalar,
   f_DEMSHELL_HISTORY_SYNC, is the energy the broken bonds took away (cumulative); its
   vector is that energy and the work the intact bonds' plastic laws have dissipated.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(DEMSHELL_HISTORY_SYNC,FixDEMShellHistory);
// clang-format on
#else

#ifndef LMP_FIX_DEM_SHELL_HISTORY_H
#define LMP_FIX_DEM_SHELL_HISTORY_H

#include "dem_shell_order.h"
#include "fix.h"

#include <functional>
#include <vector>

namespace DEMShell {
class Fracture;
}

namespace LAMMPS_NS {

class FixDEMShellHistory : public Fix {
 public:
  FixDEMShellHistory(class LAMMPS *, int, char **);
  int setmask() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void min_pre_exchange() override;
  void post_run() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  double memory_usage() override;

  // `nhistory` values per bond: the per-atom slots are made the first time, and cannot
  // change size after it
  void configure(int nhistory);
  int history_size() const { return nhistory; }
  // the ledger whose broken bonds leave the atoms' lists before atoms migrate, and the
  // bond style's sum of the dissipated work (collective)
  void attach(DEMShell::Fracture *ledger, std::function<double()> dissipated)
  {
    fracture = ledger;
    dissipated_work = std::move(dissipated);
  }

  // whether map() must be called: neighbor lists rebuilt, or per-atom arrays moved
  bool stale() const;
  // the rows of the bonds in `order`, read from their atoms' slots (new bonds: zero)
  void map(const std::vector<DEMShell::BondEntry> &order);
  double *row(int position) { return &rows[static_cast<size_t>(position) * nhistory]; }
  double *data() { return rows.data(); }
  const double *data() const { return rows.data(); }
  // the rows are about to change: they must be written back before atoms move
  void modified() { dirty = true; }
  void write_back();
  // write back and forget the mapping (atoms may change between runs)
  void release();

  // local atom i's slot of bond m of its list
  double *slot(int i, int m);
  // local atom i's slot of its bond with `partner`, nullptr if none
  double *find_slot(int i, tagint partner);
  // bond m leaves local atom i's list: the last bond takes its place, with its slot
  void remove_bond(int i, int m);

 private:
  int nhistory;
  int store_index;
  DEMShell::Fracture *fracture;
  std::function<double()> dissipated_work;
  /* rows in evaluation order, and the per-atom slots each is read from and written back
     to (the second when both atoms are local: newton_bond off keeps a bond at both) */
  std::vector<double> rows;
  std::vector<double *> slot_first, slot_second;
  bool mapped, dirty;
  bigint mapped_ncalls;
  int mapped_nmax, mapped_nbondlist;
  double **mapped_array;

  int slot_size() const { return nhistory + 1; }
  void reconcile_slots(int);
  void before_exchange();
};

}    // namespace LAMMPS_NS

#endif
#endif
