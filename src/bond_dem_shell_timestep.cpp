/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell, its stable time step: the estimate (dem_shell_stiffness.h,
   dem_shell_timestep.h) with the contacts of walls and pair styles, its report and check
   at setup. See doc/bond_dem_shell.md, Stable time step.
------------------------------------------------------------------------- */

#include "bond_dem_shell.h"

#include "atom.h"
#include "comm.h"
#include "dem_shell_stiffness.h"
#include "dem_shell_timestep.h"
#include "error.h"
#include "fix_dem_shell_history.h"
#include "fix_dem_shell_poisson.h"
#include "fix_dem_shell_wall.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace DEMShell;

namespace {
// the Lanczos iteration: at most this many products, until the largest Ritz value's
// residual bound is this fraction of it
constexpr int LANCZOS_ITERATIONS = 300;
constexpr double LANCZOS_TOLERANCE = 1e-3;
}    // namespace

/* ---------------------------------------------------------------------- */

double BondDEMShell::stiffening()
{
  if (history->stale()) map_bonds();
  return bond_stiffening(lmp, order, history->data(), history->history_size());
}

/* ----------------------------------------------------------------------
   the stable time step now: the largest eigenvalue of the linearised, mass-scaled
   stiffness (bonds, Poisson coupling, contacts) by Lanczos iteration, and the bonds'
   Gershgorin bound beside it; the bonds are mapped first if the lists changed
------------------------------------------------------------------------- */

const BondDEMShell::TimestepEstimate &BondDEMShell::estimate_timestep(int groupbit, double **warm)
{
  estimate_pending = false;
  estimate = TimestepEstimate{};
  critical_dt = gershgorin_dt = 0.0;
  if (force->newton_bond) return estimate;
  const double started = MPI_Wtime();
  if (history->stale()) map_bonds();
  gershgorin_dt = gershgorin_timestep(lmp, order, history->data(), history->history_size(),
                                      section, poisson_fix != nullptr);
  const bool tangent = poisson_fix && poisson_fix->weights == PoissonWeights::TANGENT;
  if (tangent) poisson_fix->schedule.update_reference_normals(lmp, poisson_fix, first_pass_inputs());
  StiffnessInputs in{first_pass_inputs(), order.size(), section, plasticity,
                     poisson_fix != nullptr, tangent,
                     tangent ? poisson_fix->reference_normal : nullptr, atom->mask, groupbit,
                     poisson_fix ? poisson_fix->sums : nullptr};
  std::vector<ContactBlock> blocks = contact_blocks(groupbit, estimate);
  StiffnessOperator stiffness(lmp, in, first_pass, std::move(blocks));
  const LanczosResult found = lanczos_largest(lmp, stiffness, LANCZOS_ITERATIONS, LANCZOS_TOLERANCE, warm);
  estimate.gershgorin = gershgorin_dt;
  estimate.stiffening = bond_stiffening(lmp, order, history->data(), history->history_size());
  estimate.lambda = found.lambda;
  estimate.residual = found.ritz > 0.0 ? found.residual / found.ritz : 0.0;
  estimate.iterations = found.iterations;
  estimate.converged = found.converged;
  if (found.lambda > 0.0) {
    /* dashpots act on the half-step velocities: a mode of damping ratio zeta is stable to
       omega dt / 2 = sqrt(1 + zeta^2) - zeta. The highest mode's ratio is bounded by the
       bonds' largest ratio plus the contacts' largest dashpot over mass / (2 omega) */
    const double omega = std::sqrt(found.lambda);
    double zeta = 0.0;
    for (int t = 1; t <= atom->nbondtypes; t++)
      if (setflag[t]) zeta = std::max(zeta, damping[t]);
    zeta += estimate.contact_dashpot / (2.0 * omega);
    estimate.damping = zeta;
    estimate.critical = critical_dt = 2.0 / omega * (std::sqrt(1.0 + zeta * zeta) - zeta);
  }
  double seconds = MPI_Wtime() - started;
  MPI_Allreduce(&seconds, &estimate.seconds, 1, MPI_DOUBLE, MPI_MAX, world);
  return estimate;
}

/* ----------------------------------------------------------------------
   the translational contact stiffness of the local atoms in contact: every fix
   dem/shell/wall's stiffness along its normal on the atoms that touch it (a fix
   dem/shell/timestep estimates again when more touch), and pair_style dem/shell/contact's
   (or bpm/spring's) per
   pair contact within its cutoff plus the neighbour skin (the pairs that may touch
   before the next neighbour-list build; bonded pairs that its special factor excludes
   left out), bounded by 2 k t t^T on each of the two atoms (the pair's block
   k [1 -1; -1 1] t t^T lies below it). Each contribution is rounded to a multiple of
   2^-40 of the largest stiffness, so that the sums, which come in another order on
   another number of ranks (reverse communication), are exact
------------------------------------------------------------------------- */

std::vector<ContactBlock> BondDEMShell::contact_blocks(int groupbit, TimestepEstimate &found)
{
  const int nlocal = atom->nlocal, nall = atom->nlocal + atom->nghost;
  const int *mask = atom->mask;
  double **x = atom->x;
  std::vector<ContactBlock> blocks;

  struct Wall {
    FixDEMShellWall *fix;
    std::vector<int> atoms;
  };
  std::vector<Wall> walls;
  for (auto *fix : modify->get_fix_by_style("^dem/shell/wall$")) {
    auto *wall = dynamic_cast<FixDEMShellWall *>(fix);
    if (!wall) continue;
    wall->resolve_stiffness();
    walls.push_back({wall, {}});
    wall->atoms_touching(walls.back().atoms);
    bigint mine = static_cast<bigint>(walls.back().atoms.size()), all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    found.walls.emplace_back(wall, all);
  }

  // pair_style dem/shell/contact or bpm/spring (the same force): per type pair stiffness
  // and cutoff from its coefficients
  Pair *pair = force->pair;
  std::vector<double> pair_k, pair_cut, pair_gamma;
  const int ntypes = atom->ntypes;
  const bool spring_contact = pair && (utils::strmatch(force->pair_style, "^bpm/spring$") ||
                                       utils::strmatch(force->pair_style, "^dem/shell/contact$"));
  if (pair && !spring_contact && !utils::strmatch(force->pair_style, "^zero") &&
      comm->me == 0 && report_pending)
    error->warning(FLERR,
                   "bond_style dem/shell: the contact stiffness of pair_style {} is not in the "
                   "estimate of the critical time step (only dem/shell/contact's and "
                   "bpm/spring's are)",
                   force->pair_style);
  if (spring_contact && pair->list) {
    pair_k.assign((ntypes + 1) * (ntypes + 1), 0.0);
    pair_cut = pair_gamma = pair_k;
    char *text = nullptr;
    size_t size = 0;
    FILE *stream = open_memstream(&text, &size);
    if (stream) {
      pair->write_data_all(stream);
      fclose(stream);
      for (const auto &line : utils::split_lines(text ? text : "")) {
        const auto words = utils::split_words(line);
        if (words.size() < 5) continue;
        const int i = std::stoi(words[0]), j = std::stoi(words[1]);
        if (i < 1 || j < 1 || i > ntypes || j > ntypes) continue;
        for (const auto &[p, q] : {std::make_pair(i, j), std::make_pair(j, i)}) {
          pair_k[p * (ntypes + 1) + q] = std::stod(words[2]);
          pair_cut[p * (ntypes + 1) + q] = std::stod(words[3]);
          pair_gamma[p * (ntypes + 1) + q] = std::stod(words[4]);
        }
      }
      free(text);
    }
  }

  double largest = 0.0;
  for (const auto &wall : walls)
    if (!wall.atoms.empty()) largest = std::max(largest, wall.fix->contact_stiffness());
  for (const double k : pair_k) largest = std::max(largest, 2.0 * k);
  double global = 0.0;
  MPI_Allreduce(&largest, &global, 1, MPI_DOUBLE, MPI_MAX, world);
  if (!(global > 0.0)) return blocks;    // no contact
  int exponent;
  std::frexp(global, &exponent);
  const double unit = std::ldexp(1.0, exponent - 40);
  auto rounded = [unit](double value) { return std::nearbyint(value / unit) * unit; };

  memory->create(contact_scratch, std::max(atom->nmax, 1), 7, "dem/shell:contact");
  for (int i = 0; i < nall; i++) std::fill(contact_scratch[i], contact_scratch[i] + 7, 0.0);
  auto add = [&](int i, double k, const double *t) {
    double *s = contact_scratch[i];
    s[0] += rounded(k * t[0] * t[0]);
    s[1] += rounded(k * t[1] * t[1]);
    s[2] += rounded(k * t[2] * t[2]);
    s[3] += rounded(k * t[0] * t[1]);
    s[4] += rounded(k * t[0] * t[2]);
    s[5] += rounded(k * t[1] * t[2]);
  };
  // the pairs in contact (within the cutoff plus the skin; not excluded)
  struct PairContact {
    int i, j;
    double k, gamma, t[3];
  };
  std::vector<PairContact> pairs;
  // on the second atom too, unless the list is full (dem/shell/contact: each atom meets
  // each of its pairs itself) or the second is a ghost without newton
  const bool full_list = utils::strmatch(force->pair_style, "^dem/shell/contact$");
  auto to_second = [&](int j) { return !full_list && (j < nlocal || force->newton_pair); };
  if (!pair_k.empty()) {
    NeighList *list = pair->list;
    const int *type = atom->type;
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      const int *neighbours = list->firstneigh[i];
      for (int jj = 0; jj < list->numneigh[i]; jj++) {
        const int j = neighbours[jj] & NEIGHMASK;
        if (force->special_lj[(neighbours[jj] >> SBBITS) & 3] == 0.0) continue;
        const int ij = type[i] * (ntypes + 1) + type[j];
        if (!(pair_k[ij] > 0.0)) continue;
        const double r[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
        const double len = norm3(r);
        if (!(len < pair_cut[ij] + neighbor->skin) || !(len > 0.0)) continue;
        pairs.push_back({i, j, pair_k[ij], pair_gamma[ij], {r[0] / len, r[1] / len, r[2] / len}});
      }
    }
  }
  for (const auto &wall : walls)
    for (const int i : wall.atoms) add(i, wall.fix->contact_stiffness(), wall.fix->plane_normal());
  for (const auto &c : pairs) {
    add(c.i, 2.0 * c.k, c.t);
    if (to_second(c.j)) add(c.j, 2.0 * c.k, c.t);
  }

  /* the contacts' dashpots over mass per atom: the wall's 2 zeta sqrt(k m), the pair's
     gamma on both atoms (bounded as the stiffness), rounded as the stiffness is to 2^-40
     of the largest, so that their sums are exact */
  const double *rmass = atom->rmass;
  auto wall_dashpot = [&](const Wall &wall, int i) {
    return 2.0 * wall.fix->contact_damping() * std::sqrt(wall.fix->contact_stiffness() / rmass[i]);
  };
  double local_dashpot = 0.0, global_dashpot = 0.0;
  for (const auto &wall : walls)
    for (const int i : wall.atoms) local_dashpot = std::max(local_dashpot, wall_dashpot(wall, i));
  for (const auto &c : pairs)
    local_dashpot = std::max({local_dashpot, 2.0 * c.gamma / rmass[c.i], 2.0 * c.gamma / rmass[c.j]});
  MPI_Allreduce(&local_dashpot, &global_dashpot, 1, MPI_DOUBLE, MPI_MAX, world);
  int dash_exponent = 0;
  std::frexp(global_dashpot, &dash_exponent);
  const double dash_unit = std::ldexp(1.0, dash_exponent - 40);
  auto dash = [&](int i, double value) {
    if (global_dashpot > 0.0) contact_scratch[i][6] += std::nearbyint(value / dash_unit) * dash_unit;
  };
  for (const auto &wall : walls)
    for (const int i : wall.atoms) dash(i, wall_dashpot(wall, i));
  for (const auto &c : pairs) {
    dash(c.i, 2.0 * c.gamma / rmass[c.i]);
    if (to_second(c.j)) dash(c.j, 2.0 * c.gamma / rmass[c.j]);
  }
  if (!pair_k.empty() && force->newton_pair && !full_list) comm->reverse_comm(this, 7);
  std::vector<double> dashpot(nlocal);
  for (int i = 0; i < nlocal; i++) dashpot[i] = contact_scratch[i][6];

  double largest_dashpot = 0.0;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) largest_dashpot = std::max(largest_dashpot, dashpot[i]);
  MPI_Allreduce(&largest_dashpot, &found.contact_dashpot, 1, MPI_DOUBLE, MPI_MAX, world);

  for (int i = 0; i < nlocal; i++) {
    const double *s = contact_scratch[i];
    if (!(mask[i] & groupbit)) continue;
    if (s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0) continue;
    ContactBlock block{i, {}};
    std::copy(s, s + 6, block.k);
    blocks.push_back(block);
  }
  memory->destroy(contact_scratch);
  bigint mine = static_cast<bigint>(blocks.size());
  MPI_Allreduce(&mine, &found.contacts, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return blocks;
}

/* ---------------------------------------------------------------------- */

int BondDEMShell::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < 7; c++) buf[m++] = contact_scratch[i][c];
  return m;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int c = 0; c < 7; c++) contact_scratch[list[i]][c] += buf[m++];
}

/* ----------------------------------------------------------------------
   printed at setup; a time step above the estimate stops the run (timestep_limit error)
   or warns
------------------------------------------------------------------------- */

void BondDEMShell::report_timestep()
{
  report_pending = false;
  if (force->newton_bond) {
    if (comm->me == 0)
      utils::logmesg(lmp, "  dem/shell: no critical time step estimate with newton_bond on "
                          "(it needs every bond of each atom on the atom's rank)\n");
    return;
  }
  if (!(critical_dt > 0.0)) return;
  if (comm->me == 0)
    utils::logmesg(lmp,
                   "  dem/shell: estimated critical time step {:.6g} (largest frequency by "
                   "Lanczos, {} iterations{}, {} atoms in contact{}; {:.3g} s), Gershgorin bound "
                   "{:.6g}; time step {:.6g} ({:.3g} of the estimate)\n",
                   critical_dt, estimate.iterations, estimate.converged ? "" : ", not converged",
                   estimate.contacts,
                   estimate.damping > 0.0
                       ? fmt::format(", dashpots' damping ratio up to {:.3g}", estimate.damping)
                       : std::string(),
                   estimate.seconds, gershgorin_dt, update->dt, update->dt / critical_dt);
  if (!estimate.converged && comm->me == 0)
    error->warning(FLERR,
                   "bond_style dem/shell: the Lanczos estimate of the largest frequency did not "
                   "converge in {} iterations (residual {:.3g} of it): the estimate of the "
                   "critical time step may be too large",
                   estimate.iterations, estimate.residual);
  if (update->whichflag != 1 || !(update->dt > critical_dt)) return;
  const std::string message = fmt::format(
      "Time step {} exceeds the estimated critical time step {} of bond_style dem/shell "
      "({:.3g} times it; its Gershgorin bound is {}): the run is likely to be unstable",
      update->dt, critical_dt, update->dt / critical_dt, gershgorin_dt);
  if (!timestep_warn)
    error->all(FLERR, message + "; reduce the time step (fix dem/shell/timestep sets it from "
                                "the estimate), or add 'timestep_limit warn' to bond_style "
                                "dem/shell to run anyway");
  if (comm->me == 0) error->warning(FLERR, message);
}
