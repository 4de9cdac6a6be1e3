/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell, the consistent cell coupling (bond_coeff ... cells consistent):
   a quadrilateral cell between two opposite links integrates its membrane strain
   linearly across its width, as a linear element does, instead of lumping each half on
   the nearer link. A cell of width W between links of strains e0 and e1 then stores
   (1/2) E' h W d (e0^2 + e0 e1 + e1^2)/3 instead of (1/2) E' h W d (e0^2 + e1^2)/2: a
   coupling U = -(c/2) d (e0 - e1)^2 with c = E' h W / 6 (E' = E/(1 - nu^2) with the
   Poisson coupling, E without; d the mean of the links' reference lengths), whose force
   on each link is axial, -c (d / d0) (e_self - e_partner). Uniform states keep the
   lumped forces, linear strain fields across a section are integrated exactly, and a
   free edge's strip needs no offset. Each bond finds the links opposite it in its cells
   once, from the bond graph (the 4-cycles through it), and keeps them in its history;
   every step it evaluates its partners' strains from their atoms (ghosts within the
   cell's diagonal) and adds the coupling's force along itself. See doc/bond_dem_shell.md.
------------------------------------------------------------------------- */

#include "bond_dem_shell.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_dem_shell_history.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

using namespace LAMMPS_NS;
using namespace DEMShell;

namespace {
// the strain of the link between atoms i and j (in either order: the vector from the
// lower ID), against its reference length d0
double link_strain(double **x, const tagint *tag, int i, int j, double d0)
{
  if (tag[i] > tag[j]) std::swap(i, j);
  const double r[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
  return (norm3(r) - d0) / d0;
}

// the reference length of the link between atoms i and j, as capture_reference takes it
double link_length(double **x, const tagint *tag, int i, int j)
{
  if (tag[i] > tag[j]) std::swap(i, j);
  const double r[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
  return norm3(r);
}
}    // namespace

/* ----------------------------------------------------------------------
   the atom index of partner ID `partner` nearest atom i (a ghost image may stand for it)
------------------------------------------------------------------------- */

int BondDEMShell::cell_atom(int i, tagint partner, tagint a, tagint b)
{
  const int j = atom->map(partner);
  if (j < 0)
    error->one(FLERR,
               "bond_style dem/shell cells consistent: atom {} of a cell beside the bond "
               "{}-{} is not within this rank's ghost atoms; raise 'comm_modify cutoff' to "
               "at least the longest cell diagonal",
               partner, a, b);
  return domain->closest_image(i, j);
}

/* ----------------------------------------------------------------------
   collective, in a step that built the lists: the cells of every bond of a consistent
   type that has not looked for them, from the bond graph. Each local atom's acting
   bonds (partner ID and type) go to its ghost images; a cell beside the bond a-b is a
   4-cycle a-b-l-k (k bonded to a, l to b, k to l). A bond in more than two cells (a
   junction of several parts) keeps the lumped strips.
------------------------------------------------------------------------- */

void BondDEMShell::find_cell_partners()
{
  int **bondlist = neighbor->bondlist;
  auto searching = [&](int p) {
    const int type = bondlist[order.bonds[p].n][2];
    return type > 0 && cell_consistent[type] && history->row(p)[cell_slot + CELL_SEARCHED] == 0.0;
  };
  int local = 0;
  for (int p = 0; p < order.size() && !local; p++) local = searching(p);
  int any = 0;
  MPI_Allreduce(&local, &any, 1, MPI_INT, MPI_MAX, world);
  if (!any) return;

  // each atom's acting bonds: partner ID and type, as doubles (pairs; 0 ends the list)
  const int nbond_max = atom->bond_per_atom, ncols = 2 * nbond_max;
  double **links = nullptr;
  memory->create(links, std::max(atom->nmax, 1), ncols, "bond:cell_links");
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  for (int i = 0; i < nall; i++) std::fill(links[i], links[i] + ncols, 0.0);
  for (int i = 0; i < nlocal; i++)
    for (int m = 0, n = 0; m < atom->num_bond[i]; m++)
      if (atom->bond_type[i][m] > 0) {
        links[i][2 * n] = static_cast<double>(atom->bond_atom[i][m]);
        links[i][2 * n++ + 1] = atom->bond_type[i][m];
      }
  comm->forward_comm_array(ncols, links);

  double **x = atom->x;
  const tagint *tag = atom->tag;
  auto stiffness = [&](int type) {
    const double E = poisson_fix ? youngs[type] / (1.0 - poisson[type] * poisson[type]) : youngs[type];
    return E * thickness[type];
  };
  bigint junctions_local = 0;
  for (int p = 0; p < order.size(); p++) {
    if (!searching(p)) continue;
    const auto &[n, a, b] = order.bonds[p];
    const int type = bondlist[n][2];
    // candidates k next to a and l next to b with k bonded to l (k != b, l != a, k != l)
    struct Cell {
      tagint k, l;
      int type;
    };
    std::vector<Cell> cells;
    for (int m = 0; m < nbond_max && links[a][2 * m] != 0.0; m++) {
      const tagint k = static_cast<tagint>(links[a][2 * m]);
      if (k == tag[b]) continue;
      const int ik = cell_atom(a, k, tag[a], tag[b]);
      for (int q = 0; q < nbond_max && links[b][2 * q] != 0.0; q++) {
        const tagint l = static_cast<tagint>(links[b][2 * q]);
        if (l == tag[a] || l == k) continue;
        for (int r = 0; r < nbond_max && links[ik][2 * r] != 0.0; r++)
          if (static_cast<tagint>(links[ik][2 * r]) == l)
            cells.push_back({k, l, static_cast<int>(links[ik][2 * r + 1])});
      }
    }
    if (drilling[type] < 1.0) {
      // the cells take over the strip's in-plane bending only where they cover the strip
      size_t consistent_cells = 0;
      for (const Cell &cell : cells) consistent_cells += cell_consistent[cell.type] != 0;
      if (cells.empty() || cells.size() > 2 || consistent_cells != cells.size())
        error->one(FLERR,
                   "bond_coeff dem/shell {} drilling {}: bond {}-{} lies in {} cell(s), {} of "
                   "them of types with 'cells consistent'; the cells carry its strip's in-plane "
                   "bending only when it lies in one or two cells, all consistent: give it a type "
                   "with drilling 1",
                   type, drilling[type], tag[a], tag[b], cells.size(), consistent_cells);
    }
    double *row = history->row(p) + cell_slot;
    row[CELL_SEARCHED] = 1.0;
    if (cells.size() > 2) {
      if (a < atom->nlocal) junctions_local++;    // counted once, by its first atom's owner
      continue;
    }
    // in ID order, so that the sides are the same on every rank that holds the bond
    std::sort(cells.begin(), cells.end(),
              [](const Cell &u, const Cell &v) { return std::make_pair(u.k, u.l) < std::make_pair(v.k, v.l); });
    for (size_t s = 0; s < cells.size(); s++) {
      const Cell &cell = cells[s];
      if (!cell_consistent[cell.type]) continue;
      const int ik = cell_atom(a, cell.k, tag[a], tag[b]), il = cell_atom(b, cell.l, tag[a], tag[b]);
      const double cell_width = 0.5 * (link_length(x, tag, a, ik) + link_length(x, tag, b, il));
      double *side = row + CELL_SIDES + CELL_SIDE_VALUES * s;
      side[CELL_K] = static_cast<double>(cell.k);
      side[CELL_L] = static_cast<double>(cell.l);
      side[CELL_D0] = link_length(x, tag, ik, il);
      side[CELL_C] = 0.5 * (stiffness(type) + stiffness(cell.type)) * cell_width / 6.0;
    }
  }
  memory->destroy(links);
  bigint junctions = 0;
  MPI_Allreduce(&junctions_local, &junctions, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (junctions > 0 && comm->me == 0)
    error->warning(FLERR,
                   "bond_style dem/shell cells consistent: {} bond(s) lie in more than two "
                   "cells (junctions) and keep the lumped strips",
                   junctions);
  map_cells();
}

/* ----------------------------------------------------------------------
   after a neighbour-list build: each bond's cell partners' atom indices (local images
   nearest its own atoms) and, where the partner link is a bond of this rank's list with
   the same reference length, its evaluation position (its strain is then taken from
   there, the same number)
------------------------------------------------------------------------- */

void BondDEMShell::map_cells()
{
  cell_atoms.assign(static_cast<size_t>(order.size()) * 2 * CELL_MAX_SIDES, -1);
  cell_partners.assign(static_cast<size_t>(order.size()) * CELL_MAX_SIDES, -1);
  const tagint *tag = atom->tag;
  std::unordered_map<tagint, std::vector<int>> positions_of;    // by the lower atom ID
  for (int p = 0; p < order.size(); p++) positions_of[tag[order.bonds[p].a]].push_back(p);
  auto position = [&](tagint first, tagint second) {
    const auto found = positions_of.find(std::min(first, second));
    if (found == positions_of.end()) return -1;
    for (const int q : found->second)
      if (tag[order.bonds[q].b] == std::max(first, second)) return q;
    return -1;
  };
  for (int p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order.bonds[p];
    const double *row = history->row(p) + cell_slot;
    if (row[CELL_SEARCHED] == 0.0) continue;
    for (int s = 0; s < CELL_MAX_SIDES; s++) {
      const double *side = row + CELL_SIDES + CELL_SIDE_VALUES * s;
      if (side[CELL_K] == 0.0) continue;
      int *atoms = &cell_atoms[(2 * static_cast<size_t>(p) + s) * 2];
      const tagint k = static_cast<tagint>(side[CELL_K]), l = static_cast<tagint>(side[CELL_L]);
      atoms[0] = cell_atom(a, k, tag[a], tag[b]);
      atoms[1] = cell_atom(b, l, tag[a], tag[b]);
      const int q = position(k, l);
      if (q >= 0 && history->row(q)[REF_D0] == side[CELL_D0])
        cell_partners[static_cast<size_t>(p) * CELL_MAX_SIDES + s] = q;
    }
  }
}

/* ----------------------------------------------------------------------
   the coupling's axial force on every bond that has cell partners, and its energy
   (each bond half of its cells') and virial
------------------------------------------------------------------------- */

void BondDEMShell::couple_cells()
{
  double **x = atom->x, **f = atom->f;
  const tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nlocal = atom->nlocal;
  // every bond's length and strain once (its partners in this rank's list read it here)
  cell_strains.resize(2 * static_cast<size_t>(order.size()));
  for (int p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order.bonds[p];
    const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    const double d0 = history->row(p)[REF_D0];
    cell_strains[2 * p] = norm3(r);
    cell_strains[2 * p + 1] = (cell_strains[2 * p] - d0) / d0;
  }
  for (int p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order.bonds[p];
    if (bondlist[n][2] <= 0) continue;
    const double *ref = history->row(p);
    const double *row = ref + cell_slot;
    if (row[CELL_SEARCHED] == 0.0) continue;
    const double d0 = ref[REF_D0];
    const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    const double len = cell_strains[2 * p], strain = cell_strains[2 * p + 1];
    double axial = 0.0, energy = 0.0;
    for (int s = 0; s < CELL_MAX_SIDES; s++) {
      const double *side = row + CELL_SIDES + CELL_SIDE_VALUES * s;
      if (side[CELL_K] == 0.0) continue;
      const int q = cell_partners[static_cast<size_t>(p) * CELL_MAX_SIDES + s];
      const int *atoms = &cell_atoms[(2 * static_cast<size_t>(p) + s) * 2];
      const double partner =
          q >= 0 ? cell_strains[2 * q + 1] : link_strain(x, tag, atoms[0], atoms[1], side[CELL_D0]);
      const double jump = strain - partner;
      const double mean_d0 = 0.5 * (d0 + side[CELL_D0]);
      axial -= side[CELL_C] * mean_d0 / d0 * jump;
      energy -= 0.25 * side[CELL_C] * mean_d0 * jump * jump;
    }
    // the force on b (tension pulls it towards a)
    const double fb[3] = {-axial * r[0] / len, -axial * r[1] / len, -axial * r[2] / len};
    for (int k = 0; k < 3; k++) {
      if (a < nlocal) f[a][k] -= fb[k];
      if (b < nlocal) f[b][k] += fb[k];
    }
    if (evflag) ev_tally_xyz(a, b, nlocal, 0, energy, -fb[0], -fb[1], -fb[2], -r[0], -r[1], -r[2]);
  }
}
