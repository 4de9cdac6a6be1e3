/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/timestep, see doc/fix_dem_shell_timestep.md.
------------------------------------------------------------------------- */

#include "fix_dem_shell_timestep.h"

#include "atom.h"
#include "bond_dem_shell.h"
#include "error.h"
#include "fix_dem_shell_wall.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "output.h"
#include "pair.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
enum { CRITICAL, GERSHGORIN, TIMESTEP, ITERATIONS, CONTACTS, ESTIMATES, SECONDS, NVECTOR };

// per atom: the warm start's vector (6 values), then the one the last estimate started from
constexpr int NRITZ = 6, NSTORED = 2 * NRITZ;
// estimate again when the bonds' stiffening has grown by 20 %, about half (in ratio) of
// the rise of the largest eigenvalue that a FRACTION of 0.85-0.9 leaves room for
// (1/0.85^2 = 1.38, 1/0.9^2 = 1.23); looked at every 10 steps: a pass over the bonds'
// rotations, no forces, about 1 % of a crush's run
constexpr double DEFAULT_STIFFENING = 1.2;
constexpr int DEFAULT_CHECK = 10;
}

/* ----------------------------------------------------------------------
   fix ID group dem/shell/timestep FRACTION [every N] [warm yes|no]
                                   [stiffening F|no] [check N]
------------------------------------------------------------------------- */

FixDEMShellTimestep::FixDEMShellTimestep(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), fraction(0.0), every(0), stiffen(DEFAULT_STIFFENING),
    check(DEFAULT_CHECK), warm_start(true), ritz(nullptr),
    nmax_ritz(0), bond(nullptr), critical(0.0), gershgorin(0.0), dt_set(0.0), seconds(0.0),
    iterations(0), contacts(0), estimates(0)
{
  if (narg < 4)
    error->all(FLERR,
               "fix dem/shell/timestep needs FRACTION (the time step as a fraction of the "
               "estimated critical time step), got {} argument(s)",
               narg - 3);
  fraction = utils::numeric(FLERR, arg[3], false, lmp);
  // above 1 the bond style's check at setup stops the run (unless 'timestep_limit warn')
  if (!(fraction > 0.0) || !std::isfinite(fraction))
    error->all(FLERR,
               "fix dem/shell/timestep: FRACTION = {} must be finite and > 0 (the time step is "
               "FRACTION times the estimated critical time step)",
               arg[3]);
  int iarg = 4;
  int warm = -1;    // -1: not given
  while (iarg < narg) {
    if (strcmp(arg[iarg], "every") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix dem/shell/timestep every", error);
      every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (every < 0)
        error->all(FLERR,
                   "fix dem/shell/timestep: every N = {} must be >= 0 (0: at the setup of each "
                   "run only)",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "warm") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix dem/shell/timestep warm", error);
      if (strcmp(arg[iarg + 1], "yes") == 0)
        warm = 1;
      else if (strcmp(arg[iarg + 1], "no") == 0)
        warm = 0;
      else
        error->all(FLERR, "fix dem/shell/timestep: warm must be 'yes' or 'no', not '{}'",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "stiffening") == 0) {
      if (iarg + 1 >= narg)
        utils::missing_cmd_args(FLERR, "fix dem/shell/timestep stiffening", error);
      if (strcmp(arg[iarg + 1], "no") == 0) {
        stiffen = 0.0;
      } else {
        stiffen = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(stiffen > 1.0) || !std::isfinite(stiffen))
          error->all(FLERR,
                     "fix dem/shell/timestep: stiffening F = {} must be finite and > 1 (estimate "
                     "again when the bonds' stiffening has grown by F), or 'no'",
                     arg[iarg + 1]);
      }
      iarg += 2;
    } else if (strcmp(arg[iarg], "check") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix dem/shell/timestep check", error);
      check = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (check < 1)
        error->all(FLERR,
                   "fix dem/shell/timestep: check N = {} must be >= 1 (look at the bonds' "
                   "stiffening every N steps)",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Unknown fix dem/shell/timestep keyword '{}': expected 'every', 'warm', "
                 "'stiffening' or 'check'",
                 arg[iarg]);
    }
  }
  // by default only with periodic estimates: an estimate that forms its Ritz vector
  // costs twice its iterations, which a setup-only schedule would rarely get back
  warm_start = warm < 0 ? every > 0 : warm == 1;
  nevery = 1;
  scalar_flag = 1;
  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extscalar = 0;
  extvector = 0;
  time_depend = 1;    // the elapsed time is accumulated across time-step changes
  if (warm_start) {
    restart_peratom = 1;
    create_attribute = 1;    // atoms created later start without a vector (set_arrays)
    grow_arrays(atom->nmax);
    atom->add_callback(Atom::GROW);
    atom->add_callback(Atom::RESTART);
  }
}

/* ---------------------------------------------------------------------- */

FixDEMShellTimestep::~FixDEMShellTimestep()
{
  if (warm_start) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  memory->destroy(ritz);
}

/* ---------------------------------------------------------------------- */

int FixDEMShellTimestep::setmask()
{
  // setup_pre_force: the estimate before the setup forces; end_of_step: every N steps,
  // when more atoms touch a wall than the estimate counted, and when the bonds have
  // stiffened
  return PRE_FORCE | END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellTimestep::init()
{
  if (modify->get_fix_by_style("^dem/shell/timestep$").size() > 1)
    error->all(FLERR, "Only one fix dem/shell/timestep may be defined");
  bond = dynamic_cast<BondDEMShell *>(force->bond);
  if (!bond)
    error->all(FLERR, "fix dem/shell/timestep requires bond_style dem/shell, not {}",
               force->bond_style ? force->bond_style : "none");
  if (force->newton_bond)
    error->all(FLERR,
               "fix dem/shell/timestep needs 'newton on off' (newton_bond off): the estimate "
               "needs every bond of each atom on the atom's rank");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "fix dem/shell/timestep does not support run_style respa");
}

/* ----------------------------------------------------------------------
   after the setup's neighbour lists, before its forces: the estimate, then the step,
   so that the bond style's check at setup sees the step set here
------------------------------------------------------------------------- */

void FixDEMShellTimestep::setup_pre_force(int /*vflag*/)
{
  if (update->whichflag != 1) return;
  estimate_and_set();
}

/* ---------------------------------------------------------------------- */

void FixDEMShellTimestep::end_of_step()
{
  bool due = every > 0 && update->ntimestep % every == 0;
  // the walls' contact counts are global: every rank decides alike
  for (const auto &[wall, counted] : bond->last_estimate().walls)
    due = due || wall->contact_count() > counted;
  // the stiffening is global: every rank decides alike
  if (!due && stiffen > 0.0 && update->ntimestep % check == 0)
    due = bond->stiffening() > stiffen * bond->last_estimate().stiffening;
  if (due) estimate_and_set();
}

/* ---------------------------------------------------------------------- */

void FixDEMShellTimestep::estimate_and_set()
{
  if (warm_start)
    for (int i = 0; i < atom->nlocal; i++)
      for (int c = 0; c < NRITZ; c++) ritz[i][NRITZ + c] = ritz[i][c];
  const BondDEMShell::TimestepEstimate &found =
      bond->estimate_timestep(groupbit, warm_start ? ritz : nullptr);
  estimates++;
  seconds += found.seconds;
  critical = found.critical;
  gershgorin = found.gershgorin;
  iterations = found.iterations;
  contacts = found.contacts;
  if (!(critical > 0.0))
    error->all(FLERR,
               "fix dem/shell/timestep: no estimate of the critical time step (the group has "
               "no moving atom with a dem/shell bond or a contact)");
  dt_set = fraction * critical;
  if (dt_set == update->dt) return;
  // as fix dt/reset: the elapsed time so far at the old step, then whatever depends on it
  update->update_time();
  update->dt = dt_set;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &fix : modify->get_fix_list()) fix->reset_dt();
  output->reset_dt();
}

/* ---------------------------------------------------------------------- */

double FixDEMShellTimestep::compute_scalar()
{
  return critical;
}

/* ---------------------------------------------------------------------- */

double FixDEMShellTimestep::compute_vector(int n)
{
  switch (n) {
    case CRITICAL: return critical;
    case GERSHGORIN: return gershgorin;
    case TIMESTEP: return dt_set;
    case ITERATIONS: return iterations;
    case CONTACTS: return static_cast<double>(contacts);
    case ESTIMATES: return static_cast<double>(estimates);
    case SECONDS: return seconds;
    default: return 0.0;
  }
}

/* ----------------------------------------------------------------------
   the warm start's per-atom vectors: zero for atoms that have none yet
------------------------------------------------------------------------- */

double FixDEMShellTimestep::memory_usage()
{
  return static_cast<double>(nmax_ritz) * NSTORED * sizeof(double);
}

void FixDEMShellTimestep::grow_arrays(int nmax)
{
  memory->grow(ritz, nmax, NSTORED, "dem/shell/timestep:ritz");
  for (int i = nmax_ritz; i < nmax; i++)
    for (int c = 0; c < NSTORED; c++) ritz[i][c] = 0.0;
  nmax_ritz = nmax;
}

void FixDEMShellTimestep::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int c = 0; c < NSTORED; c++) ritz[j][c] = ritz[i][c];
}

void FixDEMShellTimestep::set_arrays(int i)
{
  for (int c = 0; c < NSTORED; c++) ritz[i][c] = 0.0;
}

int FixDEMShellTimestep::pack_exchange(int i, double *buf)
{
  for (int c = 0; c < NSTORED; c++) buf[c] = ritz[i][c];
  return NSTORED;
}

int FixDEMShellTimestep::unpack_exchange(int nlocal, double *buf)
{
  for (int c = 0; c < NSTORED; c++) ritz[nlocal][c] = buf[c];
  return NSTORED;
}

// the vector the last estimate started from; read back as the next start
int FixDEMShellTimestep::pack_restart(int i, double *buf)
{
  buf[0] = NRITZ + 1;
  for (int c = 0; c < NRITZ; c++) buf[c + 1] = ritz[i][NRITZ + c];
  return NRITZ + 1;
}

void FixDEMShellTimestep::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int c = 0; c < NRITZ; c++) ritz[nlocal][c] = ritz[nlocal][NRITZ + c] = extra[nlocal][m++];
}

int FixDEMShellTimestep::size_restart(int /*nlocal*/)
{
  return NRITZ + 1;
}

int FixDEMShellTimestep::maxsize_restart()
{
  return NRITZ + 1;
}
