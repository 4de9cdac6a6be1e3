/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The Poisson coupling's schedule, see dem_shell_poisson_schedule.h.
------------------------------------------------------------------------- */

#include "dem_shell_poisson_schedule.h"

#include "atom.h"
#include "comm.h"
#include "dem_shell_tangent.h"
#include "fix_dem_shell_poisson.h"
#include "force.h"
#include "lammps.h"
#include "neighbor.h"

#include <algorithm>
#include <limits>

using namespace LAMMPS_NS;

namespace DEMShell {

namespace {
// an atom's running sums over its links of t t^T, eps t t^T and kappa t t^T (each a
// diagonal and an off-diagonal 4-vector, see PoissonSums), added link by link
struct LinkSums {
  Vec4 dirs = {}, dirs_off = {}, eps = {}, eps_off = {}, kappa = {}, kappa_off = {};

  DEMSHELL_INLINE void add(const Vec4 &tt, const Vec4 &tt_off, double link_eps, double link_kappa)
  {
    dirs += tt;
    dirs_off += tt_off;
    eps += link_eps * tt;
    eps_off += link_eps * tt_off;
    kappa += link_kappa * tt;
    kappa_off += link_kappa * tt_off;
  }

  DEMSHELL_INLINE void store(double *sums) const
  {
    using namespace PoissonSums;
    store4(sums + DIRS, dirs);
    store4(sums + DIRS + OFF_DIAGONAL, dirs_off);
    store4(sums + EPS_DIRS, eps);
    store4(sums + EPS_DIRS + OFF_DIAGONAL, eps_off);
    store4(sums + KAPPA_DIRS, kappa);
    store4(sums + KAPPA_DIRS + OFF_DIAGONAL, kappa_off);
  }
};

// symmetric transverse strains: 1 / an atom's links' total area, the trace of its first
// sum (diagonal d), lane by lane; zero for an atom without links
DEMSHELL_INLINE Vec4 inverse_area(const Vec4 *d)
{
  const Vec4 area = d[0] + d[1] + d[2];
  const Mask4 some = area > 0.0;
  return select4(some, 1.0 / select4(some, area, Vec4{1.0, 1.0, 1.0, 1.0}), Vec4{});
}
}    // namespace

/* ----------------------------------------------------------------------
   what a bond's weighted sums are scaled by: with the mean, 1 / its transverse weight;
   with the symmetric strains 1 (the atoms' parts are scaled by their areas); zero where
   it has no transverse link (no division by zero, also in discarded lanes of trapping
   builds)
------------------------------------------------------------------------- */

Vec4 PoissonSchedule::transverse_scale(const Vec4 &weight, const Mask4 &present) const
{
  const Vec4 one = {1.0, 1.0, 1.0, 1.0}, none = {};
  if (symmetric()) return select4(present, one, none);
  return select4(present, 1.0 / select4(present, weight, one), none);
}

/* ----------------------------------------------------------------------
   the evaluation positions of each summing atom's bonds (local atoms; with newton_bond
   on also ghosts, whose partial sums go back to their owners), in ascending order,
   which is the order of the bonds' atom-ID pairs within each law. With newton_bond off,
   also the schedule of run(): the atoms bonded to a ghost atom (whose sums other ranks,
   or periodic images, need) and their bonds, done first; and the gates of the pipeline
   over the others. Then the rings (size_rings), and the atoms' links as slots
------------------------------------------------------------------------- */

void PoissonSchedule::map(LAMMPS *lmp, const EvaluationOrder &order, FirstPass &first_pass,
                          double **sums)
{
  Atom *atom = lmp->atom;
  newton_bond = lmp->force->newton_bond != 0;
  nlocal = atom->nlocal;
  nbonds = order.size();
  const int natoms = newton_bond ? nlocal + atom->nghost : nlocal;
  const std::vector<BondEntry> &bonds = order.bonds;
  links_first.assign(natoms + 1, 0);
  for (const auto &bond : bonds)
    for (const int i : {bond.a, bond.b})
      if (i < natoms) links_first[i + 1]++;
  for (int i = 0; i < natoms; i++) links_first[i + 1] += links_first[i];
  links_of_atom.resize(links_first[natoms]);
  end_of_link.resize(links_first[natoms]);
  std::vector<int> fill(links_first.begin(), links_first.end() - 1);
  for (int p = 0; p < nbonds; p++)
    for (const int end : {0, 1}) {
      const int i = end ? bonds[p].b : bonds[p].a;
      if (i >= natoms) continue;
      end_of_link[fill[i]] = end;
      links_of_atom[fill[i]++] = p;
    }

  // the tangent weights' gathers take each link's tilt at its atom and, when its sums are
  // whole, weight the link there
  const bool gathers_weights = weights == PoissonWeights::TANGENT && !newton_bond;
  if (weights == PoissonWeights::TANGENT)
    position_of_link = links_of_atom;
  else
    position_of_link.clear();
  tilts_stale = true;
  end_weights.assign(gathers_weights ? static_cast<size_t>(nbonds) * 2 * LANES : 0, 0.0);
  weights_gathered.assign((nbonds + LANES - 1) / LANES, gathers_weights);
  for (int p = 0; p < nbonds; p++)
    if (bonds[p].a >= nlocal || bonds[p].b >= nlocal) weights_gathered[p / LANES] = 0;
  int most_links = 0;
  for (int i = 0; i < natoms; i++) most_links = std::max(most_links, links_first[i + 1] - links_first[i]);
  link_directions.resize(3 * ((most_links + LANES - 1) / LANES));

  early_atom.assign(nlocal, 0);
  early_atoms.clear();
  early_links.clear();
  atom_gate.clear();
  bond_gate.clear();
  if (!newton_bond) {
    std::vector<char> early_link(nbonds, 0);
    for (const auto &bond : bonds)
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
      for (const int i : {bonds[p].a, bonds[p].b})
        if (i < nlocal && !early_atom[i]) gate = std::max(gate, i + 1);
      bond_gate[p] = gate;
    }
  }
  size_rings(order, first_pass);

  // the slots the atoms gather from: an early atom's links in the early buffer (all its
  // links are early), every other atom's in the ring
  std::vector<int> early_slot(nbonds, -1);
  for (size_t k = 0; k < early_links.size(); k++) early_slot[early_links[k]] = k;
  for (int i = 0; i < natoms; i++)
    for (int m = links_first[i]; m < links_first[i + 1]; m++)
      links_of_atom[m] = (i < nlocal && early_atom[i]) ? early_slot[links_of_atom[m]]
                                                       : links_of_atom[m] & first_pass.mask();
  early_blocks.resize((early_links.size() + LANES - 1) / LANES);

  sum_rows.resize(nlocal + atom->nghost);
  for (int i = 0; i < nlocal + atom->nghost; i++)
    sum_rows[i] = (newton_bond || i >= nlocal || early_atom[i])
        ? sums[i]
        : &sum_ring[static_cast<size_t>(i & sum_mask) * PoissonSums::NSUM];
}

/* ----------------------------------------------------------------------
   sizes of the rings: the largest number of consecutive positions whose first-pass
   results, and of consecutive atoms whose sums, the pipeline holds at once, found by
   running its schedule; with newton_bond on (no pipeline) every bond's results
------------------------------------------------------------------------- */

void PoissonSchedule::size_rings(const EvaluationOrder &order, FirstPass &first_pass)
{
  const std::vector<BondEntry> &bonds = order.bonds;
  int kin_span = std::max(nbonds, 1), atom_span = 1;
  if (!newton_bond) {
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
      for (const int i : {bonds[p].a, bonds[p].b})
        if (i < nlocal && !early_atom[i]) lowest = std::min(lowest, i);
      first_atom[p] = lowest;
    }
    kin_span = 1;
    int passed = 0, gathered = 0, done = 0;
    while (done < nbonds) {
      const int stop = std::min(passed + CHUNK, nbonds);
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
  first_pass.resize(kin_span);
  int atoms = 1;
  while (atoms < atom_span) atoms *= 2;
  sum_mask = newton_bond ? 0 : atoms - 1;
  sum_ring.resize(newton_bond ? 0 : (sum_mask + 1) * PoissonSums::NSUM);
}

/* ----------------------------------------------------------------------
   atom i's sums over its links (first-pass results in links, at the slots
   links_of_atom gives), in ascending evaluation position, accumulated in registers and
   written once to sums. Not inlined, so that every atom is summed by the same
   instructions wherever it comes in the pipeline.
------------------------------------------------------------------------- */

__attribute__((noinline)) void PoissonSchedule::gather_links(int i, const BondBlock *links,
                                                             double *sums) const
{
  LinkSums sum;
  for (int m = links_first[i]; m < links_first[i + 1]; m++) {
    const double *row = slot_block(links, links_of_atom[m]).links[slot_lane(links_of_atom[m])];
    sum.add(load4(row), load4(row + 4), row[BondBlock::LINK_EPS], row[BondBlock::LINK_KAPPA]);
  }
  sum.store(sums);
}

/* ----------------------------------------------------------------------
   atom i's sums (newton_bond off: its links are all here) with the weighting in use
------------------------------------------------------------------------- */

void PoissonSchedule::gather(int i, const BondBlock *links, double *sums)
{
  if (weights == PoissonWeights::CHORD) {
    gather_links(i, links, sums);
    return;
  }
  gather_tangent(i, links, sums);
}

/* ----------------------------------------------------------------------
   tangent weights: each local atom's reference normal n0, in its body frame, once: the
   unit mean of its acting links' reference normals p e3 (bond types that follow the
   shell normals), added in ascending evaluation position (with newton_bond off, all the
   atom's links, the same on every rank; with it on, ghosts' partial sums are added by
   reverse communication); n0 stays while the atom lives (broken links still count: it is
   the reference surface's), moves with the atom and is in restart files. Then the ghost
   atoms' from their owners; in every evaluation in a step that built the lists
------------------------------------------------------------------------- */

void PoissonSchedule::update_reference_normals(LAMMPS *lmp, FixDEMShellPoisson *coupling,
                                               const FirstPassInputs &in)
{
  // the ghost atoms change only where the lists are built (all ranks at once)
  if (weights != PoissonWeights::TANGENT || lmp->neighbor->ago != 0) return;
  tilts_stale = true;
  Atom *atom = lmp->atom;
  const int nall = atom->nlocal + atom->nghost;
  const int natoms = newton_bond ? nall : nlocal;
  double **sum = coupling->sums;    // as scratch: 3 values per atom
  for (int i = 0; i < nall; i++) sum[i][0] = sum[i][1] = sum[i][2] = 0.0;
  for (int p = 0; p < nbonds; p++) {
    const auto &[n, a, b] = in.bonds[p];
    const int type = in.bondlist[n][2];
    if (type <= 0 || !follows_shell_normals(in, type)) continue;
    const double *ref = in.history + static_cast<size_t>(p) * in.nhistory;
    for (const int end : {0, 1}) {
      const int i = end ? b : a;
      if (i >= natoms) continue;
      double frame[3][3];
      quat_to_mat(ref + (end ? REF_PB : REF_PA), frame);
      for (int c = 0; c < 3; c++) sum[i][c] += frame[c][2];
    }
  }
  coupling->comm_mode = FixDEMShellPoisson::Comm::REFERENCE_NORMALS;
  if (newton_bond) lmp->comm->reverse_comm(coupling);
  double **n0 = coupling->reference_normal;
  for (int i = 0; i < nlocal; i++) {
    const double length = norm3(sum[i]);
    if (n0[i][3] != 0.0 || !(length > 0.0)) continue;
    for (int c = 0; c < 3; c++) n0[i][c] = sum[i][c] / length;
    n0[i][3] = 1.0;
  }
  lmp->comm->forward_comm(coupling);
  coupling->comm_mode = FixDEMShellPoisson::Comm::SUMS;
}

/* ----------------------------------------------------------------------
   tangent weights: every link's tilt at its two atoms, n0 . p e1 (the reference chord
   and normal in the atom's body frame, constants of the reference geometry)
------------------------------------------------------------------------- */

void PoissonSchedule::make_tilts(const FirstPassInputs &in)
{
  tilts.assign(static_cast<size_t>(nbonds) * 2 * LANES, 0.0);
  for (int p = 0; p < nbonds; p++) {
    const auto &[n, a, b] = in.bonds[p];
    const bool acts = in.bondlist[n][2] > 0;
    const double *ref = in.history + static_cast<size_t>(p) * in.nhistory;
    for (const int end : {0, 1}) {
      double frame[3][3];
      quat_to_mat(ref + (end ? REF_PB : REF_PA), frame);
      const double chord[3] = {frame[0][0], frame[1][0], frame[2][0]};
      const double *n0 = reference_normal[end ? b : a];
      const TangentTilt<double> tilt = tangent_tilt(acts ? dot3(n0, chord) : 0.0);
      double *row = &tilts[(2 * static_cast<size_t>(p) + end) * LANES];
      row[0] = tilt.s;
      row[1] = tilt.g_minus_1;
      row[2] = tilt.inv_g;
    }
  }
  tilts_stale = false;
}

/* ----------------------------------------------------------------------
   tangent weights: atom i's reference normal as it carries it now, q_i n0 (zero for an
   atom without one)
------------------------------------------------------------------------- */

inline void PoissonSchedule::atom_normal(int i, double *n) const
{
  rotate_by(quat[i], reference_normal[i], n);
}

/* ----------------------------------------------------------------------
   tangent weights: atom i's sums of t t^T, eps t t^T and kappa t t^T over its links with
   t the link's tangent-plane direction at i (dem_shell_tangent.h), from the atom's
   normal and the links' tilts; the directions of four links at once (a vector lane each,
   the arithmetic of one), added in ascending evaluation position, written once. With
   newton_bond off the sums are whole here: then also each link's (I - u u^T) : S
   (transverse_tangent's arithmetic), for the transverse means
------------------------------------------------------------------------- */

__attribute__((noinline)) void PoissonSchedule::gather_tangent(int i, const BondBlock *links,
                                                               double *sums)
{
  using namespace PoissonSums;
  double normal[3];
  atom_normal(i, normal);
  const Vec4 n[3] = {splat4(normal[0]), splat4(normal[1]), splat4(normal[2])};
  LinkSums sum;
  const int first = links_first[i], last = links_first[i + 1];
  for (int m0 = first; m0 < last; m0 += LANES) {
    const int count = std::min(LANES, last - m0);
    Vec4 t[3], c[3], tilt_rows[LANES], tilt[LANES], area;
    for (int l = 0; l < LANES; l++) {
      const int m = m0 + std::min(l, count - 1);    // spare lanes repeat the last link
      const BondBlock &block = slot_block(links, links_of_atom[m]);
      const int lane = slot_lane(links_of_atom[m]), end = end_of_link[m];
      for (int k = 0; k < 3; k++) {
        t[k][l] = block.t[k][lane];
        c[k][l] = block.carried_e1[end][k][lane];
      }
      area[l] = block.area[lane];
      tilt_rows[l] = load4(&tilts[(2 * static_cast<size_t>(position_of_link[m]) + end) * LANES]);
    }
    transpose4(tilt_rows, tilt);
    Vec4 *u = &link_directions[3 * ((m0 - first) / LANES)];
    tangent_direction(t, c, n, TangentTilt<Vec4>{tilt[0], tilt[1], tilt[2]}, u);
    // per link: u u^T's diagonal and off-diagonal (fourth slots zero), with the symmetric
    // transverse strains times the link's area (its row's strain and curvature are)
    const Vec4 zero = {};
    Vec4 au[3] = {u[0], u[1], u[2]};
    if (symmetric())
      for (int k = 0; k < 3; k++) au[k] *= area;
    const Vec4 columns[2][4] = {{au[0] * u[0], au[1] * u[1], au[2] * u[2], zero},
                                {au[0] * u[1], au[0] * u[2], au[1] * u[2], zero}};
    Vec4 tt[4], tt_off[4];
    transpose4(columns[0], tt);
    transpose4(columns[1], tt_off);
    for (int l = 0; l < count; l++) {
      const int m = m0 + l;
      const double *row = slot_block(links, links_of_atom[m]).links[slot_lane(links_of_atom[m])];
      sum.add(tt[l], tt_off[l], row[BondBlock::LINK_EPS], row[BondBlock::LINK_KAPPA]);
    }
  }
  sum.store(sums);
  if (newton_bond) return;

  const Vec4 sum_blocks[3][2] = {{sum.dirs, sum.dirs_off}, {sum.eps, sum.eps_off},
                                 {sum.kappa, sum.kappa_off}};
  // symmetric transverse strains: each atom's part over its links' total area
  double atom_scale = 1.0;
  if (symmetric()) {
    const double area = sum.dirs[0] + sum.dirs[1] + sum.dirs[2];
    atom_scale = area > 0.0 ? 1.0 / area : 0.0;
  }
  for (int m0 = first; m0 < last; m0 += LANES) {
    const Vec4 *u = &link_directions[3 * ((m0 - first) / LANES)];
    Vec4 columns[4];
    for (int q = 0; q < 3; q++) {
      const Vec4 &d = sum_blocks[q][0], &o = sum_blocks[q][1];
      const Vec4 diagonal[3] = {splat4(d[0]), splat4(d[1]), splat4(d[2])};
      const Vec4 off[3] = {splat4(o[0]), splat4(o[1]), splat4(o[2])};
      columns[q] = tangent_weighted(u, diagonal, off);
      if (symmetric()) columns[q] *= atom_scale;
    }
    columns[3] = Vec4{};
    Vec4 rows[4];
    transpose4(columns, rows);
    for (int l = 0; l < std::min(LANES, last - m0); l++) {
      const int m = m0 + l;
      store4(&end_weights[(2 * position_of_link[m] + end_of_link[m]) * LANES], rows[l]);
    }
  }
}

/* ----------------------------------------------------------------------
   second pass over evaluation positions [begin, end), a chunk at a time: the transverse
   means, in a loop of their own (short iterations that overlap in the processor), then
   the bonds
------------------------------------------------------------------------- */

void PoissonSchedule::coupled_range(const FirstPassInputs &in, const FirstPass &first_pass,
                                    int begin, int end,
                                    const std::function<void(int, int)> &evaluate)
{
  const bool tangent = weights == PoissonWeights::TANGENT;
  for (int lo = begin; lo < end; lo += CHUNK) {
    const int hi = std::min(lo + CHUNK, end);
    for (int first = lo / LANES * LANES; first < hi; first += LANES) {
      if (tangent)
        transverse_tangent(in, first_pass, first, lo, hi);
      else
        transverse(in, first_pass, first, lo, hi);
    }
    evaluate(lo, hi);
  }
}

/* ----------------------------------------------------------------------
   Each atom sums its links, and the bonds are evaluated, in evaluation order: with
   newton_bond off the same on every rank (each owner holds all its atoms' bonds; with
   it on, the partial sums depend on the decomposition). With newton_bond off the passes
   run as a pipeline, so that what the first writes is still in cache when the second
   reads it: the atoms bonded to ghost atoms and their links come first, then the
   exchange, then chunk by chunk the first pass (the early links again, into the ring),
   the atoms whose links it has passed, and the bonds whose atoms are summed.
------------------------------------------------------------------------- */

void PoissonSchedule::run(LAMMPS *lmp, FixDEMShellPoisson *coupling, const FirstPassInputs &in,
                          FirstPass &first_pass, double **sums,
                          const std::function<void(int, int)> &evaluate)
{
  const int natoms = static_cast<int>(links_first.size()) - 1;
  Comm *comm = lmp->comm;
  if (weights == PoissonWeights::TANGENT) {
    update_reference_normals(lmp, coupling, in);
    quat = in.quat;
    reference_normal = coupling->reference_normal;
    if (tilts_stale) make_tilts(in);
  }
  if (newton_bond) {
    first_pass.range<true>(in, 0, nbonds);
    if (weights == PoissonWeights::TANGENT) {
      for (int i = 0; i < natoms; i++) gather_tangent(i, first_pass.ring(), sums[i]);
    } else {
      for (int i = 0; i < natoms; i++) gather_links(i, first_pass.ring(), sums[i]);
    }
    comm->reverse_comm(coupling);
    comm->forward_comm(coupling);
    coupled_range(in, first_pass, 0, nbonds, evaluate);
    return;
  }

  const int nearly = static_cast<int>(early_links.size());
  FirstPass::blocks<true>(in, early_links.data(), nearly, early_blocks.data(), 0,
                          std::numeric_limits<int>::max());
  for (const int i : early_atoms) gather(i, early_blocks.data(), sums[i]);
  comm->forward_comm(coupling);

  int passed = 0, gathered = 0, done = 0;
  while (done < nbonds) {
    const int stop = std::min(passed + CHUNK, nbonds);
    first_pass.range<true>(in, passed, stop);
    passed = stop;
    while (gathered < natoms && atom_gate[gathered] < passed) {
      if (!early_atom[gathered]) gather(gathered, first_pass.ring(), sum_rows[gathered]);
      gathered++;
    }
    int ready = done;
    while (ready < passed && bond_gate[ready] <= gathered) ready++;
    if (ready > done) coupled_range(in, first_pass, done, ready, evaluate);
    done = ready;
  }
}

/* ----------------------------------------------------------------------
   chord weights: mean strain and curvature of the links transverse to each bond of the
   block at positions [first, first + LANES) (first a multiple of LANES), at its atoms a
   and b, each link weighted by sin^2 of its 3-D angle to the bond (1 when perpendicular, 0 when
   parallel: on a grid exactly the paper's four transverse links); none when no link
   is transverse, and the bond is then uniaxial. Four bonds at once, a vector lane
   each; kept for the bonds in [lo, hi) that act
------------------------------------------------------------------------- */

void PoissonSchedule::transverse(const FirstPassInputs &in, const FirstPass &first_pass,
                                 int first, int lo, int hi)
{
  using namespace PoissonSums;
  /* sum_k (1 - (t.t_k)^2) x_k = (I - t t^T) : sum_k x_k t_k t_k^T, the same weights for
     both atoms, so their sums are added first: per lane, the six 4-vector blocks of
     the sums of a and b, turned into components (xx yy zz 0, xy xz yz 0) across lanes */
  constexpr int VECTORS = NSUM / 4;    // the three tensor blocks
  Vec4 rows[VECTORS][LANES];
  for (int l = 0; l < LANES; l++) {
    const int p = (first + l >= lo && first + l < hi) ? first + l : lo;
    const double *sa = sum_rows[in.bonds[p].a], *sb = sum_rows[in.bonds[p].b];
    if (symmetric()) {
      // each atom's sums over its links' total area
      const double area_a = sa[DIRS] + sa[DIRS + 1] + sa[DIRS + 2];
      const double area_b = sb[DIRS] + sb[DIRS + 1] + sb[DIRS + 2];
      const double scale_a = area_a > 0.0 ? 1.0 / area_a : 0.0;
      const double scale_b = area_b > 0.0 ? 1.0 / area_b : 0.0;
      for (int k = 0; k < VECTORS; k++)
        rows[k][l] = load4(sa + 4 * k) * scale_a + load4(sb + 4 * k) * scale_b;
    } else {
      for (int k = 0; k < VECTORS; k++) rows[k][l] = load4(sa + 4 * k) + load4(sb + 4 * k);
    }
  }
  Vec4 sums[VECTORS][4];
  for (int k = 0; k < VECTORS; k++) transpose4(rows[k], sums[k]);

  const BondBlock &block = slot_block(first_pass.ring(), first & first_pass.mask());
  const Vec4 t0 = load4(block.t[0]), t1 = load4(block.t[1]), t2 = load4(block.t[2]);
  const Vec4 c_diagonal[3] = {1.0 - t0 * t0, 1.0 - t1 * t1, 1.0 - t2 * t2};
  const Vec4 c_off[3] = {-2.0 * t0 * t1, -2.0 * t0 * t2, -2.0 * t1 * t2};
  auto weighted = [&](int quantity) {
    const Vec4 *diagonal = sums[quantity / 4], *off = sums[(quantity + OFF_DIAGONAL) / 4];
    return (c_diagonal[0] * diagonal[0] + c_diagonal[1] * diagonal[1] +
            c_diagonal[2] * diagonal[2]) +
        (c_off[0] * off[0] + c_off[1] * off[1] + c_off[2] * off[2]);
  };
  const Vec4 weight = weighted(DIRS);
  const Mask4 present = weight > 1e-6;
  const Vec4 inv_weight = transverse_scale(weight, present);
  const Vec4 eps = weighted(EPS_DIRS) * inv_weight;
  const Vec4 kappa = weighted(KAPPA_DIRS) * inv_weight;
  for (int l = 0; l < LANES; l++) {
    const int p = first + l;
    if (p < lo || p >= hi || in.bondlist[in.bonds[p].n][2] <= 0) continue;
    transverse_slots[p & TRANSVERSE_MASK] = {eps[l], kappa[l], present[l] != 0};
  }
}

/* ----------------------------------------------------------------------
   tangent weights: as transverse(), each atom's links weighted by sin^2 of their angle
   to the bond in that atom's tangent plane, (I - u u^T) : S with u the bond's own
   tangent-plane direction at the atom and S the atom's sums, atoms a and b apart
------------------------------------------------------------------------- */

void PoissonSchedule::transverse_tangent(const FirstPassInputs &in, const FirstPass &first_pass,
                                         int first, int lo, int hi)
{
  using namespace PoissonSums;
  // per atom end, per lane, the 4-vector blocks of its sums (three tensors), its
  // orientation, reference normal and the link's tilt there turned into components
  // across lanes, four bonds at once as transverse()
  constexpr int VECTORS = NSUM / 4;
  const BondBlock &block = slot_block(first_pass.ring(), first & first_pass.mask());
  Vec4 weight = {}, eps = {}, kappa = {};
  if (weights_gathered[first / LANES]) {
    // both atoms' gathers weighted each bond (the arithmetic below, lane by lane)
    for (const int end : {0, 1}) {
      Vec4 rows[LANES], columns[LANES];
      for (int l = 0; l < LANES; l++) {
        const int p = (first + l >= lo && first + l < hi) ? first + l : lo;
        rows[l] = load4(&end_weights[(2 * p + end) * LANES]);
      }
      transpose4(rows, columns);
      weight += columns[0];
      eps += columns[1];
      kappa += columns[2];
    }
  } else {
    const Vec4 t[3] = {load4(block.t[0]), load4(block.t[1]), load4(block.t[2])};
    for (const int end : {0, 1}) {
      Vec4 rows[VECTORS][LANES], atom_rows[3][LANES];
      for (int l = 0; l < LANES; l++) {
        const int p = (first + l >= lo && first + l < hi) ? first + l : lo;
        const int i = end ? in.bonds[p].b : in.bonds[p].a;
        const double *s = sum_rows[i];
        for (int k = 0; k < VECTORS; k++) rows[k][l] = load4(s + 4 * k);
        atom_rows[0][l] = load4(quat[i]);
        atom_rows[1][l] = load4(reference_normal[i]);
        atom_rows[2][l] = load4(&tilts[(2 * static_cast<size_t>(p) + end) * LANES]);
      }
      Vec4 sums[VECTORS][4], q[4], n0[4], tilt[4];
      for (int k = 0; k < VECTORS; k++) transpose4(rows[k], sums[k]);
      transpose4(atom_rows[0], q);
      transpose4(atom_rows[1], n0);
      transpose4(atom_rows[2], tilt);
      const Vec4 c[3] = {load4(block.carried_e1[end][0]), load4(block.carried_e1[end][1]),
                         load4(block.carried_e1[end][2])};
      Vec4 n[3], u[3];
      rotate_by(q, n0, n);
      tangent_direction(t, c, n, TangentTilt<Vec4>{tilt[0], tilt[1], tilt[2]}, u);
      // (I - u u^T) : S of the atom's sums S
      auto weighted = [&](int quantity) {
        return tangent_weighted(u, sums[quantity / 4], sums[(quantity + OFF_DIAGONAL) / 4]);
      };
      if (symmetric()) {
        // the atom's part over its links' total area
        const Vec4 scale = inverse_area(sums[DIRS / 4]);
        weight += weighted(DIRS) * scale;
        eps += weighted(EPS_DIRS) * scale;
        kappa += weighted(KAPPA_DIRS) * scale;
      } else {
        weight += weighted(DIRS);
        eps += weighted(EPS_DIRS);
        kappa += weighted(KAPPA_DIRS);
      }
    }
  }
  const Mask4 present = weight > 1e-6;
  const Vec4 inv_weight = transverse_scale(weight, present);
  eps *= inv_weight;
  kappa *= inv_weight;
  for (int l = 0; l < LANES; l++) {
    const int p = first + l;
    if (p < lo || p >= hi || in.bondlist[in.bonds[p].n][2] <= 0) continue;
    transverse_slots[p & TRANSVERSE_MASK] = {eps[l], kappa[l], present[l] != 0};
  }
}

/* ---------------------------------------------------------------------- */

double PoissonSchedule::memory_usage() const
{
  double bytes = early_blocks.capacity() * sizeof(BondBlock);
  bytes += sum_ring.capacity() * sizeof(double) + sum_rows.capacity() * sizeof(double *);
  bytes += end_of_link.capacity() + weights_gathered.capacity();
  bytes += end_weights.capacity() * sizeof(double) + link_directions.capacity() * sizeof(Vec4) +
      position_of_link.capacity() * sizeof(int);
  bytes += (links_first.capacity() + links_of_atom.capacity() + atom_gate.capacity() +
            bond_gate.capacity() + early_atoms.capacity() + early_links.capacity()) *
      sizeof(int);
  return bytes;
}

}    // namespace DEMShell
