/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/poisson, see doc/fix_dem_shell_poisson.md.
------------------------------------------------------------------------- */

#include "fix_dem_shell_poisson.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"

#include <algorithm>

using namespace LAMMPS_NS;
using namespace DEMShell::PoissonSums;

/* ---------------------------------------------------------------------- */

FixDEMShellPoisson::FixDEMShellPoisson(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), sums(nullptr), nmax_zeroed(0)
{
  if (narg > 3)
    error->all(FLERR, "Illegal fix dem/shell/poisson command: unexpected argument '{}' (the "
                      "fix takes no keywords)", arg[3]);
  if (igroup != 0)
    error->all(FLERR, "fix dem/shell/poisson couples every dem/shell bond: use group 'all', "
                      "not '{}'", arg[1]);
  comm_forward = NCOMM;
  comm_reverse = NCOMM;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
}

/* ---------------------------------------------------------------------- */

FixDEMShellPoisson::~FixDEMShellPoisson()
{
  atom->delete_callback(id, Atom::GROW);
  memory->destroy(sums);
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::setmask()
{
  return 0;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::init()
{
  if (modify->get_fix_by_style("^dem/shell/poisson$").size() > 1)
    error->all(FLERR, "Only one fix dem/shell/poisson may be defined");
  if (!force->bond || !utils::strmatch(force->bond_style, "^dem/shell"))
    error->all(FLERR, "fix dem/shell/poisson requires bond_style dem/shell, not {}",
               force->bond_style ? force->bond_style : "none");
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::grow_arrays(int nmax)
{
  memory->grow(sums, nmax, NSUM, "dem/shell/poisson:sums");
  // rows the bond style does not write (atoms whose sums it keeps elsewhere) are still
  // communicated, and never read: new ones are zeroed so that nothing uninitialised is
  for (int i = nmax_zeroed; i < nmax; i++)
    for (int k = 0; k < NSUM; k++) sums[i][k] = 0.0;
  nmax_zeroed = std::max(nmax_zeroed, nmax);
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/,
                                          int * /*pbc*/)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
      for (const int k : COMPONENTS) buf[m++] = sums[list[i]][block + k];
  return m;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
      for (const int k : COMPONENTS) sums[i][block + k] = buf[m++];
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
      for (const int k : COMPONENTS) buf[m++] = sums[i][block + k];
  return m;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
      for (const int k : COMPONENTS) sums[list[i]][block + k] += buf[m++];
}

/* ---------------------------------------------------------------------- */

double FixDEMShellPoisson::memory_usage()
{
  return (double) atom->nmax * NSUM * sizeof(double) + schedule.memory_usage();
}
