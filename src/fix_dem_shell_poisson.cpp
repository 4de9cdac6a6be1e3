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
#include <cstring>

using namespace LAMMPS_NS;
using namespace DEMShell::PoissonSums;

/* ---------------------------------------------------------------------- */

FixDEMShellPoisson::FixDEMShellPoisson(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), sums(nullptr), weights(DEMShell::PoissonWeights::TANGENT),
    comm_mode(Comm::SUMS), nmax_zeroed(0)
{
  if (igroup != 0)
    error->all(FLERR, "fix dem/shell/poisson couples every dem/shell bond: use group 'all', "
                      "not '{}'", arg[1]);
  for (int iarg = 3; iarg < narg; iarg += 2) {
    if (strcmp(arg[iarg], "weights") != 0)
      error->all(FLERR, "Illegal fix dem/shell/poisson command: unexpected argument '{}' (the "
                        "fix's only keyword is 'weights')", arg[iarg]);
    if (iarg + 1 >= narg)
      error->all(FLERR, "fix dem/shell/poisson weights: missing value ('tangent' or 'chord')");
    if (strcmp(arg[iarg + 1], "tangent") == 0)
      weights = DEMShell::PoissonWeights::TANGENT;
    else if (strcmp(arg[iarg + 1], "chord") == 0)
      weights = DEMShell::PoissonWeights::CHORD;
    else
      error->all(FLERR, "fix dem/shell/poisson weights must be 'tangent' or 'chord', not '{}'",
                 arg[iarg + 1]);
  }
  schedule.weights = weights;
  comm_forward = NCOMM + NCOMM_NORMAL;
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
  for (int i = 0; i < n; i++) {
    const double *s = sums[list[i]];
    if (comm_mode == Comm::SUMS)
      for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
        for (const int k : COMPONENTS) buf[m++] = s[block + k];
    if (comm_mode == Comm::NORMALS || weights == DEMShell::PoissonWeights::TANGENT)
      for (int k = 0; k < NCOMM_NORMAL; k++) buf[m++] = s[NORMAL + k];
  }
  return m;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    double *s = sums[i];
    if (comm_mode == Comm::SUMS)
      for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
        for (const int k : COMPONENTS) s[block + k] = buf[m++];
    if (comm_mode == Comm::NORMALS || weights == DEMShell::PoissonWeights::TANGENT)
      for (int k = 0; k < NCOMM_NORMAL; k++) s[NORMAL + k] = buf[m++];
  }
}

/* ----------------------------------------------------------------------
   reverse: the ghosts' partial sums, or (first round) their partial normals
------------------------------------------------------------------------- */

int FixDEMShellPoisson::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    const double *s = sums[i];
    if (comm_mode == Comm::SUMS)
      for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
        for (const int k : COMPONENTS) buf[m++] = s[block + k];
    else
      for (int k = 0; k < NCOMM_NORMAL; k++) buf[m++] = s[NORMAL + k];
  }
  return m;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    double *s = sums[list[i]];
    if (comm_mode == Comm::SUMS)
      for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
        for (const int k : COMPONENTS) s[block + k] += buf[m++];
    else
      for (int k = 0; k < NCOMM_NORMAL; k++) s[NORMAL + k] += buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

double FixDEMShellPoisson::memory_usage()
{
  return (double) atom->nmax * NSUM * sizeof(double) + schedule.memory_usage();
}
