/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix DEMSHELL_HISTORY_SYNC, the per-bond history store, see fix_dem_shell_history.h.
------------------------------------------------------------------------- */

#include "fix_dem_shell_history.h"

#include "atom.h"
#include "dem_shell_fracture.h"
#include "error.h"
#include "modify.h"
#include "neighbor.h"

#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
// the fix property/atom whose per-atom array d2_demshell_history holds the slots
constexpr char STORE_ID[] = "DEMSHELL_HISTORY";
constexpr char STORE_ARRAY[] = "demshell_history";
}    // namespace

/* ---------------------------------------------------------------------- */

FixDEMShellHistory::FixDEMShellHistory(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), nhistory(0), store_index(-1), fracture(nullptr), mapped(false),
    dirty(false), mapped_ncalls(-1), mapped_nmax(-1), mapped_nbondlist(-1), mapped_array(nullptr)
{
  if (narg != 3)
    error->all(FLERR, "fix DEMSHELL_HISTORY_SYNC is internal to bond_style dem/shell");
  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 2;
  global_freq = 1;
  extscalar = 1;
  extvector = 1;
}

/* ---------------------------------------------------------------------- */

int FixDEMShellHistory::setmask()
{
  // LAMMPS rebuilds neighbor lists on every step that writes a restart file, so
  // pre_exchange also covers restart output during a run
  return PRE_EXCHANGE | MIN_PRE_EXCHANGE;
}

/* ----------------------------------------------------------------------
   energy the bonds that broke took away: the work on their normal and bending springs
   (their elastic energy when elastic) and the energy of their other springs
------------------------------------------------------------------------- */

double FixDEMShellHistory::compute_scalar()
{
  return fracture ? fracture->energy() : 0.0;
}

/* ----------------------------------------------------------------------
   1: the energy the broken bonds took away (the scalar); 2: the work the intact bonds'
   plastic laws have dissipated, as of their last evaluation
------------------------------------------------------------------------- */

double FixDEMShellHistory::compute_vector(int n)
{
  if (n == 0) return compute_scalar();
  return dissipated_work ? dissipated_work() : 0.0;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistory::configure(int nhistory_)
{
  nhistory = nhistory_;
  const int ncols = atom->bond_per_atom * slot_size();
  if (!modify->get_fix_by_id(STORE_ID))
    modify->add_fix(
        fmt::format("{} all property/atom d2_{} {} writedata no", STORE_ID, STORE_ARRAY, ncols));
  int flag, cols;
  store_index = atom->find_custom(STORE_ARRAY, flag, cols);
  if (store_index < 0 || flag != 1 || cols != ncols)
    error->all(FLERR,
               "bond_style dem/shell: history store holds {} values per atom, expected {} "
               "({} bonds per atom x ({} + the partner's ID)); bonds per atom and the laws' "
               "history size cannot change after the first run",
               cols, ncols, atom->bond_per_atom, nhistory);
  mapped_ncalls = -1;
}

/* ---------------------------------------------------------------------- */

bool FixDEMShellHistory::stale() const
{
  // the mapping holds pointers into per-atom arrays, which move when they grow
  return neighbor->ncalls != mapped_ncalls || atom->nmax != mapped_nmax ||
      atom->darray[store_index] != mapped_array || neighbor->nbondlist != mapped_nbondlist;
}

/* ---------------------------------------------------------------------- */

double *FixDEMShellHistory::slot(int i, int m)
{
  return &atom->darray[store_index][i][m * slot_size()];
}

/* ---------------------------------------------------------------------- */

double *FixDEMShellHistory::find_slot(int i, tagint partner)
{
  const int num = atom->num_bond[i];
  const tagint *partners = atom->bond_atom[i];
  for (int m = 0; m < num; m++)
    if (partners[m] == partner) return &atom->darray[store_index][i][m * slot_size()];
  return nullptr;
}

/* ----------------------------------------------------------------------
   local atom i's slots back in the order of its bond list. Slot m belongs to bond m of
   the list and records its partner's ID; commands that edit the lists (delete_bonds
   remove, create_bonds, fixes that break or create bonds) move bonds without their
   history. A slot is found by its partner's ID; a bond without one is new and gets an
   empty slot (its reference is taken when it is first evaluated), and slots of bonds no
   longer listed are cleared. A bond removed and created again between two
   neighbour-list builds keeps its history
------------------------------------------------------------------------- */

void FixDEMShellHistory::reconcile_slots(int i)
{
  const int num = atom->num_bond[i], size = slot_size();
  const tagint *partners = atom->bond_atom[i];
  double *slots = atom->darray[store_index][i];
  auto partner_of = [&](int k) { return static_cast<tagint>(slots[k * size + nhistory]); };
  bool in_place = true;
  for (int m = 0; m < num && in_place; m++) in_place = partner_of(m) == partners[m];
  if (in_place) return;

  const int capacity = atom->bond_per_atom;
  std::vector<double> arranged(static_cast<size_t>(capacity) * size, 0.0);
  for (int m = 0; m < num; m++) {
    double *slot = &arranged[static_cast<size_t>(m) * size];
    for (int k = 0; k < capacity; k++)
      if (partner_of(k) == partners[m]) {
        std::copy(slots + k * size, slots + (k + 1) * size, slot);
        break;
      }
    slot[nhistory] = static_cast<double>(partners[m]);
  }
  std::copy(arranged.begin(), arranged.end(), slots);
}

/* ----------------------------------------------------------------------
   with newton_bond off a bond whose atoms are both local has two slots on this rank,
   which write_back keeps identical
------------------------------------------------------------------------- */

void FixDEMShellHistory::map(const std::vector<DEMShell::BondEntry> &order)
{
  // the rows were written back before the atoms moved; the old slots may be gone
  if (mapped && dirty)
    error->one(FLERR, "bond_style dem/shell: per-bond history was not written back before the "
                      "neighbor lists were rebuilt");
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  for (int i = 0; i < nlocal; i++) reconcile_slots(i);
  const size_t nrows = order.size();
  rows.resize(nrows * nhistory);
  slot_first.resize(nrows);
  slot_second.resize(nrows);
  for (size_t p = 0; p < nrows; p++) {
    const auto &[n, i1, i2] = order[p];
    double *h1 = (i1 < nlocal) ? find_slot(i1, tag[i2]) : nullptr;
    double *h2 = (i2 < nlocal) ? find_slot(i2, tag[i1]) : nullptr;
    if (!h1) std::swap(h1, h2);
    if (!h1)
      error->one(FLERR, "bond_style dem/shell: bond {}-{} has no history slot on this rank",
                 tag[i1], tag[i2]);
    std::memcpy(&rows[p * nhistory], h1, sizeof(double) * nhistory);
    slot_first[p] = h1;
    slot_second[p] = h2;
  }
  mapped = true;
  dirty = false;
  mapped_ncalls = neighbor->ncalls;
  mapped_nmax = atom->nmax;
  mapped_array = atom->darray[store_index];
  mapped_nbondlist = neighbor->nbondlist;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistory::write_back()
{
  if (!mapped || !dirty) return;
  const size_t nrows = slot_first.size();
  const size_t bytes = sizeof(double) * nhistory;
  for (size_t p = 0; p < nrows; p++) {
    const double *src = &rows[p * nhistory];
    std::memcpy(slot_first[p], src, bytes);
    if (slot_second[p]) std::memcpy(slot_second[p], src, bytes);
  }
  dirty = false;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistory::release()
{
  write_back();
  mapped = false;
  mapped_ncalls = -1;
}

/* ---------------------------------------------------------------------- */

void FixDEMShellHistory::remove_bond(int i, int m)
{
  int *num = atom->num_bond;
  int **type = atom->bond_type;
  tagint **partners = atom->bond_atom;
  const int last = num[i] - 1, size = slot_size();
  double *slots = atom->darray[store_index][i];
  if (m != last) {
    type[i][m] = type[i][last];
    partners[i][m] = partners[i][last];
    std::memcpy(slots + m * size, slots + last * size, sizeof(double) * size);
  }
  slots[last * size + nhistory] = 0.0;    // free
  num[i] = last;
}

/* ----------------------------------------------------------------------
   before atoms migrate: the slots up to date, and the bonds broken in earlier steps out
   of the atoms' lists
------------------------------------------------------------------------- */

void FixDEMShellHistory::before_exchange()
{
  write_back();
  if (fracture) fracture->remove_broken(*this);
}

void FixDEMShellHistory::setup_pre_exchange()
{
  before_exchange();
}

void FixDEMShellHistory::pre_exchange()
{
  before_exchange();
}

void FixDEMShellHistory::min_pre_exchange()
{
  before_exchange();
}

/* ----------------------------------------------------------------------
   between runs atoms may be created, deleted or reordered: write back and forget the
   mapping, which the next run rebuilds; write_restart and write_data after the run see
   the broken bonds gone (neither calls setup_pre_exchange)
------------------------------------------------------------------------- */

void FixDEMShellHistory::post_run()
{
  release();
  if (fracture) fracture->remove_broken(*this);
}

/* ---------------------------------------------------------------------- */

double FixDEMShellHistory::memory_usage()
{
  return (double) rows.capacity() * sizeof(double) +
      (double) (slot_first.capacity() + slot_second.capacity()) * sizeof(double *);
}
