/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The fracture ledger, see dem_shell_fracture.h.
------------------------------------------------------------------------- */

#include "dem_shell_fracture.h"

#include "atom.h"
#include "compat_update_special_bonds.h"
#include "fix_dem_shell_history.h"
#include "force.h"
#include "neighbor.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace DEMShell {

/* ---------------------------------------------------------------------- */

Fracture::Fracture(LAMMPS *_lmp) :
    Pointers(_lmp), update_special(nullptr), broken_local(0.0), removed_local(0.0),
    removed_total(0.0)
{
}

/* ----------------------------------------------------------------------
   it keeps a negative type in its atoms' lists until the next exchange
------------------------------------------------------------------------- */

void Fracture::break_bond(const BondEntry &bond, double energy)
{
  const auto &[n, a, b] = bond;
  int **bondlist = neighbor->bondlist;
  const int type = bondlist[n][2];
  bondlist[n][2] = 0;
  if (update_special) static_cast<FixUpdateSpecialBonds *>(update_special)->add_broken_bond(a, b);
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  for (const int i : {a, b}) {
    if (i >= nlocal) continue;
    const tagint partner = tag[i == a ? b : a];
    for (int m = 0; m < atom->num_bond[i]; m++)
      if (atom->bond_atom[i][m] == partner && atom->bond_type[i][m] == type)
        atom->bond_type[i][m] = -type;
  }
  pending.push_back({tag[a], tag[b], update->ntimestep, energy});
  broken_local += energy;
}

/* ----------------------------------------------------------------------
   as in LAMMPS' BPM styles, so that restart and data files (which write turned-off bonds
   as intact) and the special lists rebuilt from them no longer hold them. A bond broken
   in this very step stays: a run resumed at this step re-evaluates it from the same
   state, breaks it again and so takes the same step the same way (it enters the Poisson
   sums of the step it breaks in).
------------------------------------------------------------------------- */

void Fracture::remove_broken(FixDEMShellHistory &store)
{
  if (force->newton_bond) return;    // breakage needs newton_bond off (init_style)
  const bigint now = update->ntimestep;
  bigint removed = 0;
  std::vector<BrokenBond> keep;
  for (const BrokenBond &bond : pending) {
    if (bond.step >= now) {
      keep.push_back(bond);
      continue;
    }
    removed_local += bond.energy;
    for (const auto &[self, partner] : {std::make_pair(bond.first, bond.second),
                                        std::make_pair(bond.second, bond.first)}) {
      const int i = atom->map(self);
      if (i < 0 || i >= atom->nlocal) continue;
      for (int m = 0; m < atom->num_bond[i]; m++)
        if (atom->bond_atom[i][m] == partner && atom->bond_type[i][m] < 0) {
          store.remove_bond(i, m);
          removed++;
          break;
        }
    }
  }
  pending.swap(keep);
  // newton_bond off keeps each bond with both of its atoms
  bigint total = 0;
  MPI_Allreduce(&removed, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  atom->nbonds -= total / 2;
  MPI_Allreduce(&removed_local, &removed_total, 1, MPI_DOUBLE, MPI_SUM, world);
}

/* ---------------------------------------------------------------------- */

double Fracture::energy() const
{
  double total = 0.0;
  MPI_Allreduce(&broken_local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  return total;
}

/* ---------------------------------------------------------------------- */

void Fracture::restore(double removed)
{
  broken_local = removed_local = removed_total = removed;
}

}    // namespace DEMShell
