/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell, see doc/bond_dem_shell.md and dem_shell_kernel.h.
------------------------------------------------------------------------- */

#include "bond_dem_shell.h"

#include "atom.h"
#include "citeme.h"
#include "comm.h"
#include "dem_shell_laws.h"
#include "domain.h"
#include "error.h"
#include "fix_dem_shell_history.h"
#include "fix_dem_shell_poisson.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace DEMShell;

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
constexpr char HISTORY_ID[] = "DEMSHELL_HISTORY_SYNC";
}    // namespace

/* ---------------------------------------------------------------------- */

BondDEMShell::BondDEMShell(LAMMPS *_lmp) :
    Bond(_lmp), youngs(nullptr), poisson(nullptr), thickness(nullptr), width(nullptr),
    damping(nullptr), offset(nullptr), frame_normal(nullptr), plasticity(nullptr), section(nullptr),
    r0_max(nullptr), cell_consistent(nullptr), drilling(nullptr), normal_name("normal"), normal_index(-1), contact_after_break(false),
    nan_guard(true), timestep_warn(false), nonfinite_seen(false), critical_dt(0.0),
    gershgorin_dt(0.0), estimate_pending(false), report_pending(false), contact_scratch(nullptr),
    history(nullptr), fracture(_lmp), poisson_fix(nullptr), cells_any(false), cell_slot(0)
{
  partial_flag = 1;
  writedata = 1;
  single_extra = NEXTRA;
  svector = new double[NEXTRA];
}

/* ---------------------------------------------------------------------- */

BondDEMShell::~BondDEMShell()
{
  // another bond style replaces this one: its history store must not outlive it
  if (modify && history && modify->get_fix_by_id(HISTORY_ID) == history)
    modify->delete_fix(HISTORY_ID);
  delete[] svector;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(youngs);
    memory->destroy(poisson);
    memory->destroy(thickness);
    memory->destroy(width);
    memory->destroy(offset);
    memory->destroy(damping);
    memory->destroy(r0_max);
    memory->destroy(cell_consistent);
    memory->destroy(drilling);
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
  memory->create(offset, np1, "bond:offset");
  memory->create(damping, np1, "bond:damping");
  memory->create(r0_max, np1, "bond:r0_max");
  memory->create(cell_consistent, np1, "bond:cell_consistent");
  memory->create(drilling, np1, "bond:drilling");
  memory->create(frame_normal, np1, 3, "bond:frame_normal");
  section = (Section *) memory->smalloc(np1 * sizeof(Section), "bond:section");
  plasticity = (Plasticity *) memory->smalloc(np1 * sizeof(Plasticity), "bond:plasticity");
  for (int i = 0; i < np1; i++) {
    setflag[i] = 0;
    r0_max[i] = 0.0;
    offset[i] = 0.0;
    cell_consistent[i] = 0;
    drilling[i] = 1.0;
    frame_normal[i][0] = frame_normal[i][1] = frame_normal[i][2] = 0.0;
    plasticity[i] = Plasticity{};
  }
}

/* ----------------------------------------------------------------------
   bond_style dem/shell [normals NAME] [contact yes|no] [nanguard yes|no]
                        [timestep_limit error|warn]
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
    } else if (strcmp(arg[iarg], "timestep_limit") == 0) {
      if (iarg + 1 >= narg)
        utils::missing_cmd_args(FLERR, "bond_style dem/shell timestep_limit", error);
      const std::string choice = arg[iarg + 1];
      if (choice != "error" && choice != "warn")
        error->all(FLERR,
                   "bond_style dem/shell timestep_limit {}: expected 'error' (a time step above "
                   "the estimated critical step stops the run) or 'warn'",
                   choice);
      timestep_warn = choice == "warn";
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Unknown bond_style dem/shell keyword '{}': expected 'normals', 'contact', "
                 "'nanguard' or 'timestep_limit'",
                 arg[iarg]);
    }
  }
  // as early as possible, so that thermo_style can name its fracture energy before a run
  if (domain->box_exist) attach_history();
}

/* ----------------------------------------------------------------------
   the history store, an internal fix (which also counts fracture energy)
------------------------------------------------------------------------- */

void BondDEMShell::attach_history()
{
  history = dynamic_cast<FixDEMShellHistory *>(modify->get_fix_by_id(HISTORY_ID));
  if (!history)
    history = dynamic_cast<FixDEMShellHistory *>(
        modify->add_fix(fmt::format("{} all DEMSHELL_HISTORY_SYNC", HISTORY_ID)));
  history->attach(&fracture, [this] { return dissipated_work_total(); });
}

/* ----------------------------------------------------------------------
   the work the intact bonds' plastic laws have dissipated, as of their last evaluation,
   summed over the ranks: each bond once (newton_bond off keeps it at both of its atoms)
------------------------------------------------------------------------- */

double BondDEMShell::dissipated_work_total()
{
  history->write_back();
  const double share = force->newton_bond ? 1.0 : 0.5;
  double local = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const int type = atom->bond_type[i][m];
      if (type <= 0) continue;
      const double *ref = history->slot(i, m);
      if (ref[REF_D0] == 0.0) continue;    // not evaluated yet
      const Plasticity &pl = plasticity[type];
      with_law(pl.law, [&](auto law) {
        using Law = decltype(law);
        if constexpr (Law::plastic) local += share * dissipated_work<Law>(section[type].law, pl, ref);
      });
    }
  double total = 0.0;
  MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  return total;
}

/* ----------------------------------------------------------------------
   bond_coeff T E nu h width [damping zeta] [plastic LAW ...] [LAW keywords]
              [fracture eps_f|no] [normal nx ny nz] [offset e]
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
  if (!(E > 0.0) || !std::isfinite(E))
    error->all(FLERR, "bond_coeff dem/shell: Young's modulus E = {} must be finite and > 0", E);
  if (!(nu > -1.0 && nu < 0.5))
    error->all(FLERR, "bond_coeff dem/shell: Poisson ratio nu = {} must lie in (-1, 0.5)", nu);
  if (!(h > 0.0) || !std::isfinite(h))
    error->all(FLERR, "bond_coeff dem/shell: thickness h = {} must be finite and > 0", h);
  if (!(db > 0.0) || !std::isfinite(db))
    error->all(FLERR, "bond_coeff dem/shell: section width = {} must be finite and > 0", db);

  double damping_ratio = 0.0;
  double centroid = 0.0;                       // the strip's centroid off the link
  bool consistent_cells = false;
  double drilling_share = 1.0;
  double fixed_normal[3] = {0.0, 0.0, 0.0};    // zero: from the atoms' normals
  Plasticity pl{};
  bool fracture_given = false;
  // the law first, so that its keywords may stand anywhere
  for (int k = 5; k + 1 < narg; k++)
    if (strcmp(arg[k], "plastic") == 0) {
      pl.law = plastic_law(arg[k + 1]);
      if (pl.law < 0)
        error->all(FLERR, "bond_coeff dem/shell: unknown plastic law '{}', expected {}",
                   arg[k + 1], plastic_law_names());
      break;
    }
  CoeffReader in(lmp, narg, arg, 5);
  while (in.more()) {
    const std::string key = in.word("bond_coeff dem/shell");
    if (key == "damping") {
      damping_ratio = in.non_negative("bond_coeff dem/shell damping", "damping ratio");
    } else if (key == "plastic") {
      in.word("bond_coeff dem/shell plastic");    // the law, found above
      with_law(pl.law, [&](auto law) { law.parse(in, E, pl); });
    } else if (key == "fracture") {
      const char *value = in.word("bond_coeff dem/shell fracture");
      pl.eps_f = 0.0;
      if (strcmp(value, "no") != 0) {
        pl.eps_f = in.value(value);
        if (!(pl.eps_f > 0.0) || !std::isfinite(pl.eps_f))
          in.fail(fmt::format("fracture strain = {} must be finite and > 0", value));
      }
      fracture_given = true;
    } else if (key == "normal") {
      const char *usage = "bond_coeff dem/shell normal nx ny nz";
      const char *words[3];
      // utils::numeric refuses non-numbers and values out of range
      for (int k = 0; k < 3; k++) fixed_normal[k] = in.value(words[k] = in.word(usage));
      const double len = norm3(fixed_normal);
      if (!(len > 0.0))
        in.fail(fmt::format("normal ({} {} {}) must be a non-zero vector (the shell normal of "
                            "this type's bonds)",
                            words[0], words[1], words[2]));
      for (double &c : fixed_normal) c /= len;
    } else if (key == "offset") {
      const char *value = in.word("bond_coeff dem/shell offset");
      centroid = in.value(value);
      // the centroid of a strip of width db that holds its link lies within db/2 of it
      if (!std::isfinite(centroid) || !(std::fabs(centroid) <= 0.5 * db))
        in.fail(fmt::format("offset {} must be finite and within half the section width "
                            "{} of the link (the strip's centroid along e2)",
                            value, db));
    } else if (key == "cells") {
      const std::string value = in.word("bond_coeff dem/shell cells");
      if (value != "lumped" && value != "consistent")
        in.fail(fmt::format("cells {}: expected 'lumped' (each half cell on its nearer link) "
                            "or 'consistent' (the cell's strain linear across it)",
                            value));
      consistent_cells = value == "consistent";
    } else if (key == "drilling") {
      const char *value = in.word("bond_coeff dem/shell drilling");
      drilling_share = in.value(value);
      // zero would leave the lattice's drilling rotations without stiffness
      if (!(drilling_share > 0.0 && drilling_share <= 1.0))
        in.fail(fmt::format("drilling {} must be > 0 and <= 1 (the share of the strip's own "
                            "in-plane bending kept)",
                            value));
    } else {
      bool taken = false;
      with_law(pl.law, [&](auto law) { taken = law.keyword(key, in, pl); });
      if (!taken && !laws_taking(key).empty())
        in.fail(fmt::format("'{}' applies to {} only", key, laws_taking(key)));
      if (!taken)
        error->all(FLERR,
                   "Unknown bond_coeff dem/shell keyword '{}': expected 'damping', 'plastic', "
                   "{}'fracture', 'normal', 'offset', 'cells' or 'drilling'",
                   key, law_keyword_names());
    }
  }

  bool plastic = false;
  with_law(pl.law, [&](auto law) { plastic = law.plastic; });
  if (plastic && !fracture_given)
    in.fail("a plastic bond type needs 'fracture EPS_F' (fracture strain) or 'fracture no'");
  if (plastic && pl.eps_f > 0.0 && pl.eps_f <= pl.sigma_y / E)
    in.fail(fmt::format("fracture strain {} must exceed the yield strain {}", pl.eps_f,
                        pl.sigma_y / E));
  if (consistent_cells && plastic)
    in.fail("cells consistent needs the elastic law: in plastic flow the coupling's elastic "
            "modulus against the links' tangents would make the cells' stiffness negative");
  if (consistent_cells && pl.eps_f > 0.0)
    in.fail("cells consistent needs 'fracture no': a cell's coupling does not know when its "
            "partner link breaks");
  if (drilling_share != 1.0 && !consistent_cells)
    in.fail(fmt::format("drilling {} needs 'cells consistent': with lumped cells the link's "
                        "in-plane bending spring is its strip's, which nothing else carries",
                        drilling_share));
  if (consistent_cells && centroid != 0.0)
    in.fail("cells consistent and offset are alternatives: the coupling integrates a free "
            "edge's strip where it is");
  with_law(pl.law, [&](auto law) { law.derive(pl); });

  for (int i = ilo; i <= ihi; i++) {
    youngs[i] = E;
    poisson[i] = nu;
    thickness[i] = h;
    width[i] = db;
    offset[i] = centroid;
    cell_consistent[i] = consistent_cells;
    drilling[i] = drilling_share;
    damping[i] = damping_ratio;
    for (int k = 0; k < 3; k++) frame_normal[i][k] = fixed_normal[k];
    plasticity[i] = pl;
    update_section(i);
    setflag[i] = 1;
  }
}

/* ----------------------------------------------------------------------
   type i's coefficients after its type, as bond_coeff reads them (write_data, restart)
------------------------------------------------------------------------- */

std::string BondDEMShell::coeff_text(int i) const
{
  const Plasticity &pl = plasticity[i];
  std::string law;
  bool plastic = false;
  with_law(pl.law, [&](auto entry) {
    law = entry.text(pl);
    plastic = entry.plastic;
  });
  if (plastic || pl.eps_f > 0.0)
    law += pl.eps_f > 0.0 ? fmt::format(" fracture {:.17g}", pl.eps_f) : " fracture no";
  if (norm3(frame_normal[i]) > 0.0)
    law += fmt::format(" normal {:.17g} {:.17g} {:.17g}", frame_normal[i][0], frame_normal[i][1],
                       frame_normal[i][2]);
  if (offset[i] != 0.0) law += fmt::format(" offset {:.17g}", offset[i]);
  if (cell_consistent[i]) law += " cells consistent";
  if (drilling[i] != 1.0) law += fmt::format(" drilling {:.17g}", drilling[i]);
  return fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} damping {:.17g}{}", youngs[i], poisson[i],
                     thickness[i], width[i], damping[i], law);
}

/* ----------------------------------------------------------------------
   section constants of eqs. 2 and 4; in-plane bending of the link's own strip
   (E h db^3/12) completes the lattice: parallel normal springs at spacing db
   carry sum(db y_k^2) of the section, the strip term adds the missing db^3/12 each;
   consistent cells carry that term themselves (a linear strain across each cell), so a
   type with 'drilling' keeps that share of it, as a drilling stiffness
------------------------------------------------------------------------- */

void BondDEMShell::update_section(int i)
{
  const double E = youngs[i], h = thickness[i], db = width[i];
  const double G = E / (2.0 * (1.0 + poisson[i]));
  Section &s = section[i];
  s.law.E = E;
  s.law.nu = poisson[i];
  s.law.h = h;
  s.law.area = db * h;
  s.law.yield_curvature = 2.0 * plasticity[i].sigma_y / (E * h);
  s.nu = poisson[i];
  s.plane_stress = 1.0 / (1.0 - poisson[i] * poisson[i]);
  s.EA = E * db * h;
  s.GA2 = 2.0 * G * db * h;
  s.GJ = G * db * h * h * h / 6.0;
  s.EIb = E * db * h * h * h / 12.0;
  s.EIi = drilling[i] * E * h * db * db * db / 12.0;
  s.law.width = db;
  s.law.inv_EA = 1.0 / s.EA;
  s.law.inv_EIb = 1.0 / s.EIb;
  s.law.EIi = s.EIi;
  s.law.G3 = 3.0 * G;
  s.law.inv_G3 = 1.0 / s.law.G3;
  s.law.twist_shear = 2.0 * h / SQRT3;
  s.law.twist_moment = h * s.law.area / SQRT3;
  s.law.twist_energy = s.law.area / (12.0 * G);
  s.offset = offset[i];
  s.damping_ratio = damping[i];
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

  // the history store holds as many values per bond as the most demanding type needs
  int nhistory = NREF;
  bool fracture_strain = false;
  for (int t = 1; t <= atom->nbondtypes; t++) {
    with_law(plasticity[t].law, [&](auto law) {
      nhistory = std::max(nhistory, law.history_size(plasticity[t]));
    });
    fracture_strain = fracture_strain || plasticity[t].eps_f > 0.0;
  }
  if (fracture_strain && force->newton_bond)
    error->all(FLERR,
               "bond_style dem/shell: bonds that may break need 'newton on off' (newton_bond "
               "off), so that every rank holding a bond breaks it");
  Fix *update_special = nullptr;
  if (contact_after_break) {
    if (!fracture_strain)
      error->all(FLERR, "bond_style dem/shell contact yes: no bond type has a fracture strain");
    if (force->newton_bond)
      error->all(FLERR, "bond_style dem/shell contact yes needs 'newton on off'");
    const std::string id_special = "DEMSHELL_UPDATE_SPECIAL_BONDS";
    update_special = modify->get_fix_by_id(id_special);
    if (!update_special)
      update_special = modify->add_fix(id_special + " all UPDATE_SPECIAL_BONDS");
  }
  fracture.set_contact(update_special);

  cells_any = false;
  for (int t = 1; t <= atom->nbondtypes; t++) cells_any = cells_any || cell_consistent[t];
  if (cells_any && force->newton_bond)
    error->all(FLERR, "bond_coeff dem/shell ... cells consistent needs 'newton on off' "
                      "(newton_bond off), so that every rank holding a bond knows its atoms' "
                      "bonds");
  // the cells' slots follow the laws' history
  cell_slot = nhistory;
  if (cells_any) nhistory += CELL_SLOTS;

  attach_history();
  history->configure(nhistory);

  const auto coupling = modify->get_fix_by_style("^dem/shell/poisson$");
  poisson_fix = coupling.empty() ? nullptr : dynamic_cast<FixDEMShellPoisson *>(coupling.front());

  if (lmp->citeme) lmp->citeme->add(cite_dem_shell);
  estimate_r0_max();
  estimate_pending = report_pending = true;
}

/* ----------------------------------------------------------------------
   largest bond length per type from the current geometry and captured references
------------------------------------------------------------------------- */

void BondDEMShell::estimate_r0_max()
{
  const std::vector<double> longest = longest_bond_per_type();
  for (int t = 1; t <= atom->nbondtypes; t++) r0_max[t] = std::max(r0_max[t], longest[t]);
}

/* ----------------------------------------------------------------------
   largest current bond length per type over all ranks (collective). Only bonds whose
   partner is present count: before the first setup there are no ghost atoms, so the
   result then depends on the decomposition; from a setup on, every bond is seen by a rank
   holding both atoms and the result is the same on any number of ranks.
------------------------------------------------------------------------- */

std::vector<double> BondDEMShell::longest_bond_per_type()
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
  return global;
}

/* ---------------------------------------------------------------------- */

double BondDEMShell::typical_normal_stiffness()
{
  double k = 0.0;
  if (!allocated) return k;
  const std::vector<double> longest = longest_bond_per_type();
  for (int t = 1; t <= atom->nbondtypes; t++)
    if (setflag[t] && longest[t] > 0.0) k = std::max(k, section[t].EA / longest[t]);
  return k;
}

/* ---------------------------------------------------------------------- */

double BondDEMShell::equilibrium_distance(int i)
{
  return r0_max ? r0_max[i] : 0.0;
}

/* ---------------------------------------------------------------------- */

void *BondDEMShell::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "critical_timestep") == 0) return &critical_dt;
  if (strcmp(name, "gershgorin_timestep") == 0) return &gershgorin_dt;
  return nullptr;
}

/* ----------------------------------------------------------------------
   spring state of one bond; svector: strain, shear e2, shear e3, twist, bending,
   in-plane bending, normal force, twist moment, bending moment, in-plane moment, and for
   the plastic laws dissipated work, largest fibre strain, mean plastic strain
------------------------------------------------------------------------- */

double BondDEMShell::single(int type, double /*rsq*/, int i, int j, double &fforce)
{
  fforce = 0.0;
  for (int k = 0; k < NEXTRA; k++) svector[k] = 0.0;
  if (type <= 0) return 0.0;

  // the slots hold the state of the last evaluation once the rows are back
  history->write_back();
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  double *ref = (i < nlocal) ? history->find_slot(i, tag[j]) : nullptr;
  if (!ref && j < nlocal) ref = history->find_slot(j, tag[i]);
  if (!ref || ref[REF_D0] == 0.0) return 0.0;

  int a = i, b = j;
  if (tag[a] > tag[b]) std::swap(a, b);
  double **x = atom->x;
  const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
  // the state at this configuration without committing it: a copy of the history
  std::vector<double> state(ref, ref + history->history_size());
  double fb[3], ta[3], tb[3];
  BondState st{};
  bool broken = false;
  const Plasticity &pl = plasticity[type];
  double ebond = 0.0;
  with_law(pl.law, [&](auto law) {
    using Law = decltype(law);
    ebond = bond_kernel<Law, false, true>(section[type], pl, state.data(), r, atom->quat[a],
                                          atom->quat[b], nullptr, nullptr, fb, ta, tb, &st,
                                          broken);
    if constexpr (Law::plastic) {
      if (!broken) {
        // the state of the step's own evaluation, which saw the Poisson fix's transverse
        // strains (this one does not)
        svector[10] = dissipated_work<Law>(section[type].law, pl, ref);
        svector[11] = ref[H_MAXSTRAIN];
        svector[12] = Law::plastic_strain(pl, ref);
      }
    }
  });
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
  return ebond;
}

/* ----------------------------------------------------------------------
   per type: the largest reference length seen and the coefficients as bond_coeff reads
   them (read_restart parses them again, so that derived data is derived anew); the
   energy of the broken bonds already removed
------------------------------------------------------------------------- */

void BondDEMShell::write_restart(FILE *fp)
{
  const int n = atom->nbondtypes;
  fwrite(&r0_max[1], sizeof(double), n, fp);
  for (int i = 1; i <= n; i++) {
    const std::string text = coeff_text(i);
    const int len = text.size() + 1;
    fwrite(&len, sizeof(int), 1, fp);
    fwrite(text.c_str(), sizeof(char), len, fp);
  }
  // only rank 0 writes (no reduction here): the total as of the last removal
  const double removed = fracture.removed_energy();
  fwrite(&removed, sizeof(double), 1, fp);
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::read_restart(FILE *fp)
{
  allocate();
  const int n = atom->nbondtypes;
  std::vector<double> lengths(n + 1, 0.0);
  if (comm->me == 0) utils::sfread(FLERR, &lengths[1], sizeof(double), n, fp, nullptr, error);
  MPI_Bcast(lengths.data(), n + 1, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= n; i++) {
    int len = 0;
    if (comm->me == 0) utils::sfread(FLERR, &len, sizeof(int), 1, fp, nullptr, error);
    MPI_Bcast(&len, 1, MPI_INT, 0, world);
    std::vector<char> text(len);
    if (comm->me == 0) utils::sfread(FLERR, text.data(), sizeof(char), len, fp, nullptr, error);
    MPI_Bcast(text.data(), len, MPI_CHAR, 0, world);
    std::vector<std::string> words = utils::split_words(fmt::format("{} {}", i, text.data()));
    std::vector<char *> args;
    for (auto &word : words) args.push_back(word.data());
    coeff(static_cast<int>(args.size()), args.data());
  }
  for (int i = 1; i <= n; i++) r0_max[i] = lengths[i];
  double removed = 0.0;
  if (comm->me == 0) {
    utils::sfread(FLERR, &removed, sizeof(double), 1, fp, nullptr, error);
    fracture.restore(removed);    // rank 0 only: the ranks' sum is the total
  }
  if (domain->box_exist) attach_history();
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::write_restart_settings(FILE *fp)
{
  const int len = normal_name.size() + 1;
  fwrite(&len, sizeof(int), 1, fp);
  fwrite(normal_name.c_str(), sizeof(char), len, fp);
  const int flags[3] = {contact_after_break, nan_guard, timestep_warn};
  fwrite(flags, sizeof(int), 3, fp);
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
  int flags[3] = {0, 1, 0};
  if (comm->me == 0) utils::sfread(FLERR, flags, sizeof(int), 3, fp, nullptr, error);
  MPI_Bcast(flags, 3, MPI_INT, 0, world);
  contact_after_break = flags[0] == 1;
  nan_guard = flags[1] == 1;
  timestep_warn = flags[2] == 1;
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::write_data(FILE *fp)
{
  bool history_lost = false;
  for (int i = 1; i <= atom->nbondtypes; i++)
    history_lost = history_lost || plasticity[i].law != 0 || plasticity[i].eps_f > 0.0;
  if (history_lost && comm->me == 0)
    error->warning(FLERR,
                   "write_data keeps the dem/shell bond coefficients but not the per-bond "
                   "reference or plastic state (and bonds broken in the last step are written "
                   "as intact): a run read from this data file starts from the written "
                   "geometry as virgin material; use write_restart to continue a run");
  for (int i = 1; i <= atom->nbondtypes; i++) utils::print(fp, "{} {}\n", i, coeff_text(i));
}

/* ---------------------------------------------------------------------- */

double BondDEMShell::memory_usage()
{
  return Bond::memory_usage() + first_pass.memory_usage() +
      (double) order.bonds.capacity() * sizeof(BondEntry);
}
