/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/wall, see doc/fix_dem_shell_wall.md.
------------------------------------------------------------------------- */

#include "fix_dem_shell_wall.h"

#include "atom.h"
#include "bond_dem_shell.h"
#include "comm.h"
#include "error.h"
#include "memory.h"
#include "force.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
enum { POSITION, VELOCITY, FORCE, CONTACTS, KINETIC, CONTACT_ENERGY, DISSIPATED, WORK, NVECTOR };
}

/* ----------------------------------------------------------------------
   fix ID group dem/shell/wall px py pz nx ny nz [mass M velocity V] [stiffness k]
                                                 [damping zeta] [radius R]
------------------------------------------------------------------------- */

FixDEMShellWall::FixDEMShellWall(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), position(0.0), velocity(0.0), mass(0.0), stiffness(0.0), zeta(0.2),
    contact_radius(-1.0), dtv(0.0), dtf(0.0), force_sum(0.0), contact_energy(0.0),
    contacts(0), dissipated(0.0), work(0.0), last_force(nullptr)
{
  if (narg < 9)
    error->all(FLERR,
               "fix dem/shell/wall needs a point and a normal 'px py pz nx ny nz', got {} "
               "argument(s)",
               narg - 3);
  double point[3];
  for (int k = 0; k < 3; k++) {
    point[k] = utils::numeric(FLERR, arg[3 + k], false, lmp);
    normal[k] = utils::numeric(FLERR, arg[6 + k], false, lmp);
  }
  const double len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!(len > 0.0) || !std::isfinite(len))
    error->all(FLERR, "fix dem/shell/wall: normal ({} {} {}) must be a non-zero vector", arg[6],
               arg[7], arg[8]);
  for (double &c : normal) c /= len;
  position = normal[0] * point[0] + normal[1] * point[1] + normal[2] * point[2];

  bool velocity_given = false;
  int iarg = 9;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix dem/shell/wall " + key, error);
    const double value = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    if (!std::isfinite(value))
      error->all(FLERR, "fix dem/shell/wall: {} = {} must be finite", key, arg[iarg + 1]);
    if (key == "mass") {
      if (!(value > 0.0))
        error->all(FLERR, "fix dem/shell/wall: mass = {} must be > 0 (omit it for a fixed wall)",
                   arg[iarg + 1]);
      mass = value;
    } else if (key == "velocity") {
      velocity = value;
      velocity_given = true;
    } else if (key == "stiffness") {
      if (!(value > 0.0))
        error->all(FLERR, "fix dem/shell/wall: stiffness = {} must be > 0", arg[iarg + 1]);
      stiffness = value;
    } else if (key == "damping") {
      if (!(value >= 0.0))
        error->all(FLERR, "fix dem/shell/wall: damping = {} must be >= 0", arg[iarg + 1]);
      zeta = value;
    } else if (key == "radius") {
      if (!(value >= 0.0))
        error->all(FLERR, "fix dem/shell/wall: radius = {} must be >= 0", arg[iarg + 1]);
      contact_radius = value;
    } else {
      error->all(FLERR,
                 "Unknown fix dem/shell/wall keyword '{}': expected 'mass', 'velocity', "
                 "'stiffness', 'damping' or 'radius'",
                 key);
    }
    iarg += 2;
  }
  if (velocity_given && mass == 0.0 && velocity != 0.0)
    error->all(FLERR, "fix dem/shell/wall: velocity {} needs a mass; a wall without mass is fixed",
               velocity);

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extscalar = 1;
  extvector = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;    // atoms created later start with no contact force (set_arrays)
  time_integrate = 0;      // integrates the wall, not atoms

  grow_arrays(atom->nmax);
  for (int i = 0; i < atom->nlocal; i++) last_force[i] = 0.0;
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
}

/* ---------------------------------------------------------------------- */

FixDEMShellWall::~FixDEMShellWall()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(last_force);
}

/* ---------------------------------------------------------------------- */

int FixDEMShellWall::setmask()
{
  int mask = POST_FORCE;
  if (mass > 0.0) mask |= INITIAL_INTEGRATE | FINAL_INTEGRATE;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::init()
{
  if (!atom->rmass_flag || !atom->radius_flag)
    error->all(FLERR, "fix dem/shell/wall requires per-atom mass and radius (atom_style bpm/sphere)");
  if (stiffness == 0.0 && !dynamic_cast<BondDEMShell *>(force->bond))
    error->all(FLERR,
               "fix dem/shell/wall: give 'stiffness', or use bond_style dem/shell whose "
               "normal springs set the default");
  reset_dt();
}

/* ----------------------------------------------------------------------
   the default stiffness, from the bonds' lengths once the setup has made the ghost atoms
   (at init they are missing, and the longest bonds seen would depend on the
   decomposition); collective: the bond style's time-step estimate calls it before it
   reads the stiffness, and setup() does for runs without it
------------------------------------------------------------------------- */

void FixDEMShellWall::resolve_stiffness()
{
  if (stiffness != 0.0) return;
  stiffness = dynamic_cast<BondDEMShell &>(*force->bond).typical_normal_stiffness();
  if (!(stiffness > 0.0))
    error->all(FLERR, "fix dem/shell/wall: no dem/shell bond to take the stiffness from; "
                      "give 'stiffness'");
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::setup(int vflag)
{
  resolve_stiffness();
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::initial_integrate(int /*vflag*/)
{
  // velocity Verlet of the wall, with the force of the last post_force
  velocity += dtf * (-force_sum / mass);
  position += dtv * velocity;
}

/* ----------------------------------------------------------------------
   penalty contact: overlap delta = R - (n.x - position) > 0 pushes the particle along n
   with k delta plus a dashpot on the relative normal velocity, never pulling.
   Energy bookkeeping per step, exact for velocity Verlet: the contact force works over
   the gap change vrel dt with the mean of its values at the step's ends; what the
   linear spring does not store is the dashpot's loss.
------------------------------------------------------------------------- */

void FixDEMShellWall::post_force(int /*vflag*/)
{
  double **x = atom->x, **v = atom->v, **f = atom->f;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;

  // per atom in contact now or at the last step: ID, force, spring energy, contact work
  contributions.clear();
  const tagint *tag = atom->tag;
  for (int i = 0; i < nlocal; i++) {
    double fn = 0.0, vrel = 0.0, energy = 0.0;
    if (mask[i] & groupbit) {
      const double gap =
          normal[0] * x[i][0] + normal[1] * x[i][1] + normal[2] * x[i][2] - position;
      const double reach = contact_radius >= 0.0 ? contact_radius : radius[i];
      const double delta = reach - gap;
      vrel = normal[0] * v[i][0] + normal[1] * v[i][1] + normal[2] * v[i][2] - velocity;
      if (delta > 0.0) {
        const double c = 2.0 * zeta * std::sqrt(stiffness * rmass[i]);
        fn = std::max(stiffness * delta - c * vrel, 0.0);
        f[i][0] += fn * normal[0];
        f[i][1] += fn * normal[1];
        f[i][2] += fn * normal[2];
        energy = 0.5 * stiffness * delta * delta;
      }
    }
    if (fn != 0.0 || last_force[i] != 0.0)
      contributions.push_back({(double) tag[i], fn, energy,
                               0.5 * (last_force[i] + fn) * vrel * dt});
    last_force[i] = fn;
  }
  double global[4];
  sum_in_id_order(global);
  if (!update->setupflag) {
    // the wall's velocity is its half-step value: force x velocity x dt is the force
    // over the wall's displacement
    work += 0.5 * dt * (force_sum + global[0]) * velocity;
    dissipated += -global[3] - (global[2] - contact_energy);
  }
  force_sum = global[0];
  contacts = static_cast<int>(global[1]);
  contact_energy = global[2];
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::atoms_touching(std::vector<int> &atoms) const
{
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double gap = normal[0] * x[i][0] + normal[1] * x[i][1] + normal[2] * x[i][2] - position;
    const double reach = contact_radius >= 0.0 ? contact_radius : radius[i];
    // touching to rounding: a wall placed at an atom's reach touches it
    if (gap <= reach * (1.0 + 1e-9)) atoms.push_back(i);
  }
}

/* ----------------------------------------------------------------------
   force, contact count, spring energy and contact work summed over the contributing
   atoms in atom-ID order, the same on every rank and for any decomposition (a sum of
   per-rank partial sums would round differently on another number of ranks, and the
   wall's force moves the wall)
------------------------------------------------------------------------- */

void FixDEMShellWall::sum_in_id_order(double *global)
{
  const int nprocs = comm->nprocs;
  int mine = static_cast<int>(contributions.size()) * 4;
  counts.resize(nprocs);
  offsets.resize(nprocs);
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    offsets[p] = total;
    total += counts[p];
  }
  gathered.resize(total);
  MPI_Allgatherv(reinterpret_cast<double *>(contributions.data()), mine, MPI_DOUBLE,
                 gathered.data(), counts.data(),
                 offsets.data(), MPI_DOUBLE, world);
  const int n = total / 4;
  order.resize(n);
  for (int k = 0; k < n; k++) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return gathered[4 * a] < gathered[4 * b]; });
  for (int k = 0; k < 4; k++) global[k] = 0.0;
  for (const int k : order) {
    const double *c = &gathered[4 * k];
    global[0] += c[1];
    global[1] += c[2] > 0.0 ? 1.0 : 0.0;    // in contact: overlap, spring energy > 0
    global[2] += c[2];
    global[3] += c[3];
  }
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::final_integrate()
{
  velocity += dtf * (-force_sum / mass);
}

/* ---------------------------------------------------------------------- */

double FixDEMShellWall::compute_scalar()
{
  return force_sum;
}

/* ---------------------------------------------------------------------- */

double FixDEMShellWall::compute_vector(int n)
{
  switch (n) {
    case POSITION: return position;
    case VELOCITY: return velocity;
    case FORCE: return force_sum;
    case CONTACTS: return contacts;
    case KINETIC: return 0.5 * mass * velocity * velocity;
    case CONTACT_ENERGY: return contact_energy;
    case DISSIPATED: return dissipated;
    case WORK: return work;
    default: return 0.0;
  }
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::write_restart(FILE *fp)
{
  // the stiffness too: its default comes from the bond lengths at the first setup, which a
  // continuation must not take again from the deformed geometry
  const double list[7] = {position, velocity, force_sum, contact_energy, dissipated, work,
                          stiffness};
  if (comm->me == 0) {
    const int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 7, fp);
  }
}

/* ---------------------------------------------------------------------- */

void FixDEMShellWall::restart(char *buf)
{
  const auto *list = reinterpret_cast<double *>(buf);
  position = list[0];
  velocity = list[1];
  force_sum = list[2];
  contact_energy = list[3];
  dissipated = list[4];
  work = list[5];
  if (stiffness == 0.0) stiffness = list[6];    // unless the continuation gives its own
}

/* ----------------------------------------------------------------------
   per-atom contact force of the last step, carried with the atoms
------------------------------------------------------------------------- */

void FixDEMShellWall::grow_arrays(int nmax)
{
  memory->grow(last_force, nmax, "dem/shell/wall:last_force");
}

void FixDEMShellWall::copy_arrays(int i, int j, int /*delflag*/)
{
  last_force[j] = last_force[i];
}

void FixDEMShellWall::set_arrays(int i)
{
  last_force[i] = 0.0;
}

int FixDEMShellWall::pack_exchange(int i, double *buf)
{
  buf[0] = last_force[i];
  return 1;
}

int FixDEMShellWall::unpack_exchange(int nlocal, double *buf)
{
  last_force[nlocal] = buf[0];
  return 1;
}

int FixDEMShellWall::pack_restart(int i, double *buf)
{
  buf[0] = 2;    // values for this atom, this count included
  buf[1] = last_force[i];
  return 2;
}

void FixDEMShellWall::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  last_force[nlocal] = extra[nlocal][m + 1];
}

int FixDEMShellWall::size_restart(int /*nlocal*/)
{
  return 2;
}

int FixDEMShellWall::maxsize_restart()
{
  return 2;
}

double FixDEMShellWall::memory_usage()
{
  return (double) atom->nmax * sizeof(double);
}
