/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   pair_style dem/shell/contact (see pair_dem_shell_contact.h and
   doc/pair_dem_shell_contact.md).

   A half neighbour list with newton on adds each pair's force to its two atoms where the
   loop meets it and to ghosts summed back by reverse communication: an atom with three
   or more contacts gets its sum in an order that depends on the atoms' local order and
   the decomposition, so that a crush with self-contact rounds differently on every
   rebalance and diverges between runs. Here a full list gives every local atom all its
   contacts; each atom sums its own, ordered by its partners' IDs, and no ghost force is
   written: each pair is evaluated twice, once for each atom.
------------------------------------------------------------------------- */

#include "pair_dem_shell_contact.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

PairDEMShellContact::PairDEMShellContact(LAMMPS *lmp) :
    Pair(lmp), k(nullptr), cut(nullptr), gamma(nullptr)
{
  writedata = 1;
  // forces go to local atoms only: the virial is tallied pair by pair
  no_virial_fdotr_compute = 1;
}

PairDEMShellContact::~PairDEMShellContact()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(k);
    memory->destroy(cut);
    memory->destroy(gamma);
  }
}

void PairDEMShellContact::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  memory->create(k, n + 1, n + 1, "pair:k");
  memory->create(cut, n + 1, n + 1, "pair:cut");
  memory->create(gamma, n + 1, n + 1, "pair:gamma");
}

/* ----------------------------------------------------------------------
   the force along del = x_i - x_j (divided by r, as LAMMPS' fpair): the spring
   k (r_c - r) and the dashpot -gamma v_n (1 - (r/r_c)^8) on the approach speed; the
   spring energy k (r_c - r)^2 / 2
------------------------------------------------------------------------- */

double PairDEMShellContact::pair_force(int i, int j, int itype, int jtype, double rsq,
                                       double factor, const double *del, double &energy) const
{
  double **v = atom->v;
  const double r = std::sqrt(rsq);
  const double overlap = cut[itype][jtype] - r;
  double fpair = k[itype][jtype] * overlap;
  energy = 0.5 * k[itype][jtype] * overlap * overlap * factor;
  if (gamma[itype][jtype] > 0.0) {
    double smooth = rsq / cutsq[itype][jtype];
    smooth *= smooth;
    smooth = 1.0 - smooth * smooth;
    const double dot = del[0] * (v[i][0] - v[j][0]) + del[1] * (v[i][1] - v[j][1]) +
        del[2] * (v[i][2] - v[j][2]);
    fpair -= gamma[itype][jtype] * dot / r * smooth;
  }
  return fpair * factor / r;
}

void PairDEMShellContact::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x, **f = atom->f;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const double *special_lj = force->special_lj;

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int itype = type[i];
    const int *jlist = list->firstneigh[i];
    contacts.clear();
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      int j = jlist[jj];
      const double factor = special_lj[sbmask(j)];
      if (factor == 0.0) continue;
      j &= NEIGHMASK;
      const int jtype = type[j];
      Contact c;
      for (int d = 0; d < 3; d++) c.del[d] = x[i][d] - x[j][d];
      const double rsq = c.del[0] * c.del[0] + c.del[1] * c.del[1] + c.del[2] * c.del[2];
      if (rsq >= cutsq[itype][jtype]) continue;
      c.partner = tag[j];
      c.fpair = pair_force(i, j, itype, jtype, rsq, factor, c.del, c.energy);
      contacts.push_back(c);
    }
    if (contacts.empty()) continue;
    // a partner appears twice only through periodic images: its offset decides
    std::sort(contacts.begin(), contacts.end(), [](const Contact &a, const Contact &b) {
      if (a.partner != b.partner) return a.partner < b.partner;
      return std::lexicographical_compare(a.del, a.del + 3, b.del, b.del + 3);
    });
    double sum[3] = {0.0, 0.0, 0.0};
    for (const Contact &c : contacts) {
      for (int d = 0; d < 3; d++) sum[d] += c.del[d] * c.fpair;
      if (evflag) ev_tally_full(i, c.energy, 0.0, c.fpair, c.del[0], c.del[1], c.del[2]);
    }
    for (int d = 0; d < 3; d++) f[i][d] += sum[d];
  }
}

void PairDEMShellContact::settings(int narg, char **arg)
{
  if (narg != 0)
    error->all(FLERR, "pair_style dem/shell/contact takes no settings (got '{}'); the "
               "coefficients go in pair_coeff", arg[0]);
}

/* ----------------------------------------------------------------------
   pair_coeff I J stiffness cutoff damping
------------------------------------------------------------------------- */

void PairDEMShellContact::coeff(int narg, char **arg)
{
  if (narg != 5)
    error->all(FLERR, "pair_coeff for dem/shell/contact: expected 'I J stiffness cutoff "
               "damping', got {} values", narg);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const double k_one = utils::numeric(FLERR, arg[2], false, lmp);
  const double cut_one = utils::numeric(FLERR, arg[3], false, lmp);
  const double gamma_one = utils::numeric(FLERR, arg[4], false, lmp);
  if (!(std::isfinite(k_one) && k_one > 0.0))
    error->all(FLERR, "pair_coeff for dem/shell/contact: stiffness = {} must be > 0", arg[2]);
  if (!(std::isfinite(cut_one) && cut_one > 0.0))
    error->all(FLERR, "pair_coeff for dem/shell/contact: cutoff = {} must be > 0 (the "
               "contact distance)", arg[3]);
  if (!(std::isfinite(gamma_one) && gamma_one >= 0.0))
    error->all(FLERR, "pair_coeff for dem/shell/contact: damping = {} must be >= 0", arg[4]);

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      k[i][j] = k_one;
      cut[i][j] = cut_one;
      gamma[i][j] = gamma_one;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0)
    error->all(FLERR, "pair_coeff for dem/shell/contact: types {} {} name no type pair", arg[0],
               arg[1]);
}

void PairDEMShellContact::init_style()
{
  if (!atom->tag_enable)
    error->all(FLERR, "pair_style dem/shell/contact requires atom IDs (it sums in their order)");
  bool damped = false;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j] && gamma[i][j] > 0.0) damped = true;
  if (damped && !comm->ghost_velocity)
    error->all(FLERR, "pair_style dem/shell/contact with damping > 0 needs the ghosts' "
               "velocities: add 'comm_modify vel yes'");
  neighbor->add_request(this, NeighConst::REQ_FULL);
}

double PairDEMShellContact::init_one(int i, int j)
{
  // no mixing: every type pair that may touch is given
  if (setflag[i][j] == 0)
    error->all(FLERR, "pair_style dem/shell/contact: no pair_coeff for types {} {} (no mixing "
               "rule: give every pair, e.g. 'pair_coeff * * ...')", i, j);
  cut[j][i] = cut[i][j];
  k[j][i] = k[i][j];
  gamma[j][i] = gamma[i][j];
  return cut[i][j];
}

void PairDEMShellContact::write_restart(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        fwrite(&k[i][j], sizeof(double), 1, fp);
        fwrite(&cut[i][j], sizeof(double), 1, fp);
        fwrite(&gamma[i][j], sizeof(double), 1, fp);
      }
    }
}

void PairDEMShellContact::read_restart(FILE *fp)
{
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (!setflag[i][j]) continue;
      double values[3];
      if (me == 0) utils::sfread(FLERR, values, sizeof(double), 3, fp, nullptr, error);
      MPI_Bcast(values, 3, MPI_DOUBLE, 0, world);
      k[i][j] = values[0];
      cut[i][j] = values[1];
      gamma[i][j] = values[2];
    }
}

void PairDEMShellContact::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    utils::print(fp, "{} {:.17g} {:.17g} {:.17g}\n", i, k[i][i], cut[i][i], gamma[i][i]);
}

// the form the stable-step estimate reads (bond_dem_shell_timestep.cpp): I J k cutoff gamma
void PairDEMShellContact::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      utils::print(fp, "{} {} {:.17g} {:.17g} {:.17g}\n", i, j, k[i][j], cut[i][j], gamma[i][j]);
}

double PairDEMShellContact::single(int i, int j, int itype, int jtype, double rsq,
                                   double /*factor_coul*/, double factor_lj, double &fforce)
{
  fforce = 0.0;
  if (rsq >= cutsq[itype][jtype] || factor_lj == 0.0) return 0.0;
  double **x = atom->x;
  const double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
  double energy;
  fforce = pair_force(i, j, itype, jtype, rsq, factor_lj, del, energy);
  return energy;
}
