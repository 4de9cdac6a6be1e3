/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell, see doc/bond_dem_shell.md and dem_shell_kernel.h.
------------------------------------------------------------------------- */

#include "bond_dem_shell.h"

#include "atom.h"
#include "citeme.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_dem_shell_history.h"
#include "fix_dem_shell_poisson.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace DEMShell;

// LAMMPS' BPM fix update/special/bonds (no header in installed trees): its member that
// takes a broken pair out of the special lists at the next exchange, so that pair styles
// act between the two particles from then on
namespace LAMMPS_NS {
class FixUpdateSpecialBonds : public Fix {
 public:
  void add_broken_bond(int, int);
};
}    // namespace LAMMPS_NS

namespace {
const char cite_dem_shell[] =
    "bond_style dem/shell: doi not assigned\n\n"
    "@Article{Goto2018,\n"
    " author = {Goto, Y. and Arai, M. and Nagata, T.},\n"
    " title = {A formulation for impact collapse analyses based on the distinct element\n"
    "          method and its application},\n"
    " institution = {Nagoya University},\n"
    " year = {2018}\n"
    "}\n\n";

constexpr int NEXTRA = 13;
constexpr char STORE_ID[] = "DEMSHELL_HISTORY";

// rotary inertia that fix nve/bpm/sphere integrates with
inline double sphere_inertia(double mass, double radius)
{
  return 0.4 * mass * radius * radius;
}
}    // namespace

/* ---------------------------------------------------------------------- */

BondDEMShell::BondDEMShell(LAMMPS *_lmp) :
    Bond(_lmp), youngs(nullptr), poisson(nullptr), thickness(nullptr), width(nullptr),
    zeta(nullptr), section(nullptr), plasticity(nullptr), r0_max(nullptr),
    frame_normal(nullptr), normal_name("normal"), contact_after_break(false),
    update_special(nullptr), nan_guard(true), nonfinite_seen(false), critical_dt(0.0),
    estimate_pending(false), normal_index(-1), id_store(STORE_ID), store_index(-1),
    nhistory(NREF), history_mapped(false), history_dirty(false), history_sync(nullptr),
    fracture_energy_local(0.0), removed_energy_local(0.0), removed_energy_total(0.0),
    poisson_fix(nullptr), kin_mask(0), sum_mask(0), mapped_ncalls(-1), mapped_nmax(-1),
    mapped_array(nullptr), mapped_nbondlist(-1)
{
  partial_flag = 1;
  writedata = 1;
  single_extra = NEXTRA;
  svector = new double[NEXTRA];
}

/* ---------------------------------------------------------------------- */

BondDEMShell::~BondDEMShell()
{
  // another bond style replaces this one: its internal fix must not call back
  if (modify && history_sync && modify->get_fix_by_id(id_store + "_SYNC") == history_sync)
    modify->delete_fix(id_store + "_SYNC");
  delete[] svector;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(youngs);
    memory->destroy(poisson);
    memory->destroy(thickness);
    memory->destroy(width);
    memory->destroy(zeta);
    memory->destroy(r0_max);
    memory->destroy(frame_normal);
    memory->sfree(section);
    memory->sfree(plasticity);
  }
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(setflag, np1, "bond:setflag");
  memory->create(youngs, np1, "bond:youngs");
  memory->create(poisson, np1, "bond:poisson");
  memory->create(thickness, np1, "bond:thickness");
  memory->create(width, np1, "bond:width");
  memory->create(zeta, np1, "bond:zeta");
  memory->create(r0_max, np1, "bond:r0_max");
  memory->create(frame_normal, np1, 3, "bond:frame_normal");
  section = (Section *) memory->smalloc(np1 * sizeof(Section), "bond:section");
  plasticity = (Plasticity *) memory->smalloc(np1 * sizeof(Plasticity), "bond:plasticity");
  for (int i = 0; i < np1; i++) {
    setflag[i] = 0;
    r0_max[i] = 0.0;
    frame_normal[i][0] = frame_normal[i][1] = frame_normal[i][2] = 0.0;
    plasticity[i] = Plasticity{};
  }
}

/* ----------------------------------------------------------------------
   bond_style dem/shell [normals NAME] [contact yes|no] [nanguard yes|no]
------------------------------------------------------------------------- */

void BondDEMShell::settings(int narg, char **arg)
{
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "normals") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_style dem/shell normals", error);
      normal_name = arg[iarg + 1];
      if (utils::strmatch(normal_name, "^d2_")) normal_name = normal_name.substr(3);
      iarg += 2;
    } else if (strcmp(arg[iarg], "nanguard") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_style dem/shell nanguard", error);
      nan_guard = utils::logical(FLERR, arg[iarg + 1], false, lmp) == 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "contact") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_style dem/shell contact", error);
      contact_after_break = utils::logical(FLERR, arg[iarg + 1], false, lmp) == 1;
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Unknown bond_style dem/shell keyword '{}': expected 'normals', 'contact' or "
                 "'nanguard'",
                 arg[iarg]);
    }
  }
  // as early as possible, so that thermo_style can name its fracture energy before a run
  if (domain->box_exist) attach_history_sync();
}

/* ----------------------------------------------------------------------
   the internal fix that writes the dense history back (and counts fracture energy)
------------------------------------------------------------------------- */

void BondDEMShell::attach_history_sync()
{
  const std::string id_sync = id_store + "_SYNC";
  history_sync = dynamic_cast<FixDEMShellHistorySync *>(modify->get_fix_by_id(id_sync));
  if (!history_sync)
    history_sync = dynamic_cast<FixDEMShellHistorySync *>(
        modify->add_fix(id_sync + " all DEMSHELL_HISTORY_SYNC"));
  history_sync->bond = this;
}

/* ----------------------------------------------------------------------
   bond_coeff T E nu h width [damping zeta] [plastic perfect yield|strain V]
              [plastic ludwik sigma_y K n] [layers N] [fracture eps_f|no]
              [normal nx ny nz]
------------------------------------------------------------------------- */

void BondDEMShell::coeff(int narg, char **arg)
{
  if (narg < 5)
    error->all(FLERR,
               "bond_coeff dem/shell needs 'type E nu h width [damping zeta]', got {} "
               "argument(s)",
               narg);
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);

  const double E = utils::numeric(FLERR, arg[1], false, lmp);
  const double nu = utils::numeric(FLERR, arg[2], false, lmp);
  const double h = utils::numeric(FLERR, arg[3], false, lmp);
  const double db = utils::numeric(FLERR, arg[4], false, lmp);
  double damping = 0.0;
  double fixed_normal[3] = {0.0, 0.0, 0.0};    // zero: from the atoms' normals

  if (!(E > 0.0) || !std::isfinite(E))
    error->all(FLERR, "bond_coeff dem/shell: Young's modulus E = {} must be finite and > 0", E);
  if (!(nu > -1.0 && nu < 0.5))
    error->all(FLERR, "bond_coeff dem/shell: Poisson ratio nu = {} must lie in (-1, 0.5)", nu);
  if (!(h > 0.0) || !std::isfinite(h))
    error->all(FLERR, "bond_coeff dem/shell: thickness h = {} must be finite and > 0", h);
  if (!(db > 0.0) || !std::isfinite(db))
    error->all(FLERR, "bond_coeff dem/shell: section width = {} must be finite and > 0", db);

  Plasticity pl{};
  pl.mode = ELASTIC;
  pl.nlayer = 9;
  bool fracture_given = false, layers_given = false;
  auto positive = [&](const char *what, const char *text) {
    const double v = utils::numeric(FLERR, text, false, lmp);
    if (!(v > 0.0) || !std::isfinite(v))
      error->all(FLERR, "bond_coeff dem/shell: {} = {} must be finite and > 0", what, text);
    return v;
  };

  int iarg = 5;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "damping") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_coeff dem/shell damping", error);
      damping = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(damping >= 0.0) || !std::isfinite(damping))
        error->all(FLERR,
                   "bond_coeff dem/shell: damping ratio = {} must be finite and >= 0 "
                   "(fraction of critical damping)",
                   damping);
      iarg += 2;
    } else if (key == "plastic") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_coeff dem/shell plastic", error);
      const std::string law = arg[iarg + 1];
      if (law == "perfect") {
        if (iarg + 3 >= narg)
          utils::missing_cmd_args(FLERR, "bond_coeff dem/shell plastic perfect stress|strain V",
                                  error);
        const std::string kind = arg[iarg + 2];
        if (kind == "stress")
          pl.sigma_y = positive("yield stress", arg[iarg + 3]);
        else if (kind == "strain")
          pl.sigma_y = E * positive("yield strain", arg[iarg + 3]);
        else
          error->all(FLERR,
                     "bond_coeff dem/shell plastic perfect: yield given as '{}', expected "
                     "'stress' or 'strain'",
                     kind);
        pl.mode = PERFECT;
        iarg += 4;
      } else if (law == "ludwik") {
        if (iarg + 4 >= narg)
          utils::missing_cmd_args(FLERR, "bond_coeff dem/shell plastic ludwik sigma_y K n", error);
        pl.sigma_y = positive("Ludwik yield stress sigma_y", arg[iarg + 2]);
        pl.K = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
        pl.n = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
        if (!(pl.K >= 0.0) || !std::isfinite(pl.K))
          error->all(FLERR,
                     "bond_coeff dem/shell: Ludwik hardening coefficient K = {} must be "
                     "finite and >= 0",
                     arg[iarg + 3]);
        if (!(pl.n > 0.0 && pl.n <= 1.0))
          error->all(FLERR,
                     "bond_coeff dem/shell: Ludwik hardening exponent n = {} must lie in (0, 1]",
                     arg[iarg + 4]);
        pl.mode = LUDWIK;
        iarg += 5;
      } else {
        error->all(FLERR,
                   "bond_coeff dem/shell: unknown plastic law '{}', expected 'perfect' or "
                   "'ludwik'",
                   law);
      }
    } else if (key == "layers") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_coeff dem/shell layers", error);
      pl.nlayer = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (pl.nlayer < 3 || pl.nlayer > MAX_LAYERS)
        error->all(FLERR,
                   "bond_coeff dem/shell: layers N = {} must lie in 3..{} (Gauss-Lobatto "
                   "points through the thickness; 3 integrate elastic bending exactly)",
                   pl.nlayer, MAX_LAYERS);
      layers_given = true;
      iarg += 2;
    } else if (key == "fracture") {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "bond_coeff dem/shell fracture", error);
      if (strcmp(arg[iarg + 1], "no") == 0)
        pl.eps_f = 0.0;
      else
        pl.eps_f = positive("fracture strain", arg[iarg + 1]);
      fracture_given = true;
      iarg += 2;
    } else if (key == "normal") {
      if (iarg + 3 >= narg)
        utils::missing_cmd_args(FLERR, "bond_coeff dem/shell normal nx ny nz", error);
      // utils::numeric refuses non-numbers and values out of range
      for (int k = 0; k < 3; k++)
        fixed_normal[k] = utils::numeric(FLERR, arg[iarg + 1 + k], false, lmp);
      const double len = norm3(fixed_normal);
      if (!(len > 0.0))
        error->all(FLERR,
                   "bond_coeff dem/shell: normal ({} {} {}) must be a non-zero vector (the "
                   "shell normal of this type's bonds)",
                   arg[iarg + 1], arg[iarg + 2], arg[iarg + 3]);
      for (double &c : fixed_normal) c /= len;
      iarg += 4;
    } else {
      error->all(FLERR,
                 "Unknown bond_coeff dem/shell keyword '{}': expected 'damping', 'plastic', "
                 "'layers', 'fracture' or 'normal'",
                 key);
    }
  }

  if (layers_given && pl.mode != LUDWIK)
    error->all(FLERR, "bond_coeff dem/shell: 'layers' applies to 'plastic ludwik' only");
  if (pl.mode != ELASTIC && !fracture_given)
    error->all(FLERR,
               "bond_coeff dem/shell: a plastic bond type needs 'fracture EPS_F' (fracture "
               "strain) or 'fracture no'");
  if (pl.mode != ELASTIC && pl.eps_f > 0.0 && pl.eps_f <= pl.sigma_y / E)
    error->all(FLERR,
               "bond_coeff dem/shell: fracture strain {} must exceed the yield strain {}",
               pl.eps_f, pl.sigma_y / E);
  if (pl.mode == LUDWIK) lobatto_rule(pl.nlayer, pl.zeta, pl.weight);

  for (int i = ilo; i <= ihi; i++) {
    youngs[i] = E;
    poisson[i] = nu;
    thickness[i] = h;
    width[i] = db;
    zeta[i] = damping;
    for (int k = 0; k < 3; k++) frame_normal[i][k] = fixed_normal[k];
    plasticity[i] = pl;
    update_section(i);
    setflag[i] = 1;
  }
}

/* ----------------------------------------------------------------------
   section constants of eqs. 2 and 4; in-plane bending of the link's own strip
   (E h db^3/12) completes the lattice: parallel normal springs at spacing db
   carry sum(db y_k^2) of the section, the strip term adds the missing db^3/12 each
------------------------------------------------------------------------- */

void BondDEMShell::update_section(int i)
{
  const double E = youngs[i], h = thickness[i], db = width[i];
  const double G = E / (2.0 * (1.0 + poisson[i]));
  Section &s = section[i];
  s.law.E = E;
  s.law.h = h;
  s.law.area = db * h;
  s.law.yield_curvature = 2.0 * plasticity[i].sigma_y / (E * h);
  s.nu = poisson[i];
  s.plane_stress = 1.0 / (1.0 - poisson[i] * poisson[i]);
  s.EA = E * db * h;
  s.GA2 = 2.0 * G * db * h;
  s.GJ = G * db * h * h * h / 6.0;
  s.EIb = E * db * h * h * h / 12.0;
  s.EIi = E * h * db * db * db / 12.0;
  s.law.inv_EA = 1.0 / s.EA;
  s.law.inv_EIb = 1.0 / s.EIb;
  s.zeta = zeta[i];
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::init_style()
{
  if (!atom->quat_flag || !atom->omega_flag || !atom->torque_flag || !atom->rmass_flag ||
      !atom->radius_flag)
    error->all(FLERR,
               "bond_style dem/shell requires atom_style bpm/sphere (per-atom quat, omega, "
               "torque, radius, rmass); atom_style is {}",
               atom->atom_style);
  if (!comm->ghost_velocity)
    error->all(FLERR,
               "bond_style dem/shell requires 'comm_modify vel yes' so that ghost atoms carry "
               "quaternions and spins");

  int flag, cols, ghost;
  normal_index = atom->find_custom_ghost(normal_name.c_str(), flag, cols, ghost);
  if (normal_index < 0 || flag != 1 || cols != 3)
    error->all(FLERR,
               "bond_style dem/shell requires per-atom shell normals 'd2_{0} 3': define "
               "'fix ID all property/atom d2_{0} 3 ghost yes' and read them with "
               "'read_data FILE fix ID NULL Normals'",
               normal_name);
  if (!ghost)
    error->all(FLERR,
               "bond_style dem/shell: per-atom normals 'd2_{}' must be communicated to ghost "
               "atoms: add 'ghost yes' to its fix property/atom",
               normal_name);

  if (atom->bond_per_atom < 1) error->all(FLERR, "bond_style dem/shell: the system has no bonds");

  // per-bond history kept per atom and bond slot by fix property/atom, which carries it
  // through migration, sorting and restart files; as long as the most demanding type needs
  nhistory = NREF;
  bool fracture = false;
  for (int t = 1; t <= atom->nbondtypes; t++) {
    nhistory = std::max(nhistory, history_size(plasticity[t].mode, plasticity[t].nlayer));
    fracture = fracture || plasticity[t].eps_f > 0.0;
  }
  if (fracture && force->newton_bond)
    error->all(FLERR,
               "bond_style dem/shell: bonds that may break need 'newton on off' (newton_bond "
               "off), so that every rank holding a bond breaks it");
  if (contact_after_break) {
    if (!fracture)
      error->all(FLERR, "bond_style dem/shell contact yes: no bond type has a fracture strain");
    if (force->newton_bond)
      error->all(FLERR, "bond_style dem/shell contact yes needs 'newton on off'");
    const std::string id_special = "DEMSHELL_UPDATE_SPECIAL_BONDS";
    update_special = modify->get_fix_by_id(id_special);
    if (!update_special)
      update_special = modify->add_fix(id_special + " all UPDATE_SPECIAL_BONDS");
  } else {
    update_special = nullptr;
  }

  const int ncols = atom->bond_per_atom * slot_size();
  if (!modify->get_fix_by_id(id_store))
    modify->add_fix(fmt::format("{} all property/atom d2_{} {} writedata no", id_store,
                                utils::lowercase(id_store), ncols));
  attach_history_sync();
  store_index = atom->find_custom(utils::lowercase(id_store).c_str(), flag, cols);
  if (store_index < 0 || flag != 1 || cols != ncols)
    error->all(FLERR,
               "bond_style dem/shell: history store holds {} values per atom, expected {} "
               "({} bonds per atom x ({} + the partner's ID)); bonds per atom and the plastic "
               "modes' history size cannot change after the first run",
               cols, ncols, atom->bond_per_atom, nhistory);

  const auto coupling = modify->get_fix_by_style("^dem/shell/poisson$");
  poisson_fix = coupling.empty() ? nullptr : dynamic_cast<FixDEMShellPoisson *>(coupling.front());

  if (lmp->citeme) lmp->citeme->add(cite_dem_shell);
  mapped_ncalls = -1;
  estimate_r0_max();
  estimate_pending = true;
}

/* ----------------------------------------------------------------------
   largest bond length per type from the current geometry and captured references
------------------------------------------------------------------------- */

void BondDEMShell::estimate_r0_max()
{
  const int nbt = atom->nbondtypes;
  std::vector<double> local(nbt + 1, 0.0), global(nbt + 1, 0.0);
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const int type = std::abs(atom->bond_type[i][m]);
      if (type == 0 || type > nbt) continue;
      const int j = atom->map(atom->bond_atom[i][m]);
      if (j < 0) continue;
      double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
      domain->minimum_image(FLERR, del[0], del[1], del[2]);
      local[type] = std::max(local[type], norm3(del));
    }
  }
  MPI_Allreduce(local.data(), global.data(), nbt + 1, MPI_DOUBLE, MPI_MAX, world);
  for (int t = 1; t <= nbt; t++) r0_max[t] = std::max(r0_max[t], global[t]);
}

/* ---------------------------------------------------------------------- */

double BondDEMShell::typical_normal_stiffness() const
{
  double k = 0.0;
  if (!allocated) return k;
  for (int t = 1; t <= atom->nbondtypes; t++)
    if (setflag[t] && r0_max[t] > 0.0) k = std::max(k, section[t].EA / r0_max[t]);
  return k;
}

/* ---------------------------------------------------------------------- */

double BondDEMShell::equilibrium_distance(int i)
{
  return r0_max ? r0_max[i] : 0.0;
}

/* ---------------------------------------------------------------------- */

double *BondDEMShell::find_slot(int i, tagint partner)
{
  const int num = atom->num_bond[i];
  const tagint *partners = atom->bond_atom[i];
  for (int m = 0; m < num; m++)
    if (partners[m] == partner) return &atom->darray[store_index][i][m * slot_size()];
  return nullptr;
}

/* ----------------------------------------------------------------------
   local atom i's history slots back in the order of its bond list. Slot m belongs to
   bond m of the list and records its partner's ID; commands that edit the lists
   (delete_bonds remove, create_bonds, fixes that break or create bonds) move bonds
   without their history. A slot is found by its partner's ID; a bond without one is
   new and gets an empty slot (its reference is taken when it is first evaluated), and
   slots of bonds no longer listed are cleared. A bond removed and created again
   between two neighbour-list builds keeps its history
------------------------------------------------------------------------- */

void BondDEMShell::reconcile_slots(int i)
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
   history rows of the bondlist entries, read from the per-atom slots into a dense array
   in evaluation order; with newton_bond off a bond whose atoms are both local has two
   slots on this rank, which write_back_history keeps identical
------------------------------------------------------------------------- */

void BondDEMShell::map_history()
{
  // the sync fix wrote the rows back before the atoms moved; the old slots may be gone
  if (history_mapped && history_dirty)
    error->one(FLERR, "bond_style dem/shell: per-bond history was not written back before the "
                      "neighbor lists were rebuilt (is fix {}_SYNC missing?)", id_store);
  const int nbondlist = neighbor->nbondlist;
  int **bondlist = neighbor->bondlist;
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  std::vector<BondEntry> by_mode[NMODES];
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    // the same arithmetic on every rank, whatever the order in the bond list
    if (tag[a] > tag[b]) std::swap(a, b);
    by_mode[plasticity[bondlist[n][2]].mode].push_back({n, a, b});
  }

  // evaluate bonds mode by mode in the order of their atom-ID pairs: each atom then sums
  // its bonds in the same order on every rank that owns it (newton_bond off holds all of
  // them), so results do not depend on the decomposition, bit for bit
  order.clear();
  for (int mode = 0; mode < NMODES; mode++) {
    auto &list = by_mode[mode];
    std::sort(list.begin(), list.end(), [&](const BondEntry &p, const BondEntry &q) {
      return std::make_pair(tag[p.a], tag[p.b]) < std::make_pair(tag[q.a], tag[q.b]);
    });
    mode_begin[mode] = static_cast<int>(order.size());
    order.insert(order.end(), list.begin(), list.end());
  }
  mode_begin[NMODES] = static_cast<int>(order.size());

  for (int i = 0; i < nlocal; i++) reconcile_slots(i);
  const size_t rows = order.size();
  dense.resize(rows * nhistory);
  slot_first.resize(rows);
  slot_second.resize(rows);
  for (size_t row = 0; row < rows; row++) {
    const auto &[n, i1, i2] = order[row];
    double *h1 = (i1 < nlocal) ? find_slot(i1, tag[i2]) : nullptr;
    double *h2 = (i2 < nlocal) ? find_slot(i2, tag[i1]) : nullptr;
    if (!h1) std::swap(h1, h2);
    if (!h1)
      error->one(FLERR, "bond_style dem/shell: bond {}-{} has no history slot on this rank",
                 tag[i1], tag[i2]);
    std::memcpy(&dense[row * nhistory], h1, sizeof(double) * nhistory);
    slot_first[row] = h1;
    slot_second[row] = h2;
  }
  if (poisson_fix) {
    map_links();
  } else {    // the chunk compute() evaluates at a time
    kin_mask = PIPELINE_CHUNK - 1;
    kin_ring.resize(PIPELINE_CHUNK / LANES);
  }
  history_mapped = true;
  history_dirty = false;
  mapped_ncalls = neighbor->ncalls;
  mapped_nmax = atom->nmax;
  mapped_array = atom->darray[store_index];
  mapped_nbondlist = nbondlist;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::write_back_history()
{
  if (!history_mapped || !history_dirty) return;
  const size_t rows = slot_first.size();
  const size_t bytes = sizeof(double) * nhistory;
  for (size_t row = 0; row < rows; row++) {
    const double *src = &dense[row * nhistory];
    std::memcpy(slot_first[row], src, bytes);
    if (slot_second[row]) std::memcpy(slot_second[row], src, bytes);
  }
  history_dirty = false;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::release_history()
{
  write_back_history();
  history_mapped = false;
  mapped_ncalls = -1;
}

/* ----------------------------------------------------------------------
   reference state of bond a-b (a = lower tag), captured once at first evaluation
------------------------------------------------------------------------- */

void BondDEMShell::capture_reference(int type, int a, int b, double *ref)
{
  double **x = atom->x;
  const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
  const double d0 = norm3(r);
  if (!(d0 > 0.0))
    error->one(FLERR, "bond_style dem/shell: bond between atoms {} and {} has zero length",
               atom->tag[a], atom->tag[b]);
  // a type with its own normal (webs, stiffeners) ignores the atoms' shell normals
  const bool own = norm3(frame_normal[type]) > 0.0;
  double **normal = atom->darray[normal_index];
  const double *normal_a = own ? frame_normal[type] : normal[a];
  const double *normal_b = own ? frame_normal[type] : normal[b];
  const double la = norm3(normal_a), lb = norm3(normal_b);
  if (!(la > 0.0) || !(lb > 0.0))
    error->one(FLERR,
               "bond_style dem/shell: atom {} has no shell normal (d2_{} is zero); every "
               "bonded atom needs a unit normal",
               atom->tag[la > 0.0 ? b : a], normal_name);
  const double na[3] = {normal_a[0] / la, normal_a[1] / la, normal_a[2] / la};
  const double nb[3] = {normal_b[0] / lb, normal_b[1] / lb, normal_b[2] / lb};
  double frame[4];
  if (!reference_frame(r, na, nb, frame))
    error->one(FLERR,
               "bond_style dem/shell: bond between atoms {} and {}: normals ({} {} {}) and "
               "({} {} {}) leave no shell normal orthogonal to the bond",
               atom->tag[a], atom->tag[b], na[0], na[1], na[2], nb[0], nb[1], nb[2]);
  make_reference(d0, frame, atom->quat[a], atom->quat[b], ref);
  for (int k = NREF; k < nhistory; k++) ref[k] = 0.0;
  const Plasticity &pl = plasticity[type];
  if (pl.mode == PERFECT) ref[H_THETASTAR] = section[type].law.yield_curvature * d0;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  // the mapping holds pointers into per-atom arrays, which move when they grow
  if (neighbor->ncalls != mapped_ncalls || atom->nmax != mapped_nmax ||
      atom->darray[store_index] != mapped_array || neighbor->nbondlist != mapped_nbondlist)
    map_history();

  bool damp = false;
  for (int t = 1; t <= atom->nbondtypes; t++) damp = damp || (zeta[t] > 0.0);
  const int flags = (evflag ? 1 : 0) | (force->newton_bond ? 2 : 0) | (poisson_fix ? 4 : 0);

  history_dirty = true;
  if (poisson_fix)
    poisson_compute(damp, flags);
  else
    for (int lo = 0; lo < mode_begin[NMODES]; lo += PIPELINE_CHUNK) {
      const int hi = std::min(lo + PIPELINE_CHUNK, mode_begin[NMODES]);
      kinematics_range<false>(lo, hi);
      eval_range(lo, hi, damp, flags);
    }
  if (nan_guard) check_finite();
  if (estimate_pending && update->setupflag) estimate_critical_timestep();
}

/* ----------------------------------------------------------------------
   stable time step 2 / omega_max, omega_max^2 bounded (Gershgorin) by each particle's
   row sums of the mass-scaled stiffness: translation (normal, shear springs) and
   rotation (rotational springs, the shear spring's lever d0/2 and its coupling), rotary
   inertia 0.4 m r^2; Poisson coupling raises the normal stiffness by up to 1/(1-nu).
   Same bound as demshell.section.critical_timestep. Printed at setup; a warning when
   the time step exceeds it. Needs every bond of each local atom: newton_bond off.
------------------------------------------------------------------------- */

void BondDEMShell::estimate_critical_timestep()
{
  estimate_pending = false;
  if (force->newton_bond) return;
  const int nlocal = atom->nlocal;
  const double *rmass = atom->rmass, *radius = atom->radius;
  int **bondlist = neighbor->bondlist;
  std::vector<double> row_t(nlocal, 0.0), row_r(nlocal, 0.0);
  for (size_t p = 0; p < order.size(); p++) {
    const int n = order[p].n;
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    const double d0 = dense[p * nhistory + REF_D0];
    if (!(d0 > 0.0)) continue;
    const Section &sec = section[type];
    const double coupling = poisson_fix ? 1.0 / (1.0 - sec.nu) : 1.0;
    const double kn = coupling * sec.EA / d0, ks = sec.GA2 / d0;
    const double k_trans = std::max(kn, ks);
    const double k_rot = std::max({sec.GJ, coupling * sec.EIb, sec.EIi}) / d0 + ks * d0 * d0 / 4.0;
    const double k_couple = ks * d0 / 2.0;
    const int ends[2] = {bondlist[n][0], bondlist[n][1]};
    for (int e = 0; e < 2; e++) {
      const int i = ends[e], j = ends[1 - e];
      if (i >= nlocal) continue;
      const double mi = rmass[i], mj = rmass[j];
      const double Ii = sphere_inertia(mi, radius[i]), Ij = sphere_inertia(mj, radius[j]);
      row_t[i] += k_trans / mi + k_trans / std::sqrt(mi * mj) + 2.0 * k_couple / std::sqrt(mi * Ii);
      row_r[i] += k_rot / Ii + k_rot / std::sqrt(Ii * Ij) + 2.0 * k_couple / std::sqrt(Ii * mi);
    }
  }
  double local = 0.0, omega2 = 0.0;
  for (int i = 0; i < nlocal; i++) local = std::max({local, row_t[i], row_r[i]});
  MPI_Allreduce(&local, &omega2, 1, MPI_DOUBLE, MPI_MAX, world);
  if (!(omega2 > 0.0)) return;
  critical_dt = 2.0 / std::sqrt(omega2);
  if (comm->me == 0)
    utils::logmesg(lmp, "  dem/shell: estimated critical time step {:.6g}, time step {:.6g} ({:.3g} of it)\n",
                   critical_dt, update->dt, update->dt / critical_dt);
  if (update->dt > critical_dt && comm->me == 0)
    error->warning(FLERR,
                   "Time step {} exceeds the estimated critical time step {} of bond_style "
                   "dem/shell: the run is likely to be unstable",
                   update->dt, critical_dt);
}

/* ----------------------------------------------------------------------
   NaN guard, when a bond's force or torque was not finite this step (eval): the bonds
   are evaluated again, without committing their state, to name the first one whose
   springs give a non-finite force or torque, else the atom whose force is not finite
------------------------------------------------------------------------- */

void BondDEMShell::check_finite()
{
  if (!nonfinite_seen) return;
  nonfinite_seen = false;
  const int nlocal = atom->nlocal;
  double **f = atom->f, **torque = atom->torque;
  double **x = atom->x, **quat = atom->quat;
  const tagint *tag = atom->tag;
  std::vector<double> state(nhistory);
  for (size_t p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order[p];
    const int type = neighbor->bondlist[n][2];
    if (type <= 0) continue;
    const double *ref = &dense[p * nhistory];
    std::copy(ref, ref + nhistory, state.begin());
    const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    double fb[3], ta[3], tb[3];
    bool broken = false;
    const Section &sec = section[type];
    const Plasticity &pl = plasticity[type];
    if (pl.mode == PERFECT)
      bond_kernel<PERFECT, false, false>(sec, pl, state.data(), r, quat[a], quat[b], nullptr,
                                         nullptr, fb, ta, tb, nullptr, broken);
    else if (pl.mode == LUDWIK)
      bond_kernel<LUDWIK, false, false>(sec, pl, state.data(), r, quat[a], quat[b], nullptr,
                                        nullptr, fb, ta, tb, nullptr, broken);
    else
      bond_kernel<ELASTIC, false, false>(sec, pl, state.data(), r, quat[a], quat[b], nullptr,
                                         nullptr, fb, ta, tb, nullptr, broken);
    double sum = 0.0;
    for (int k = 0; k < 3; k++) sum += fb[k] + ta[k] + tb[k];
    if (!std::isfinite(sum))
      error->one(FLERR,
                 "bond_style dem/shell: non-finite force or torque in the bond between atoms {} "
                 "and {} at step {} (stretch {}, positions ({} {} {}) and ({} {} {})); the time "
                 "step may be too large or the deformation extreme. 'nanguard no' skips this "
                 "check",
                 tag[a], tag[b], update->ntimestep, norm3(r) - ref[REF_D0], x[a][0], x[a][1],
                 x[a][2], x[b][0], x[b][1], x[b][2]);
  }
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++)
      if (!std::isfinite(f[i][k]) || !std::isfinite(torque[i][k]))
        error->one(FLERR,
                   "bond_style dem/shell: non-finite force or torque on atom {} at step {}, "
                   "though its dem/shell bonds' springs are finite: it comes from another "
                   "force (pair style), from the bonds' dashpots or from the Poisson coupling. "
                   "'nanguard no' skips this check",
                   tag[i], update->ntimestep);
  error->one(FLERR,
             "bond_style dem/shell: a bond's force or torque was not finite at step {}, though "
             "its springs and the local atoms' forces are finite: the part on a ghost atom, "
             "from a dashpot or the Poisson coupling. 'nanguard no' skips this check",
             update->ntimestep);
}

/* ---------------------------------------------------------------------- */

void *BondDEMShell::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "critical_timestep") == 0) return &critical_dt;
  return nullptr;
}

/* ----------------------------------------------------------------------
   evaluate the bonds at evaluation positions [begin, end), mode by mode
------------------------------------------------------------------------- */

void BondDEMShell::eval_range(int begin, int end, bool damp, int flags)
{
  for (int mode = 0; mode < NMODES; mode++) {
    const int lo = std::max(begin, mode_begin[mode]), hi = std::min(end, mode_begin[mode + 1]);
    if (lo >= hi) continue;
    if (mode == ELASTIC) eval_mode<ELASTIC>(damp, flags, lo, hi);
    if (mode == PERFECT) eval_mode<PERFECT>(damp, flags, lo, hi);
    if (mode == LUDWIK) eval_mode<LUDWIK>(damp, flags, lo, hi);
  }
}

/* ---------------------------------------------------------------------- */

template <int MODE> void BondDEMShell::eval_mode(bool damp, int flags, int begin, int end)
{
  if (damp)
    eval_flags<MODE, true>(flags, begin, end);
  else
    eval_flags<MODE, false>(flags, begin, end);
}

/* ---------------------------------------------------------------------- */

template <int MODE, bool DAMP> void BondDEMShell::eval_flags(int flags, int begin, int end)
{
  switch (flags) {
    case 0: eval<MODE, DAMP, 0, 0, false>(begin, end); break;
    case 1: eval<MODE, DAMP, 1, 0, false>(begin, end); break;
    case 2: eval<MODE, DAMP, 0, 1, false>(begin, end); break;
    case 3: eval<MODE, DAMP, 1, 1, false>(begin, end); break;
    case 4: eval<MODE, DAMP, 0, 0, true>(begin, end); break;
    case 5: eval<MODE, DAMP, 1, 0, true>(begin, end); break;
    case 6: eval<MODE, DAMP, 0, 1, true>(begin, end); break;
    default: eval<MODE, DAMP, 1, 1, true>(begin, end);
  }
}

/* ----------------------------------------------------------------------
   Poisson coupling: the evaluation positions of each summing atom's bonds (local atoms;
   with newton_bond on also ghosts, whose partial sums go back to their owners), in
   ascending order, which is the order of the bonds' atom-ID pairs within each mode.
   With newton_bond off, also the schedule of poisson_compute: the atoms bonded to a
   ghost atom (whose sums other ranks, or periodic images, need) and their bonds, done
   first; and the gates of the pipeline over the others. Then the rings (size_rings),
   and the atoms' links as slots
------------------------------------------------------------------------- */

void BondDEMShell::map_links()
{
  const int nlocal = atom->nlocal;
  const int natoms = force->newton_bond ? nlocal + atom->nghost : nlocal;
  const int nbonds = static_cast<int>(order.size());
  links_first.assign(natoms + 1, 0);
  for (const auto &bond : order)
    for (const int i : {bond.a, bond.b})
      if (i < natoms) links_first[i + 1]++;
  for (int i = 0; i < natoms; i++) links_first[i + 1] += links_first[i];
  links_of_atom.resize(links_first[natoms]);
  std::vector<int> fill(links_first.begin(), links_first.end() - 1);
  for (int p = 0; p < nbonds; p++)
    for (const int i : {order[p].a, order[p].b})
      if (i < natoms) links_of_atom[fill[i]++] = p;

  early_atom.assign(nlocal, 0);
  early_atoms.clear();
  early_links.clear();
  atom_gate.clear();
  bond_gate.clear();
  if (!force->newton_bond) {
    std::vector<char> early_link(nbonds, 0);
    for (const auto &bond : order)
      if (bond.b >= nlocal || bond.a >= nlocal) early_atom[std::min(bond.a, bond.b)] = 1;
    for (int i = 0; i < nlocal; i++) {
      if (!early_atom[i]) continue;
      early_atoms.push_back(i);
      for (int m = links_first[i]; m < links_first[i + 1]; m++)
        early_link[links_of_atom[m]] = 1;
    }
    for (int p = 0; p < nbonds; p++)
      if (early_link[p]) early_links.push_back(p);

    // atom i is gathered in index order once the first pass has passed all its links;
    // bond p is evaluated in position order once the first pass has passed it (the early
    // links are passed again, into the ring) and its local atoms that are not early are
    atom_gate.resize(nlocal);
    int gate = -1;
    for (int i = 0; i < nlocal; i++) {
      if (!early_atom[i] && links_first[i + 1] > links_first[i])
        gate = std::max(gate, links_of_atom[links_first[i + 1] - 1]);
      atom_gate[i] = gate;
    }
    bond_gate.resize(nbonds);
    gate = 0;
    for (int p = 0; p < nbonds; p++) {
      for (const int i : {order[p].a, order[p].b})
        if (i < nlocal && !early_atom[i]) gate = std::max(gate, i + 1);
      bond_gate[p] = gate;
    }
  }
  size_rings();

  // the slots the atoms gather from: an early atom's links in the early buffer (all its
  // links are early), every other atom's in the ring
  std::vector<int> early_slot(nbonds, -1);
  for (size_t k = 0; k < early_links.size(); k++) early_slot[early_links[k]] = k;
  for (int i = 0; i < natoms; i++)
    for (int m = links_first[i]; m < links_first[i + 1]; m++)
      links_of_atom[m] = (i < nlocal && early_atom[i]) ? early_slot[links_of_atom[m]]
                                                       : links_of_atom[m] & kin_mask;
  early_blocks.resize((early_links.size() + LANES - 1) / LANES);

  double **sums = poisson_fix->sums;
  sum_rows.resize(nlocal + atom->nghost);
  for (int i = 0; i < nlocal + atom->nghost; i++)
    sum_rows[i] = (force->newton_bond || i >= nlocal || early_atom[i])
        ? sums[i]
        : &sum_ring[static_cast<size_t>(i & sum_mask) * FixDEMShellPoisson::NSUM];
}

/* ----------------------------------------------------------------------
   sizes of the rings: the largest number of consecutive positions whose first-pass
   results, and of consecutive atoms whose sums, the pipeline holds at once, found by
   running its schedule; with newton_bond on (no pipeline) every bond's results
------------------------------------------------------------------------- */

void BondDEMShell::size_rings()
{
  const int nbonds = static_cast<int>(order.size());
  const int nlocal = atom->nlocal;
  int kin_span = std::max(nbonds, 1), atom_span = 1;
  if (!force->newton_bond) {
    // the first link of the first atom not yet gathered from index i on, and the first
    // atom not yet evaluated of the bonds from position p on (the live ones)
    constexpr int NONE = std::numeric_limits<int>::max();
    std::vector<int> first_link(nlocal + 1, NONE), first_atom(nbonds + 1, NONE);
    for (int i = nlocal - 1; i >= 0; i--) {
      const bool gathers = !early_atom[i] && links_first[i + 1] > links_first[i];
      first_link[i] = std::min(first_link[i + 1], gathers ? links_of_atom[links_first[i]] : NONE);
    }
    for (int p = nbonds - 1; p >= 0; p--) {
      int lowest = first_atom[p + 1];
      for (const int i : {order[p].a, order[p].b})
        if (i < nlocal && !early_atom[i]) lowest = std::min(lowest, i);
      first_atom[p] = lowest;
    }
    kin_span = 1;
    int passed = 0, gathered = 0, done = 0;
    while (done < nbonds) {
      const int stop = std::min(passed + PIPELINE_CHUNK, nbonds);
      // the last block's spare lanes are written too
      const int written = (stop + LANES - 1) / LANES * LANES;
      kin_span = std::max(kin_span, written - std::min(done, first_link[gathered]));
      passed = stop;
      while (gathered < nlocal && atom_gate[gathered] < passed) gathered++;
      int ready = done;
      while (ready < passed && bond_gate[ready] <= gathered) ready++;
      if (first_atom[done] != NONE) atom_span = std::max(atom_span, gathered - first_atom[done]);
      done = ready;
    }
  }
  auto power_of_two = [](int n) {
    int size = 1;
    while (size < n) size *= 2;
    return size;
  };
  kin_mask = power_of_two(std::max(kin_span, LANES)) - 1;
  kin_ring.resize((kin_mask + 1) / LANES);
  sum_mask = force->newton_bond ? 0 : power_of_two(atom_span) - 1;
  sum_ring.resize(force->newton_bond ? 0 : (sum_mask + 1) * FixDEMShellPoisson::NSUM);
}

/* ----------------------------------------------------------------------
   first pass: the inputs of a block, the bonds at positions[0, count) (spare lanes
   repeat the first); new bonds' references
------------------------------------------------------------------------- */

DEMSHELL_INLINE void BondDEMShell::stage_block(const int *positions, int count, BlockInputs &in)
{
  double **x = atom->x, **quat = atom->quat;
  int **bondlist = neighbor->bondlist;
  in.acts = Mask4{};
  Vec4 qa[LANES], qb[LANES], pa[LANES], pb[LANES];
  for (int l = 0; l < LANES; l++) {
    const int p = positions[l < count ? l : 0];
    const auto &[n, a, b] = order[p];
    const int type = bondlist[n][2];
    double *ref = &dense[static_cast<size_t>(p) * nhistory];
    if (type > 0) {
      in.acts[l] = -1;
      if (ref[REF_D0] == 0.0) capture_reference(type, a, b, ref);
    }
    for (int c = 0; c < 3; c++) in.r[c][l] = x[b][c] - x[a][c];
    in.d0[l] = ref[REF_D0];
    qa[l] = load4(quat[a]);
    qb[l] = load4(quat[b]);
    pa[l] = load4(ref + REF_PA);
    pb[l] = load4(ref + REF_PB);
  }
  // the quaternions' rows, one per lane, into components
  transpose4(qa, in.qa);
  transpose4(qb, in.qb);
  transpose4(pa, in.pa);
  transpose4(pb, in.pb);
}

/* ----------------------------------------------------------------------
   first pass of a block of bonds, all lanes at once: their kinematics, which the
   evaluation reads; with LINKS (the Poisson coupling) also their link directions and
   each link's row of products (t t^T with its strain and curvature) that the atoms sum
   (zero for broken bonds)
------------------------------------------------------------------------- */

template <bool LINKS>
__attribute__((noinline)) void BondDEMShell::block_kinematics(const BlockInputs &in,
                                                              BondBlock &out)
{
  BondRotationT<Vec4> rot;
  bond_rotation(in.pa, in.pb, in.qa, in.qb, rot);
  KinematicsT<Vec4, Mask4> kin;
  bond_kinematics(rot, in.r, kin);
  for (int a = 0; a < 3; a++)
    for (int c = 0; c < 3; c++) store4(out.R[a][c], kin.R[a][c]);
  for (int c = 0; c < 3; c++) {
    store4(out.th[c], kin.th[c]);
    store4(out.rl[c], kin.rl[c]);
    store4(out.tan4[c], kin.tan4[c]);
  }
  store4(out.len, kin.len);
  store4(out.arc, kin.arc);
  store4(out.excess, kin.excess);
  std::memcpy(out.overturned, &kin.overturned, sizeof(out.overturned));
  if (!LINKS) return;

  // broken bonds may never have had a reference (d0 = 0): no division by zero
  const Vec4 one = {1.0, 1.0, 1.0, 1.0}, none = {};
  const Vec4 inv_d0 = 1.0 / select4(in.acts, in.d0, one), inv_len = 1.0 / kin.len;
  Vec4 t[3];
  for (int c = 0; c < 3; c++) {
    t[c] = select4(in.acts, in.r[c] * inv_len, none);
    store4(out.t[c], t[c]);
  }
  const Vec4 eps = select4(in.acts, (kin.len - in.d0) * inv_d0, none);
  const Vec4 kappa = select4(in.acts, kin.th[1] * inv_d0, none);
  const Vec4 diagonal[4] = {t[0] * t[0], t[1] * t[1], t[2] * t[2], eps};
  const Vec4 off[4] = {t[0] * t[1], t[0] * t[2], t[1] * t[2], kappa};
  Vec4 rows[LANES];
  transpose4(diagonal, rows);
  for (int l = 0; l < LANES; l++) store4(out.links[l], rows[l]);
  transpose4(off, rows);
  for (int l = 0; l < LANES; l++) store4(out.links[l] + 4, rows[l]);
}

/* ----------------------------------------------------------------------
   first pass of the bonds at positions[0, count), block k into
   out[(first + k) & mask]; each block's inputs are staged before the one before is
   computed, so that the computation does not wait for the staging stores
------------------------------------------------------------------------- */

template <bool LINKS>
void BondDEMShell::kinematics_blocks(const int *positions, int count, BondBlock *out,
                                     int first, int mask)
{
  BlockInputs in[2];
  if (count <= 0) return;
  stage_block(positions, std::min(LANES, count), in[0]);
  for (int k = 0, at = 0; at < count; k++, at += LANES) {
    if (at + LANES < count)
      stage_block(positions + at + LANES, std::min(LANES, count - at - LANES), in[(k + 1) & 1]);
    block_kinematics<LINKS>(in[k & 1], out[(first + k) & mask]);
  }
}

/* ----------------------------------------------------------------------
   first pass of positions [begin, end) (begin a multiple of LANES) into the ring
------------------------------------------------------------------------- */

template <bool LINKS> void BondDEMShell::kinematics_range(int begin, int end)
{
  int positions[PIPELINE_CHUNK];
  const int ring_mask = static_cast<int>(kin_ring.size()) - 1;
  for (int lo = begin; lo < end; lo += PIPELINE_CHUNK) {
    const int hi = std::min(lo + PIPELINE_CHUNK, end);
    for (int p = lo; p < hi; p++) positions[p - lo] = p;
    kinematics_blocks<LINKS>(positions, hi - lo, kin_ring.data(), (lo & kin_mask) / LANES,
                             ring_mask);
  }
}

/* ----------------------------------------------------------------------
   Poisson coupling: atom i's sums over its links (first-pass results in links, at the
   slots links_of_atom gives), in ascending evaluation position, accumulated in
   registers and written once to sums
------------------------------------------------------------------------- */

__attribute__((noinline)) void BondDEMShell::gather_links(int i, const BondBlock *links,
                                                          double *sums)
{
  using P = FixDEMShellPoisson;
  Vec4 dirs = {}, dirs_off = {}, eps = {}, eps_off = {}, kappa = {}, kappa_off = {};
  for (int m = links_first[i]; m < links_first[i + 1]; m++) {
    const double *row = slot_block(links, links_of_atom[m]).links[slot_lane(links_of_atom[m])];
    const Vec4 tt = load4(row), tt_off = load4(row + 4);
    const double link_eps = row[BondBlock::LINK_EPS], link_kappa = row[BondBlock::LINK_KAPPA];
    dirs += tt;
    dirs_off += tt_off;
    eps += link_eps * tt;
    eps_off += link_eps * tt_off;
    kappa += link_kappa * tt;
    kappa_off += link_kappa * tt_off;
  }
  store4(sums + P::DIRS, dirs);
  store4(sums + P::DIRS + P::OFF_DIAGONAL, dirs_off);
  store4(sums + P::EPS_DIRS, eps);
  store4(sums + P::EPS_DIRS + P::OFF_DIAGONAL, eps_off);
  store4(sums + P::KAPPA_DIRS, kappa);
  store4(sums + P::KAPPA_DIRS + P::OFF_DIAGONAL, kappa_off);
}

/* ----------------------------------------------------------------------
   Poisson coupling, second pass over evaluation positions [begin, end), a chunk at a
   time: the transverse means, in a loop of their own (short iterations that overlap in
   the processor), then the bonds
------------------------------------------------------------------------- */

void BondDEMShell::coupled_range(int begin, int end, bool damp, int flags)
{
  for (int lo = begin; lo < end; lo += PIPELINE_CHUNK) {
    const int hi = std::min(lo + PIPELINE_CHUNK, end);
    for (int first = lo / LANES * LANES; first < hi; first += LANES) transverse(first, lo, hi);
    eval_range(lo, hi, damp, flags);
  }
}

/* ----------------------------------------------------------------------
   Poisson coupling: every bond's link measures (first pass), each atom's sums over its
   links, the sums of ghost atoms by forward communication (with newton_bond on, first
   the ghosts' partial sums to their owners), then every bond (second pass). Each atom
   sums its links, and the bonds are evaluated, in evaluation order: with newton_bond off
   the same on every rank (each owner holds all its atoms' bonds; with it on, the partial
   sums depend on the decomposition). With newton_bond off the passes run as a pipeline,
   so that what the first writes is still in cache when the second reads it: the atoms
   bonded to ghost atoms and their links come first, then the exchange, then chunk by
   chunk the first pass (the early links again, into the ring), the atoms whose links it
   has passed, and the bonds whose atoms are summed. block_kinematics and gather_links are not
   inlined, so that each bond and atom is computed by the same instructions wherever it
   comes.
------------------------------------------------------------------------- */

void BondDEMShell::poisson_compute(bool damp, int flags)
{
  const int nbonds = static_cast<int>(order.size());
  const int natoms = static_cast<int>(links_first.size()) - 1;
  double **sums = poisson_fix->sums;
  if (force->newton_bond) {
    kinematics_range<true>(0, nbonds);
    for (int i = 0; i < natoms; i++) gather_links(i, kin_ring.data(), sums[i]);
    comm->reverse_comm(poisson_fix);
    comm->forward_comm(poisson_fix);
    coupled_range(0, nbonds, damp, flags);
    return;
  }

  const int nearly = static_cast<int>(early_links.size());
  kinematics_blocks<true>(early_links.data(), nearly, early_blocks.data(), 0,
                          std::numeric_limits<int>::max());
  for (const int i : early_atoms) gather_links(i, early_blocks.data(), sums[i]);
  comm->forward_comm(poisson_fix);

  int passed = 0, gathered = 0, done = 0;
  while (done < nbonds) {
    const int stop = std::min(passed + PIPELINE_CHUNK, nbonds);
    kinematics_range<true>(passed, stop);
    passed = stop;
    while (gathered < natoms && atom_gate[gathered] < passed) {
      if (!early_atom[gathered]) gather_links(gathered, kin_ring.data(), sum_rows[gathered]);
      gathered++;
    }
    int ready = done;
    while (ready < passed && bond_gate[ready] <= gathered) ready++;
    if (ready > done) coupled_range(done, ready, damp, flags);
    done = ready;
  }
}

/* ----------------------------------------------------------------------
   mean strain and curvature of the links transverse to each bond of the block at
   positions [first, first + LANES) (first a multiple of LANES), at its atoms a and b,
   each link weighted by sin^2 of its angle to the bond (1 when perpendicular, 0 when
   parallel: on a grid exactly the paper's four transverse links); none when no link
   is transverse, and the bond is then uniaxial. Four bonds at once, a vector lane
   each; kept for the bonds in [lo, hi) that act
------------------------------------------------------------------------- */

void BondDEMShell::transverse(int first, int lo, int hi)
{
  using P = FixDEMShellPoisson;
  int **bondlist = neighbor->bondlist;
  /* sum_k (1 - (t.t_k)^2) x_k = (I - t t^T) : sum_k x_k t_k t_k^T, the same weights for
     both atoms, so their sums are added first: per lane, the six 4-vector blocks of
     the sums of a and b, turned into components (xx yy zz 0, xy xz yz 0) across lanes */
  Vec4 rows[P::NSUM / 4][LANES];
  for (int l = 0; l < LANES; l++) {
    const int p = (first + l >= lo && first + l < hi) ? first + l : lo;
    const double *sa = sum_rows[order[p].a], *sb = sum_rows[order[p].b];
    for (int k = 0; k < P::NSUM / 4; k++) rows[k][l] = load4(sa + 4 * k) + load4(sb + 4 * k);
  }
  Vec4 sums[P::NSUM / 4][4];
  for (int k = 0; k < P::NSUM / 4; k++) transpose4(rows[k], sums[k]);

  const BondBlock &block = slot_block(kin_ring.data(), first & kin_mask);
  const Vec4 t0 = load4(block.t[0]), t1 = load4(block.t[1]), t2 = load4(block.t[2]);
  const Vec4 c_diagonal[3] = {1.0 - t0 * t0, 1.0 - t1 * t1, 1.0 - t2 * t2};
  const Vec4 c_off[3] = {-2.0 * t0 * t1, -2.0 * t0 * t2, -2.0 * t1 * t2};
  auto weighted = [&](int quantity) {
    const Vec4 *diagonal = sums[quantity / 4], *off = sums[(quantity + P::OFF_DIAGONAL) / 4];
    return (c_diagonal[0] * diagonal[0] + c_diagonal[1] * diagonal[1] +
            c_diagonal[2] * diagonal[2]) +
        (c_off[0] * off[0] + c_off[1] * off[1] + c_off[2] * off[2]);
  };
  const Vec4 weight = weighted(P::DIRS);
  const Mask4 present = weight > 1e-6;
  // no division by zero, also in lanes that are discarded (trapping builds)
  const Vec4 one = {1.0, 1.0, 1.0, 1.0}, none = {};
  const Vec4 inv_weight = select4(present, 1.0 / select4(present, weight, one), none);
  const Vec4 eps = weighted(P::EPS_DIRS) * inv_weight;
  const Vec4 kappa = weighted(P::KAPPA_DIRS) * inv_weight;
  for (int l = 0; l < LANES; l++) {
    const int p = first + l;
    if (p < lo || p >= hi || bondlist[order[p].n][2] <= 0) continue;
    transverse_slots[p & TRANSVERSE_MASK] = {eps[l], kappa[l], present[l] != 0};
  }
}

/* ---------------------------------------------------------------------- */

template <int MODE, bool DAMP, int EVFLAG, int NEWTON_BOND, bool POISSON>
void BondDEMShell::eval(int begin, int end)
{
  double **x = atom->x, **f = atom->f, **torque = atom->torque;
  double **v = atom->v, **omega = atom->omega;
  const double *rmass = atom->rmass, *radius = atom->radius;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  int **bondlist = neighbor->bondlist;
  double fb[3], ta[3], tb[3];
  Motion ma{}, mb{};
  /* NaN guard: every input and intermediate of a bond enters the first space component
     of its force and of both torques (the mid frame's matrix mixes all components), and
     x * 0 is 0 for finite x, NaN otherwise: one add per bond, no branch */
  double poison = 0.0;

  for (int position = begin; position < end; position++) {
    const auto &[n, a, b] = order[position];
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    double *ref = &dense[static_cast<size_t>(position) * nhistory];

    const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    Kinematics kin;
    slot_block(kin_ring.data(), position & kin_mask)
        .kinematics(slot_lane(position & kin_mask), kin);
    const Transverse *tr = POISSON ? &transverse_slots[position & TRANSVERSE_MASK] : nullptr;
    if (DAMP) {
      ma = {v[a], omega[a], rmass[a], sphere_inertia(rmass[a], radius[a])};
      mb = {v[b], omega[b], rmass[b], sphere_inertia(rmass[b], radius[b])};
    }
    bool broken = false;
    const double ebond = bond_response<MODE, DAMP, false, POISSON, EVFLAG != 0>(
        section[type], plasticity[type], ref, kin, r, tr, &ma, &mb, fb, ta, tb, nullptr,
        broken);
    if (broken) {
      break_bond(position, a < nlocal ? ebond : 0.0);    // counted once over the ranks
      continue;
    }
    if (kin.overturned)
      error->one(FLERR,
                 "bond_style dem/shell: the bond between atoms {} and {} has turned by more "
                 "than 4 pi/3 (relative rotation {} rad) at step {}, which a bond cannot "
                 "represent; give its type {} a fracture strain, so that such bonds break, or "
                 "refine the mesh",
                 tag[a], tag[b], norm3(kin.th), update->ntimestep, type);

    if (NEWTON_BOND || a < nlocal) {
      for (int k = 0; k < 3; k++) {
        f[a][k] -= fb[k];
        torque[a][k] += ta[k];
      }
    }
    if (NEWTON_BOND || b < nlocal) {
      for (int k = 0; k < 3; k++) {
        f[b][k] += fb[k];
        torque[b][k] += tb[k];
      }
    }
    poison += (fb[0] + ta[0] + tb[0]) * 0.0;
    if (EVFLAG)
      ev_tally_xyz(a, b, nlocal, NEWTON_BOND, ebond, -fb[0], -fb[1], -fb[2], -r[0], -r[1], -r[2]);
  }
  if (nan_guard && poison != 0.0) nonfinite_seen = true;
}

/* ----------------------------------------------------------------------
   the bond at evaluation position p breaks: it stops acting now, on every rank that
   holds it (each evaluates it identically), keeps a negative type in its atoms' lists
   until the next neighbor-list build and is then removed from them (remove_broken_bonds)
------------------------------------------------------------------------- */

void BondDEMShell::break_bond(int position, double energy)
{
  const auto &[n, a, b] = order[position];
  int **bondlist = neighbor->bondlist;
  const int type = bondlist[n][2];
  bondlist[n][2] = 0;
  if (update_special) static_cast<FixUpdateSpecialBonds *>(update_special)->add_broken_bond(a, b);
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  for (const int i : {a, b}) {
    if (i >= nlocal) continue;
    const tagint partner = tag[i == a ? b : a];
    for (int m = 0; m < atom->num_bond[i]; m++)
      if (atom->bond_atom[i][m] == partner && atom->bond_type[i][m] == type)
        atom->bond_type[i][m] = -type;
  }
  broken_pending.push_back({tag[a], tag[b], update->ntimestep, energy});
  fracture_energy_local += energy;
}

/* ----------------------------------------------------------------------
   before atoms migrate: bonds broken in earlier steps leave the atoms' bond lists, as in
   LAMMPS' BPM styles, so that restart and data files (which write turned-off bonds as
   intact) and the special lists rebuilt from them no longer hold them. A bond broken in
   this very step stays: a run resumed at this step re-evaluates it from the same state,
   breaks it again and so takes the same step the same way (it enters the Poisson sums
   of the step it breaks in).
------------------------------------------------------------------------- */

double BondDEMShell::fracture_energy() const
{
  double total = 0.0;
  MPI_Allreduce(&fracture_energy_local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  return total;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::remove_broken_bonds()
{
  if (force->newton_bond) return;    // breakage needs newton_bond off (init_style)
  const bigint now = update->ntimestep;
  bigint removed = 0;
  std::vector<BrokenBond> keep;
  for (const BrokenBond &bond : broken_pending) {
    if (bond.step >= now) {
      keep.push_back(bond);
      continue;
    }
    removed_energy_local += bond.energy;
    for (const auto &[self, partner] : {std::make_pair(bond.first, bond.second),
                                        std::make_pair(bond.second, bond.first)}) {
      const int i = atom->map(self);
      if (i < 0 || i >= atom->nlocal) continue;
      remove_slot(i, partner);
      removed++;
    }
  }
  broken_pending.swap(keep);
  // newton_bond off keeps each bond with both of its atoms
  bigint total = 0;
  MPI_Allreduce(&removed, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  atom->nbonds -= total / 2;
  MPI_Allreduce(&removed_energy_local, &removed_energy_total, 1, MPI_DOUBLE, MPI_SUM, world);
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::remove_slot(int i, tagint partner)
{
  int *num = atom->num_bond;
  int **type = atom->bond_type;
  tagint **partners = atom->bond_atom;
  for (int m = 0; m < num[i]; m++) {
    if (partners[i][m] != partner || type[i][m] >= 0) continue;
    // the last slot fills the hole, with its history
    const int last = num[i] - 1, size = slot_size();
    double *slots = atom->darray[store_index][i];
    if (m != last) {
      type[i][m] = type[i][last];
      partners[i][m] = partners[i][last];
      std::memcpy(slots + m * size, slots + last * size, sizeof(double) * size);
    }
    slots[last * size + nhistory] = 0.0;    // free
    num[i] = last;
    return;
  }
}

/* ----------------------------------------------------------------------
   spring state of one bond; svector: strain, shear e2, shear e3, twist, bending,
   in-plane bending, normal force, twist moment, bending moment, in-plane moment
------------------------------------------------------------------------- */

double BondDEMShell::single(int type, double /*rsq*/, int i, int j, double &fforce)
{
  fforce = 0.0;
  for (int k = 0; k < NEXTRA; k++) svector[k] = 0.0;
  if (type <= 0) return 0.0;

  // the slots hold the state of the last evaluation once the dense rows are back
  write_back_history();
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  double *ref = (i < nlocal) ? find_slot(i, tag[j]) : nullptr;
  if (!ref && j < nlocal) ref = find_slot(j, tag[i]);
  if (!ref || ref[REF_D0] == 0.0) return 0.0;

  int a = i, b = j;
  if (tag[a] > tag[b]) std::swap(a, b);
  double **x = atom->x;
  const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
  // the state at this configuration without committing it: a copy of the history
  std::vector<double> state(ref, ref + nhistory);
  double fb[3], ta[3], tb[3];
  BondState st{};
  bool broken = false;
  const Section &sec = section[type];
  const Plasticity &pl = plasticity[type];
  double ebond;
  if (pl.mode == PERFECT)
    ebond = bond_kernel<PERFECT, false, true>(sec, pl, state.data(), r, atom->quat[a],
                                              atom->quat[b], nullptr, nullptr, fb, ta, tb, &st,
                                              broken);
  else if (pl.mode == LUDWIK)
    ebond = bond_kernel<LUDWIK, false, true>(sec, pl, state.data(), r, atom->quat[a],
                                             atom->quat[b], nullptr, nullptr, fb, ta, tb, &st,
                                             broken);
  else
    ebond = bond_kernel<ELASTIC, false, true>(sec, pl, state.data(), r, atom->quat[a],
                                              atom->quat[b], nullptr, nullptr, fb, ta, tb, &st,
                                              broken);
  if (broken) return 0.0;

  fforce = -st.fn / norm3(r);
  svector[0] = st.stretch / ref[REF_D0];
  svector[1] = st.shear[0];
  svector[2] = st.shear[1];
  svector[3] = st.rot[0];
  svector[4] = st.rot[1];
  svector[5] = st.rot[2];
  svector[6] = st.fn;
  svector[7] = st.moment[0];
  svector[8] = st.moment[1];
  svector[9] = st.moment[2];
  if (pl.mode != ELASTIC) {
    // dissipated: what the springs took less what they store
    svector[10] = state[H_WORK] - st.recoverable;
    svector[11] = state[H_MAXSTRAIN];
    if (pl.mode == PERFECT) {
      svector[12] = std::fabs(state[H_EPSP]);
    } else {
      double mean = 0.0;
      for (int k = 0; k < pl.nlayer; k++)
        mean += pl.weight[k] * std::fabs(state[H_LAYERS + 2 * k]);
      svector[12] = mean;
    }
  }
  return ebond;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::write_restart(FILE *fp)
{
  const int n = atom->nbondtypes;
  fwrite(&youngs[1], sizeof(double), n, fp);
  fwrite(&poisson[1], sizeof(double), n, fp);
  fwrite(&thickness[1], sizeof(double), n, fp);
  fwrite(&width[1], sizeof(double), n, fp);
  fwrite(&zeta[1], sizeof(double), n, fp);
  fwrite(&r0_max[1], sizeof(double), n, fp);
  fwrite(&plasticity[1], sizeof(Plasticity), n, fp);
  fwrite(&frame_normal[1][0], sizeof(double), 3 * n, fp);
  // only rank 0 writes (no reduction here): the total as of the last removal
  fwrite(&removed_energy_total, sizeof(double), 1, fp);
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::read_restart(FILE *fp)
{
  allocate();
  const int n = atom->nbondtypes;
  if (comm->me == 0) {
    utils::sfread(FLERR, &youngs[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &poisson[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &thickness[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &width[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &zeta[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &r0_max[1], sizeof(double), n, fp, nullptr, error);
    utils::sfread(FLERR, &plasticity[1], sizeof(Plasticity), n, fp, nullptr, error);
    utils::sfread(FLERR, &frame_normal[1][0], sizeof(double), 3 * n, fp, nullptr, error);
    utils::sfread(FLERR, &removed_energy_total, sizeof(double), 1, fp, nullptr, error);
    fracture_energy_local = removed_energy_local = removed_energy_total;    // rank 0 only
  }
  MPI_Bcast(&youngs[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&poisson[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&thickness[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&width[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&zeta[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&r0_max[1], n, MPI_DOUBLE, 0, world);
  MPI_Bcast(&plasticity[1], n * sizeof(Plasticity), MPI_BYTE, 0, world);
  MPI_Bcast(&frame_normal[1][0], 3 * n, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= n; i++) {
    update_section(i);
    setflag[i] = 1;
  }
  if (domain->box_exist) attach_history_sync();
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::write_restart_settings(FILE *fp)
{
  const int len = normal_name.size() + 1;
  fwrite(&len, sizeof(int), 1, fp);
  fwrite(normal_name.c_str(), sizeof(char), len, fp);
  const int contact = contact_after_break ? 1 : 0;
  fwrite(&contact, sizeof(int), 1, fp);
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::read_restart_settings(FILE *fp)
{
  int len = 0;
  if (comm->me == 0) utils::sfread(FLERR, &len, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  std::vector<char> buf(len);
  if (comm->me == 0) utils::sfread(FLERR, buf.data(), sizeof(char), len, fp, nullptr, error);
  MPI_Bcast(buf.data(), len, MPI_CHAR, 0, world);
  normal_name = buf.data();
  int contact = 0;
  if (comm->me == 0) utils::sfread(FLERR, &contact, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&contact, 1, MPI_INT, 0, world);
  contact_after_break = contact == 1;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::write_data(FILE *fp)
{
  bool history = false;
  for (int i = 1; i <= atom->nbondtypes; i++)
    history = history || plasticity[i].mode != ELASTIC || plasticity[i].eps_f > 0.0;
  if (history && comm->me == 0)
    error->warning(FLERR,
                   "write_data keeps the dem/shell bond coefficients but not the per-bond "
                   "reference or plastic state (and bonds broken in the last step are written "
                   "as intact): a run read from this data file starts from the written "
                   "geometry as virgin material; use write_restart to continue a run");
  for (int i = 1; i <= atom->nbondtypes; i++) {
    const Plasticity &pl = plasticity[i];
    std::string law;
    if (pl.mode == PERFECT)
      law = fmt::format(" plastic perfect stress {:.17g}", pl.sigma_y);
    else if (pl.mode == LUDWIK)
      law = fmt::format(" plastic ludwik {:.17g} {:.17g} {:.17g} layers {}", pl.sigma_y, pl.K,
                        pl.n, pl.nlayer);
    if (pl.mode != ELASTIC || pl.eps_f > 0.0)
      law += pl.eps_f > 0.0 ? fmt::format(" fracture {:.17g}", pl.eps_f) : " fracture no";
    if (norm3(frame_normal[i]) > 0.0)
      law += fmt::format(" normal {:.17g} {:.17g} {:.17g}", frame_normal[i][0],
                         frame_normal[i][1], frame_normal[i][2]);
    utils::print(fp, "{} {:.17g} {:.17g} {:.17g} {:.17g} damping {:.17g}{}\n", i, youngs[i],
                 poisson[i], thickness[i], width[i], zeta[i], law);
  }
}

/* ---------------------------------------------------------------------- */

double BondDEMShell::memory_usage()
{
  double bytes = Bond::memory_usage();
  bytes += (double) (slot_first.capacity() + slot_second.capacity()) *
      sizeof(double *);
  bytes += (double) dense.capacity() * sizeof(double);
  bytes += (double) (kin_ring.capacity() + early_blocks.capacity()) * sizeof(BondBlock);
  bytes += (double) sum_ring.capacity() * sizeof(double);
  bytes += (double) sum_rows.capacity() * sizeof(double *);
  bytes += (double) (links_first.capacity() + links_of_atom.capacity() + atom_gate.capacity() +
                     bond_gate.capacity() + early_atoms.capacity() + early_links.capacity()) *
      sizeof(int);
  return bytes;
}
