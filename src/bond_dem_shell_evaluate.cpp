/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell, evaluating the bonds: after each neighbour-list build their
   evaluation order, history rows and new references; every step the first pass (every
   bond's kinematics, dem_shell_first_pass.h), with the Poisson coupling run by its
   schedule, then the second pass (the material law and the forces, bond by bond,
   dispatched to the law and the options the run uses), and the NaN guard.
------------------------------------------------------------------------- */

#include "bond_dem_shell.h"

#include "atom.h"
#include "dem_shell_laws.h"
#include "error.h"
#include "fix_dem_shell_history.h"
#include "fix_dem_shell_poisson.h"
#include "force.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace DEMShell;

/* ----------------------------------------------------------------------
   after a neighbour-list build: the acting bonds in evaluation order (law by law, in
   atom-ID-pair order, so that each atom sums its bonds in the same order on every rank
   that owns it), their history rows, the references of new bonds, and the first pass's
   ring (with the Poisson coupling, its schedule)
------------------------------------------------------------------------- */

void BondDEMShell::map_bonds()
{
  const int nbondlist = neighbor->nbondlist;
  int **bondlist = neighbor->bondlist;
  const tagint *tag = atom->tag;
  std::vector<BondEntry> by_law[NLAWS];
  for (int n = 0; n < nbondlist; n++) {
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    // the same arithmetic on every rank, whatever the order in the bond list
    if (tag[a] > tag[b]) std::swap(a, b);
    by_law[plasticity[type].law].push_back({n, a, b});
  }
  order.bonds.clear();
  order.begin.assign(NLAWS + 1, 0);
  for (int law = 0; law < NLAWS; law++) {
    auto &list = by_law[law];
    std::sort(list.begin(), list.end(), [&](const BondEntry &p, const BondEntry &q) {
      return std::make_pair(tag[p.a], tag[p.b]) < std::make_pair(tag[q.a], tag[q.b]);
    });
    order.begin[law] = order.size();
    order.bonds.insert(order.bonds.end(), list.begin(), list.end());
  }
  order.begin[NLAWS] = order.size();

  history->map(order.bonds);
  // a bond without a reference is new: its reference is the geometry it is first seen in
  for (int p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order.bonds[p];
    double *ref = history->row(p);
    if (ref[REF_D0] == 0.0) capture_reference(bondlist[n][2], a, b, ref);
  }
  if (poisson_fix)
    poisson_fix->schedule.map(lmp, order, first_pass, poisson_fix->sums);
  else
    first_pass.resize(CHUNK);
  if (cells_any) map_cells();
}

/* ----------------------------------------------------------------------
   reference state of bond a-b (a = lower tag)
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
  for (int k = NREF; k < history->history_size(); k++) ref[k] = 0.0;
  const Plasticity &pl = plasticity[type];
  with_law(pl.law, [&](auto law) { law.init_history(pl, section[type].law, d0, ref); });
}

/* ---------------------------------------------------------------------- */

FirstPassInputs BondDEMShell::first_pass_inputs() const
{
  // the offsets only where a type has one: the others' first pass does not stage them
  bool offsets = false;
  for (int t = 1; t <= atom->nbondtypes; t++) offsets = offsets || offset[t] != 0.0;
  const bool symmetric =
      poisson_fix && poisson_fix->transverse == DEMShell::PoissonTransverse::SYMMETRIC;
  return {atom->x, atom->quat, neighbor->bondlist, order.bonds.data(), history->data(),
          history->history_size(), frame_normal, offsets ? offset : nullptr,
          symmetric ? width : nullptr};
}

/* ---------------------------------------------------------------------- */

void BondDEMShell::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (history->stale()) map_bonds();

  bool damp = false;
  for (int t = 1; t <= atom->nbondtypes; t++) damp = damp || (damping[t] > 0.0);
  const int flags = (evflag ? 1 : 0) | (force->newton_bond ? 2 : 0) | (poisson_fix ? 4 : 0);

  // new bonds' cells, in a step that built the lists (all ranks at once)
  if (cells_any && neighbor->ago == 0) find_cell_partners();

  history->modified();
  const FirstPassInputs in = first_pass_inputs();
  if (poisson_fix) {
    const Transverse *means = poisson_fix->schedule.transverse_means();
    poisson_fix->schedule.run(lmp, poisson_fix, in, first_pass, poisson_fix->sums,
                              [&](int lo, int hi) { eval_range(lo, hi, damp, flags, means); });
  } else {
    for (int lo = 0; lo < order.size(); lo += CHUNK) {
      const int hi = std::min(lo + CHUNK, order.size());
      first_pass.range<false>(in, lo, hi);
      eval_range(lo, hi, damp, flags, nullptr);
    }
  }
  if (cells_any) couple_cells();
  if (nan_guard) check_finite();
  if (report_pending && update->setupflag) {
    // all atoms move, unless a fix dem/shell/timestep has estimated for its group
    if (estimate_pending) estimate_timestep(1);
    report_timestep();
  }
}

/* ----------------------------------------------------------------------
   evaluate the bonds at evaluation positions [begin, end), law by law; `means`: the
   Poisson coupling's transverse means (position & TRANSVERSE_MASK)
------------------------------------------------------------------------- */

void BondDEMShell::eval_range(int begin, int end, bool damp, int flags, const Transverse *means)
{
  for (int law = 0; law < NLAWS; law++) {
    const int lo = std::max(begin, order.begin[law]), hi = std::min(end, order.begin[law + 1]);
    if (lo >= hi) continue;
    with_law(law, [&](auto entry) {
      if (damp)
        eval_flags<decltype(entry), true>(flags, lo, hi, means);
      else
        eval_flags<decltype(entry), false>(flags, lo, hi, means);
    });
  }
}

/* ---------------------------------------------------------------------- */

template <class Law, bool DAMP>
void BondDEMShell::eval_flags(int flags, int begin, int end, const Transverse *means)
{
  switch (flags) {
    case 0: eval<Law, DAMP, 0, 0, false>(begin, end, means); break;
    case 1: eval<Law, DAMP, 1, 0, false>(begin, end, means); break;
    case 2: eval<Law, DAMP, 0, 1, false>(begin, end, means); break;
    case 3: eval<Law, DAMP, 1, 1, false>(begin, end, means); break;
    case 4: eval<Law, DAMP, 0, 0, true>(begin, end, means); break;
    case 5: eval<Law, DAMP, 1, 0, true>(begin, end, means); break;
    case 6: eval<Law, DAMP, 0, 1, true>(begin, end, means); break;
    default: eval<Law, DAMP, 1, 1, true>(begin, end, means);
  }
}

namespace {
// DEMSHELL_LANE_BLOCKS=0 in the environment: eval_lanes takes every bond's law bond by bond
// (ludwik_law), which ludwik_lanes must reproduce bit for bit (tests/test_ludwik_lanes.py)
bool lane_blocks_enabled()
{
  static const bool enabled = [] {
    const char *value = std::getenv("DEMSHELL_LANE_BLOCKS");
    return !(value && std::string(value) == "0");
  }();
  return enabled;
}
}    // namespace

/* ----------------------------------------------------------------------
   second pass: the material law and the forces of the bonds at positions [begin, end),
   bond by bond, from their first-pass kinematics; a law with lane_blocks takes up to
   four bonds' laws at once (eval_lanes)
------------------------------------------------------------------------- */

template <class Law, bool DAMP, int EVFLAG, int NEWTON_BOND, bool POISSON>
void BondDEMShell::eval(int begin, int end, const Transverse *means)
{
  double **x = atom->x, **f = atom->f, **torque = atom->torque;
  double **v = atom->v, **omega = atom->omega;
  const double *rmass = atom->rmass, *radius = atom->radius;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  int **bondlist = neighbor->bondlist;
  const BondBlock *ring = first_pass.ring();
  const int ring_mask = first_pass.mask();
  double *const rows = history->data();
  const size_t nhistory = history->history_size();
  /* NaN guard: every input and intermediate of a bond enters the first space component
     of its force and of both torques (the mid frame's matrix mixes all components), and
     x * 0 is 0 for finite x, NaN otherwise: one add per bond, no branch */
  double poison = 0.0;

  auto motions = [&](int a, int b, Motion &ma, Motion &mb) {
    ma = {v[a], omega[a], rmass[a], sphere_inertia(rmass[a], radius[a])};
    mb = {v[b], omega[b], rmass[b], sphere_inertia(rmass[b], radius[b])};
  };
  auto check_overturned = [&](const Kinematics &kin, int a, int b, int type) {
    if (kin.overturned)
      error->one(FLERR,
                 "bond_style dem/shell: the bond between atoms {} and {} has turned by more "
                 "than 4 pi/3 (relative rotation {} rad) at step {}, which a bond cannot "
                 "represent; give its type {} a fracture strain, so that such bonds break, or "
                 "refine the mesh",
                 tag[a], tag[b], norm3(kin.th), update->ntimestep, type);
  };
  // the bond's force and torques to its atoms, and its tallies
  auto apply = [&](int a, int b, const double *r, double ebond, const double *fb,
                   const double *ta, const double *tb) {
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
  };

  if constexpr (Law::lane_blocks) {
    eval_lanes<Law, DAMP, EVFLAG, POISSON>(begin, end, means, motions, check_overturned, apply);
  } else {
    double fb[3], ta[3], tb[3];
    Motion ma{}, mb{};
    for (int position = begin; position < end; position++) {
      const auto &[n, a, b] = order.bonds[position];
      const int type = bondlist[n][2];
      if (type <= 0) continue;
      double *ref = rows + position * nhistory;

      const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
      Kinematics kin;
      slot_block(ring, position & ring_mask).kinematics(slot_lane(position & ring_mask), kin);
      const Transverse *tr =
          POISSON ? &means[position & PoissonSchedule::TRANSVERSE_MASK] : nullptr;
      if (DAMP) motions(a, b, ma, mb);
      bool broken = false;
      const double ebond = bond_response<Law, DAMP, false, POISSON, EVFLAG != 0>(
          section[type], plasticity[type], ref, kin, r, tr, &ma, &mb, fb, ta, tb, nullptr,
          broken);
      if (broken) {
        // counted once over the ranks
        fracture.break_bond(order.bonds[position], a < nlocal ? ebond : 0.0);
        continue;
      }
      check_overturned(kin, a, b, type);
      apply(a, b, r, ebond, fb, ta, tb);
    }
  }
  if (nan_guard && poison != 0.0) nonfinite_seen = true;
}

/* ----------------------------------------------------------------------
   the bonds at positions [begin, end) four at a time: each bond's strains (and breaks)
   in order, then the laws of the bonds whose types match the block's first
   (ludwik_lanes_match) at once, the others' bond by bond, then each bond's forces in
   order. Every bond gets the arithmetic of bond_response (see dem_shell_ludwik_lanes.h),
   and the atoms their forces in the same order.
------------------------------------------------------------------------- */

template <class Law, bool DAMP, int EVFLAG, bool POISSON, class Motions, class Overturned,
          class Apply>
void BondDEMShell::eval_lanes(int begin, int end, const Transverse *means, Motions &motions,
                              Overturned &check_overturned, Apply &apply)
{
  double **x = atom->x;
  const int nlocal = atom->nlocal;
  int **bondlist = neighbor->bondlist;
  const BondBlock *ring = first_pass.ring();
  const int ring_mask = first_pass.mask();
  double *const rows = history->data();
  const size_t nhistory = history->history_size();
  const bool vector_law = lane_blocks_enabled();
  // idle lanes' fibre states (never yield: zero strain, virgin)
  alignas(32) double scratch[2 * MAX_LAYERS] = {};

  // what the force phase needs of each bond (its kinematics it reads from the ring again)
  struct Lane {
    SpringStrains strains;
    Resultants res;
    double r[3];
    double *ref;
    int position, a, b, type;
  };
  Lane lane[LANES];
  double fb[3], ta[3], tb[3];
  Motion ma{}, mb{};

  for (int block = begin; block < end; block += LANES) {
    const int count = std::min(LANES, end - block);
    int nacting = 0;
    LudwikLanes in;
    in.stretch = in.theta = splat4(0.0);
    in.inv_d0 = splat4(1.0);
    in.active = Mask4{0, 0, 0, 0};
    for (int l = 0; l < LANES; l++) in.layer[l] = scratch;
    int leader = -1;    // the lane whose type the block's lanes match

    for (int l = 0; l < count; l++) {
      const int position = block + l;
      const auto &[n, a, b] = order.bonds[position];
      const int type = bondlist[n][2];
      if (type <= 0) continue;
      Lane &it = lane[nacting];
      it.ref = rows + position * nhistory;
      it.position = position;
      it.a = a;
      it.b = b;
      it.type = type;
      for (int c = 0; c < 3; c++) it.r[c] = x[b][c] - x[a][c];
      Kinematics kin;
      slot_block(ring, position & ring_mask).kinematics(slot_lane(position & ring_mask), kin);
      const Transverse *tr =
          POISSON ? &means[position & PoissonSchedule::TRANSVERSE_MASK] : nullptr;
      const Section &sec = section[type];
      const Plasticity &pl = plasticity[type];
      double taken;
      if (bond_strains<Law, POISSON>(sec, pl, it.ref, kin, tr, it.strains, fb, ta, tb, taken)) {
        // counted once over the ranks
        fracture.break_bond(order.bonds[position], a < nlocal ? taken : 0.0);
        continue;
      }
      check_overturned(kin, a, b, type);
      const bool joins = vector_law && ludwik_lanes_apply(pl) &&
          (leader < 0 ||
           ludwik_lanes_match(section[lane[leader].type].law, plasticity[lane[leader].type],
                              sec.law, pl));
      if (joins) {
        if (leader < 0) leader = nacting;
        in.stretch[nacting] = it.strains.u;
        in.theta[nacting] = it.strains.theta;
        in.inv_d0[nacting] = it.strains.inv_d0;
        in.layer[nacting] = it.ref + H_LAYERS;
        in.active[nacting] = -1;
      } else {
        it.res = law_resultants<Law, POISSON>(sec, pl, it.ref, kin, tr, it.strains);
      }
      nacting++;
    }

    if (leader >= 0) {
      const int type = lane[leader].type;
      Vec4 normal, moment;
      ludwik_lanes(section[type].law, plasticity[type], in, normal, moment);
      for (int l = 0; l < nacting; l++)
        if (in.active[l])
          lane[l].res = ludwik_section_resultants(section[lane[l].type].law, lane[l].strains.d0,
                                                  normal[l], moment[l]);
    }

    for (int l = 0; l < nacting; l++) {
      const Lane &it = lane[l];
      Kinematics kin;
      slot_block(ring, it.position & ring_mask).kinematics(slot_lane(it.position & ring_mask), kin);
      if (DAMP) motions(it.a, it.b, ma, mb);
      const double ebond = bond_forces<Law, DAMP, false, EVFLAG != 0>(
          section[it.type], plasticity[it.type], it.ref, kin, it.r, it.strains, it.res, &ma,
          &mb, fb, ta, tb, nullptr);
      apply(it.a, it.b, it.r, ebond, fb, ta, tb);
    }
  }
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
  std::vector<double> state(history->history_size());
  for (int p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order.bonds[p];
    const int type = neighbor->bondlist[n][2];
    if (type <= 0) continue;
    const double *ref = history->row(p);
    std::copy(ref, ref + state.size(), state.begin());
    const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    double fb[3] = {}, ta[3] = {}, tb[3] = {};
    bool broken = false;
    const Plasticity &pl = plasticity[type];
    with_law(pl.law, [&](auto law) {
      bond_kernel<decltype(law), false, false>(section[type], pl, state.data(), r, quat[a],
                                               quat[b], nullptr, nullptr, fb, ta, tb, nullptr,
                                               broken);
    });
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
