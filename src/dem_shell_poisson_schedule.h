/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The Poisson coupling's schedule, owned by fix dem/shell/poisson: which atoms sum which
   links, the pipeline of first pass, sums, exchange and evaluation, and the transverse
   means each bond is evaluated with (paper eqs. 12-13).
------------------------------------------------------------------------- */

#ifndef DEMSHELL_POISSON_SCHEDULE_H
#define DEMSHELL_POISSON_SCHEDULE_H

#include "dem_shell_first_pass.h"

#include <functional>
#include <vector>

namespace LAMMPS_NS {
class FixDEMShellPoisson;
class LAMMPS;
}    // namespace LAMMPS_NS

namespace DEMShell {

/* per-atom sums over the atom's links k (unit direction t_k, strain eps_k, curvature
   kappa_k): sum t t^T, sum eps t t^T and sum kappa t t^T, each a symmetric tensor in a
   block of two 4-vectors, diagonal xx yy zz and off-diagonal xy xz yz, each with a fourth
   slot whose content is not used (whole vectors are added), so that they are added four
   at a time; the sums of 1, eps and kappa are the traces (|t_k| = 1, to rounding). With
   the tangent weights t_k is the link's tangent-plane direction at the atom
   (dem_shell_tangent.h). With the symmetric transverse strains each link's terms are
   times its area A_k = d0 db (zero when broken): the trace of the first is then the
   atom's links' total area */
namespace PoissonSums {
  enum { DIRS = 0, EPS_DIRS = 8, KAPPA_DIRS = 16, BLOCK = 8, OFF_DIAGONAL = 4, NSUM = 24 };
  // the six tensor components of a block, which are communicated (3 x 6 values)
  enum { NCOMM = 18 };
  constexpr int COMPONENTS[6] = {0, 1, 2, 4, 5, 6};
}    // namespace PoissonSums

// how the coupling weights an atom's links (fix dem/shell/poisson weights)
enum class PoissonWeights { TANGENT, CHORD };
/* what a bond's transverse strain and curvature are (fix dem/shell/poisson transverse):
   MEAN, the sin^2-weighted mean over the links at its two atoms; SYMMETRIC, at each of its
   atoms the sin^2-weighted sum of the links' values times their areas d0 db over the
   atom's links' total area, so that link k enters link x's as x enters k's and the
   coupling is the gradient of an energy (the first pass weights the links' rows by their
   areas, FirstPassInputs::link_width) */
enum class PoissonTransverse { MEAN, SYMMETRIC };

class PoissonSchedule {
 public:
  // after a neighbour-list build: the schedule of the bonds in `order`, the first pass's
  // ring sized for it; `sums` are the coupling's per-atom sums
  void map(LAMMPS_NS::LAMMPS *, const EvaluationOrder &order, FirstPass &, double **sums);
  // every bond's first pass, the atoms' sums, the ghost atoms' sums (by `coupling`'s
  // communication) and the transverse means, then evaluate(lo, hi) of every bond, whose
  // means are at transverse_means()[position & TRANSVERSE_MASK]
  void run(LAMMPS_NS::LAMMPS *, LAMMPS_NS::FixDEMShellPoisson *coupling, const FirstPassInputs &,
           FirstPass &, double **sums, const std::function<void(int, int)> &evaluate);
  static constexpr int TRANSVERSE_MASK = CHUNK - 1;
  const Transverse *transverse_means() const { return transverse_slots; }
  /* tangent weights, in a step that built the neighbour lists (collective; run() calls
     it): the reference normal of every local atom that has none yet, from its links'
     references, and the ghost atoms' from their owners (FixDEMShellPoisson::
     reference_normal) */
  void update_reference_normals(LAMMPS_NS::LAMMPS *, LAMMPS_NS::FixDEMShellPoisson *coupling,
                                const FirstPassInputs &);
  double memory_usage() const;
  PoissonWeights weights = PoissonWeights::TANGENT;
  PoissonTransverse transverse_form = PoissonTransverse::MEAN;

 private:
  bool newton_bond = false;
  int nlocal = 0, nbonds = 0;
  // each summing atom's links, ascending in evaluation position: positions, then slots
  std::vector<int> links_first, links_of_atom;
  std::vector<char> end_of_link;    // per entry of links_of_atom: the atom is a (0) or b (1)
  /* tangent weights with newton_bond off: each link's weighted sums (I - u u^T) : S at
     each of its atoms (S the atom's sums, u the link's direction there), as the atom's
     gather computed them, for the transverse means: per position, a's then b's, each
     (weight, eps, kappa, 0); per block of LANES positions, whether all its bonds' atoms
     are local (a ghost atom's links are gathered by its owner) */
  std::vector<int> position_of_link;
  std::vector<double> end_weights;
  std::vector<char> weights_gathered;
  std::vector<Vec4> link_directions;    // gather_tangent's directions of an atom's links
  /* tangent weights: per evaluation position, at a's then b's atom, the tilt (s, g - 1,
     1 / g, 0) of the link's reference chord against the atom's reference normal; made
     again after map() or new reference normals */
  std::vector<double> tilts;
  bool tilts_stale = true;
  // this step's atom orientations and reference normals, for the gathers
  double **quat = nullptr, **reference_normal = nullptr;
  // atoms bonded to a ghost atom (their sums are exchanged first) and their links
  std::vector<char> early_atom;
  std::vector<int> early_atoms, early_links;
  std::vector<BondBlock> early_blocks;
  // pipeline gates: atom i is summed once the first pass is past atom_gate[i]; bond p is
  // evaluated once the atoms below bond_gate[p] are summed
  std::vector<int> atom_gate, bond_gate;
  // the pipeline's atoms' sums (atom index & sum_mask), and where every atom's sums are
  std::vector<double> sum_ring;
  int sum_mask = 0;
  std::vector<double *> sum_rows;
  Transverse transverse_slots[CHUNK];

  bool symmetric() const { return transverse_form == PoissonTransverse::SYMMETRIC; }
  Vec4 transverse_scale(const Vec4 &weight, const Mask4 &present) const;
  void size_rings(const EvaluationOrder &, FirstPass &);
  void gather(int i, const BondBlock *links, double *sums);
  void gather_links(int i, const BondBlock *links, double *sums) const;
  void make_tilts(const FirstPassInputs &);
  void atom_normal(int i, double *n) const;
  void gather_tangent(int i, const BondBlock *links, double *sums);
  void transverse(const FirstPassInputs &, const FirstPass &, int first, int lo, int hi);
  void transverse_tangent(const FirstPassInputs &, const FirstPass &, int first, int lo, int hi);
  void coupled_range(const FirstPassInputs &, const FirstPass &, int begin, int end,
                     const std::function<void(int, int)> &evaluate);
};

}    // namespace DEMShell

#endif
