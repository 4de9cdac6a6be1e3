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

namespace {
constexpr int NORMAL_VALUES = 4;    // a reference normal's three components and 1 once made
}

/* ---------------------------------------------------------------------- */

FixDEMShellPoisson::FixDEMShellPoisson(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), sums(nullptr), reference_normal(nullptr),
    weights(DEMShell::PoissonWeights::TANGENT), transverse(DEMShell::PoissonTransverse::SYMMETRIC),
    comm_mode(Comm::SUMS), nmax_zeroed(0)
{
  if (igroup != 0)
    error->all(FLERR, "fix dem/shell/poisson couples every dem/shell bond: use group 'all', "
                      "not '{}'", arg[1]);
  for (int iarg = 3; iarg < narg; iarg += 2) {
    const bool weights_keyword = strcmp(arg[iarg], "weights") == 0;
    if (!weights_keyword && strcmp(arg[iarg], "transverse") != 0)
      error->all(FLERR, "Illegal fix dem/shell/poisson command: unexpected argument '{}' (the "
                        "fix's keywords are 'weights' and 'transverse')", arg[iarg]);
    if (iarg + 1 >= narg)
      error->all(FLERR, "fix dem/shell/poisson {}: missing value ({})", arg[iarg],
                 weights_keyword ? "'tangent' or 'chord'" : "'mean' or 'symmetric'");
    const char *value = arg[iarg + 1];
    if (weights_keyword) {
      if (strcmp(value, "tangent") == 0)
        weights = DEMShell::PoissonWeights::TANGENT;
      else if (strcmp(value, "chord") == 0)
        weights = DEMShell::PoissonWeights::CHORD;
      else
        error->all(FLERR, "fix dem/shell/poisson weights must be 'tangent' or 'chord', not '{}'",
                   value);
    } else if (strcmp(value, "mean") == 0) {
      transverse = DEMShell::PoissonTransverse::MEAN;
    } else if (strcmp(value, "symmetric") == 0) {
      transverse = DEMShell::PoissonTransverse::SYMMETRIC;
    } else {
      error->all(FLERR, "fix dem/shell/poisson transverse must be 'mean' or 'symmetric', not '{}'",
                 value);
    }
  }
  schedule.weights = weights;
  schedule.transverse_form = transverse;
  comm_forward = NCOMM;    // at least the 4 values of a reference normal
  comm_reverse = NCOMM;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  if (weights == DEMShell::PoissonWeights::TANGENT) {
    restart_peratom = 1;
    create_attribute = 1;    // atoms created later make their normal (set_arrays)
    atom->add_callback(Atom::RESTART);
  }
}

/* ---------------------------------------------------------------------- */

FixDEMShellPoisson::~FixDEMShellPoisson()
{
  atom->delete_callback(id, Atom::GROW);
  if (restart_peratom) atom->delete_callback(id, Atom::RESTART);
  memory->destroy(sums);
  memory->destroy(reference_normal);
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
  memory->grow(reference_normal, nmax, NORMAL_VALUES, "dem/shell/poisson:reference_normal");
  // rows the bond style does not write (atoms whose sums it keeps elsewhere) are still
  // communicated, and never read: new ones are zeroed so that nothing uninitialised is
  for (int i = nmax_zeroed; i < nmax; i++) {
    for (int k = 0; k < NSUM; k++) sums[i][k] = 0.0;
    set_arrays(i);
  }
  nmax_zeroed = std::max(nmax_zeroed, nmax);
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < NORMAL_VALUES; k++) reference_normal[j][k] = reference_normal[i][k];
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::set_arrays(int i)
{
  for (int k = 0; k < NORMAL_VALUES; k++) reference_normal[i][k] = 0.0;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NORMAL_VALUES; k++) buf[k] = reference_normal[i][k];
  return NORMAL_VALUES;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NORMAL_VALUES; k++) reference_normal[nlocal][k] = buf[k];
  return NORMAL_VALUES;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::pack_restart(int i, double *buf)
{
  buf[0] = NORMAL_VALUES + 1;
  for (int k = 0; k < NORMAL_VALUES; k++) buf[k + 1] = reference_normal[i][k];
  return NORMAL_VALUES + 1;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < NORMAL_VALUES; k++) reference_normal[nlocal][k] = extra[nlocal][m++];
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::size_restart(int /*nlocal*/)
{
  return NORMAL_VALUES + 1;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::maxsize_restart()
{
  return NORMAL_VALUES + 1;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellPoisson::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/,
                                          int * /*pbc*/)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    if (comm_mode == Comm::REFERENCE_NORMALS) {
      for (int k = 0; k < NORMAL_VALUES; k++) buf[m++] = reference_normal[list[i]][k];
      continue;
    }
    const double *s = sums[list[i]];
    for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
      for (const int k : COMPONENTS) buf[m++] = s[block + k];
  }
  return m;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellPoisson::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    if (comm_mode == Comm::REFERENCE_NORMALS) {
      for (int k = 0; k < NORMAL_VALUES; k++) reference_normal[i][k] = buf[m++];
      continue;
    }
    double *s = sums[i];
    for (const int block : {DIRS, EPS_DIRS, KAPPA_DIRS})
      for (const int k : COMPONENTS) s[block + k] = buf[m++];
  }
}

/* ----------------------------------------------------------------------
   reverse: the ghosts' partial sums, or their reference normals' partial sums (kept in
   the first three values of sums while the normals are made)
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
      for (int k = 0; k < 3; k++) buf[m++] = s[k];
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
      for (int k = 0; k < 3; k++) s[k] += buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

double FixDEMShellPoisson::memory_usage()
{
  return (double) atom->nmax * (NSUM + NORMAL_VALUES) * sizeof(double) + schedule.memory_usage();
}
