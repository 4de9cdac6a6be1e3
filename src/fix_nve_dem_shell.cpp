/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix nve/dem/shell, see doc/fix_nve_dem_shell.md.
------------------------------------------------------------------------- */

#include "fix_nve_dem_shell.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "update.h"

#include "dem_shell_math.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
// rotary inertia of a solid sphere, as fix nve/bpm/sphere and the bond style assume
constexpr double SPHERE_INERTIA = 0.4;

// v and omega by half a step of force and torque (dtf = dt/2 in force units)
DEMSHELL_INLINE void half_kick(double dtf, double mass, double radius, const double *f,
                               const double *torque, double *v, double *omega)
{
  const double dtfm = dtf / mass;
  const double dtirotate = dtf / (SPHERE_INERTIA * radius * radius * mass);
  for (int k = 0; k < 3; k++) {
    v[k] += dtfm * f[k];
    omega[k] += dtirotate * torque[k];
  }
}

/* q <- exp(a) q with a = omega dt / 2 (space frame, dq/dt = (0, omega) q / 2): the exact
   rotation of the step while omega is constant between the half kicks */
DEMSHELL_INLINE void rotate_quaternion(double *q, const double *omega, double half_dt)
{
  const double a[3] = {omega[0] * half_dt, omega[1] * half_dt, omega[2] * half_dt};
  const double h2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
  double c, sinc;    // cos|a| and sin|a|/|a|
  if (h2 < 1.0e-4) {
    // Taylor to h^6: the next terms are below 1e-19
    c = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 / 720.0));
    sinc = 1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 / 5040.0));
  } else {
    const double h = std::sqrt(h2);
    c = std::cos(h);
    sinc = std::sin(h) / h;
  }
  const double dq[4] = {c, sinc * a[0], sinc * a[1], sinc * a[2]};
  double out[4];
  DEMShell::qmul(dq, q, out);
  // one Newton step to unit length: round-off does not accumulate, no square root
  const double n2 = out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3];
  const double scale = 0.5 * (3.0 - n2);
  for (int k = 0; k < 4; k++) q[k] = out[k] * scale;
}
}    // namespace

/* ---------------------------------------------------------------------- */

FixNVEDEMShell::FixNVEDEMShell(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), dtv(0.0), dtf(0.0)
{
  if (narg > 3)
    error->all(FLERR,
               "Illegal fix nve/dem/shell command: unexpected argument '{}' (the fix takes no "
               "keywords)",
               arg[3]);
  if (!atom->quat_flag || !atom->radius_flag || !atom->omega_flag || !atom->torque_flag ||
      !atom->rmass_flag)
    error->all(FLERR,
               "fix nve/dem/shell requires per-atom quat, radius, omega, torque and rmass "
               "(atom_style bpm/sphere), not atom_style {}",
               atom->get_style());
  time_integrate = 1;
  dynamic_group_allow = 1;
}

/* ---------------------------------------------------------------------- */

int FixNVEDEMShell::setmask()
{
  return INITIAL_INTEGRATE | FINAL_INTEGRATE;
}

/* ---------------------------------------------------------------------- */

void FixNVEDEMShell::init()
{
  reset_dt();
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && !(radius[i] > 0.0 && rmass[i] > 0.0))
      error->one(FLERR,
                 "fix nve/dem/shell: atom {} has radius {} and mass {}; both must be > 0 "
                 "(finite-size spheres)",
                 atom->tag[i], radius[i], rmass[i]);
}

/* ---------------------------------------------------------------------- */

void FixNVEDEMShell::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;
}

/* ----------------------------------------------------------------------
   half kick of v and omega, drift of x, exact rotation of quat by omega dt
------------------------------------------------------------------------- */

void FixNVEDEMShell::initial_integrate(int /*vflag*/)
{
  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque, **quat = atom->quat;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = (igroup == atom->firstgroup) ? atom->nfirst : atom->nlocal;
  const double half_dt = 0.5 * dtv;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    half_kick(dtf, rmass[i], radius[i], f[i], torque[i], v[i], omega[i]);
    for (int k = 0; k < 3; k++) x[i][k] += dtv * v[i][k];
    rotate_quaternion(quat[i], omega[i], half_dt);
  }
}

/* ---------------------------------------------------------------------- */

void FixNVEDEMShell::final_integrate()
{
  double **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = (igroup == atom->firstgroup) ? atom->nfirst : atom->nlocal;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    half_kick(dtf, rmass[i], radius[i], f[i], torque[i], v[i], omega[i]);
  }
}
