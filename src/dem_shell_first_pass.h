/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   First pass of bond_style dem/shell: every bond's co-rotational kinematics, computed four
   bonds at once (a vector lane each) into a ring of blocks that the evaluation reads; with
   the Poisson coupling also each link's direction and its row of products the atoms sum.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_FIRST_PASS_H
#define DEMSHELL_FIRST_PASS_H

#include "dem_shell_kernel.h"
#include "dem_shell_order.h"

#include <vector>

namespace DEMShell {

// bonds of a chunk: the evaluation follows its first pass a chunk at a time, in cache
constexpr int CHUNK = 64;

// the first-pass results of LANES bonds, field by field (a lane each)
struct BondBlock {
  /* Poisson coupling: the link directions, and per lane the link's row
     xx yy zz eps, xy xz yz kappa of t t^T, its strain and its curvature */
  enum { LINK_EPS = 3, LINK_KAPPA = 7 };
  double t[3][LANES], links[LANES][8];
  // the weight of each lane's row: its area d0 db (symmetric transverse strains; zero when
  // broken) or 1
  double area[LANES];
  /* tangent weights: the reference chord (e1) of the bond's frame as carried by atom a
     (end 0) and by atom b (end 1), see dem_shell_tangent.h */
  double carried_e1[2][3][LANES];
  double R[3][3][LANES], th[3][LANES], rl[3][LANES];
  double len[LANES], arc[LANES], excess[LANES];
  double tan4[3][LANES];
  long long overturned[LANES];
  void kinematics(int l, Kinematics &k) const
  {
    for (int a = 0; a < 3; a++)
      for (int c = 0; c < 3; c++) k.R[a][c] = R[a][c][l];
    for (int c = 0; c < 3; c++) {
      k.th[c] = th[c][l];
      k.rl[c] = rl[c][l];
      k.tan4[c] = tan4[c][l];
    }
    k.len = len[l];
    k.arc = arc[l];
    k.excess = excess[l];
    k.overturned = overturned[l] != 0;
  }
};

// slot s of a ring or buffer of blocks is lane s % LANES of block s / LANES
inline const BondBlock &slot_block(const BondBlock *blocks, int s)
{
  return blocks[static_cast<unsigned>(s) / LANES];
}
inline int slot_lane(int s)
{
  return static_cast<unsigned>(s) % LANES;
}

// what the first pass reads: the atoms, the bonds in evaluation order with their
// bondlist rows (a type <= 0: not acting) and history rows (their references)
struct FirstPassInputs {
  double **x, **quat;
  int **bondlist;
  const BondEntry *bonds;
  const double *history;
  int nhistory;
  // per bond type its own section normal (bond_coeff ... normal), zero: the atoms' normals
  double *const *frame_normal;
  // per type the strips' centroid along e2 (bond_coeff ... offset): the links' strains;
  // null when every type's is 0
  const double *offset;
  // per type the section width db by which, times d0, each link's row is weighted (the
  // Poisson coupling's symmetric transverse strains); null: rows of weight 1
  const double *link_width;
};

// whether bond type `type`'s frames follow the atoms' shell normals (not its own normal):
// only those links' reference normals make an atom's normal for the tangent weights
inline bool follows_shell_normals(const FirstPassInputs &in, int type)
{
  const double *n = in.frame_normal[type];
  return n[0] == 0.0 && n[1] == 0.0 && n[2] == 0.0;
}

class FirstPass {
 public:
  // a ring of at least `slots` bond slots, a power of two and whole blocks
  void resize(int slots);
  // slot of evaluation position p: p & mask()
  int mask() const { return slot_mask; }
  const BondBlock *ring() const { return blocks_.data(); }
  // positions [begin, end) (begin a multiple of LANES) into the ring
  template <bool LINKS> void range(const FirstPassInputs &, int begin, int end);
  // the bonds at positions[0, count), block k into out[(first + k) & mask]
  template <bool LINKS>
  static void blocks(const FirstPassInputs &, const int *positions, int count, BondBlock *out,
                     int first, int mask);
  double memory_usage() const { return blocks_.capacity() * sizeof(BondBlock); }

 private:
  std::vector<BondBlock> blocks_;
  int slot_mask = 0;
};

}    // namespace DEMShell

#endif
