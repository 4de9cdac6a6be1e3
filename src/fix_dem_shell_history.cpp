/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix DEMSHELL_HISTORY_SYNC, see fix_dem_shell_history.h.
------------------------------------------------------------------------- */

#include "fix_dem_shell_history.h"

#include "bond_dem_shell.h"
#include "error.h"

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixDEMShellHistorySync::FixDEMShellHistorySync(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), bond(nullptr)
{
  if (narg != 3)
    error->all(FLERR, "fix DEMSHELL_HISTORY_SYNC is internal to bond_style dem/shell");
  scalar_flag = 1;
  global_freq = 1;
  extscalar = 1;
}

/* ----------------------------------------------------------------------
   energy the bonds that broke took away: the work on their normal and bending springs
   (their elastic energy when elastic) and the energy of their other springs
------------------------------------------------------------------------- */

double FixDEMShellHistorySync::compute_scalar()
{
  return bond ? bond->fracture_energy() : 0.0;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellHistorySync::setmask()
{
  // LAMMPS rebuilds neighbor lists on every step that writes a restart file, so
  // pre_exchange also covers restart output during a run
  return PRE_EXCHANGE | MIN_PRE_EXCHANGE;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistorySync::setup_pre_exchange()
{
  if (!bond) return;
  bond->write_back_history();
  bond->remove_broken_bonds();
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistorySync::pre_exchange()
{
  if (!bond) return;
  bond->write_back_history();
  bond->remove_broken_bonds();
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistorySync::min_pre_exchange()
{
  if (!bond) return;
  bond->write_back_history();
  bond->remove_broken_bonds();
}

/* ----------------------------------------------------------------------
   between runs atoms may be created, deleted or reordered: write back and forget the
   mapping, which the next run rebuilds; write_restart and write_data after the run see
   the broken bonds gone (neither calls setup_pre_exchange)
------------------------------------------------------------------------- */

void FixDEMShellHistorySync::post_run()
{
  if (!bond) return;
  bond->release_history();
  bond->remove_broken_bonds();
}
