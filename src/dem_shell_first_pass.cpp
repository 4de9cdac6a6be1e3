/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   First pass of bond_style dem/shell, see dem_shell_first_pass.h.
------------------------------------------------------------------------- */

#include "dem_shell_first_pass.h"

#include <algorithm>
#include <cstring>

namespace DEMShell {
namespace {

// what the first pass reads of a block's bonds, lane by lane; acts: not broken
struct BlockInputs {
  Vec4 r[3], qa[4], qb[4], pa[4], pb[4], d0, offset, area;    // offset, area: with LINKS only
  Mask4 acts;
};

/* ----------------------------------------------------------------------
   the inputs of a block, the bonds at positions[0, count) (spare lanes repeat the first);
   with LINKS the strips' offsets too (only the links' strains need them)
------------------------------------------------------------------------- */

template <bool LINKS>
DEMSHELL_INLINE void stage_block(const FirstPassInputs &in, const int *positions, int count,
                                 BlockInputs &out)
{
  out.acts = Mask4{};
  Vec4 qa[LANES], qb[LANES], pa[LANES], pb[LANES];
  for (int l = 0; l < LANES; l++) {
    const int p = positions[l < count ? l : 0];
    const auto &[n, a, b] = in.bonds[p];
    const double *ref = in.history + static_cast<size_t>(p) * in.nhistory;
    const int type = in.bondlist[n][2];
    if (type > 0) out.acts[l] = -1;
    for (int c = 0; c < 3; c++) out.r[c][l] = in.x[b][c] - in.x[a][c];
    out.d0[l] = ref[REF_D0];
    qa[l] = load4(in.quat[a]);
    qb[l] = load4(in.quat[b]);
    pa[l] = load4(ref + REF_PA);
    pb[l] = load4(ref + REF_PB);
  }
  if (LINKS) {
    // apart from the loop above, which stays as it is without offsets
    out.offset = Vec4{};
    if (in.offset)
      for (int l = 0; l < LANES; l++) {
        const int type = in.bondlist[in.bonds[positions[l < count ? l : 0]].n][2];
        if (type > 0) out.offset[l] = in.offset[type];
      }
    out.area = Vec4{1.0, 1.0, 1.0, 1.0};
    if (in.link_width)
      for (int l = 0; l < LANES; l++) {
        const int type = in.bondlist[in.bonds[positions[l < count ? l : 0]].n][2];
        out.area[l] = type > 0 ? out.d0[l] * in.link_width[type] : 0.0;
      }
  }
  // the quaternions' rows, one per lane, into components
  transpose4(qa, out.qa);
  transpose4(qb, out.qb);
  transpose4(pa, out.pa);
  transpose4(pb, out.pb);
}

/* ----------------------------------------------------------------------
   a block of bonds, all lanes at once: their kinematics, which the evaluation reads;
   with LINKS (the Poisson coupling) also their link directions and each link's row of
   products (t t^T with its strain and curvature, times its area with the symmetric
   transverse strains) that the atoms sum (zero for broken
   bonds). Not inlined, so that every bond is computed by the same instructions
   wherever its block is staged (the Poisson pipeline's early links and the others).
------------------------------------------------------------------------- */

template <bool LINKS>
__attribute__((noinline)) void block_kinematics(const BlockInputs &in, BondBlock &out)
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
  // the bond's reference frame as each atom carries it (Fa = qa pa, Fb = qb pb): its chord
  // column, for the tangent weights (zero for broken bonds)
  Vec4 fb_q[4], frame[3][3];
  qmul(in.qb, in.pb, fb_q);
  const Vec4 *carried[2] = {rot.fa, fb_q};
  for (int end = 0; end < 2; end++) {
    quat_to_mat(carried[end], frame);
    for (int c = 0; c < 3; c++) store4(out.carried_e1[end][c], select4(in.acts, frame[c][0], none));
  }
  // the strain of the strip's centroid line, as bond_strains takes it
  const Vec4 eps = select4(in.acts, (kin.len - in.d0 - in.offset * kin.th[2]) * inv_d0, none);
  const Vec4 kappa = select4(in.acts, kin.th[1] * inv_d0, none);
  // t t^T weighted by the link's area (a factor of exactly 1 with the mean transverse
  // strains): the atoms' sums add it times the strain and the curvature
  const Vec4 &a = in.area, at[3] = {a * t[0], a * t[1], a * t[2]};
  store4(out.area, a);
  const Vec4 diagonal[4] = {at[0] * t[0], at[1] * t[1], at[2] * t[2], eps};
  const Vec4 off[4] = {at[0] * t[1], at[0] * t[2], at[1] * t[2], kappa};
  Vec4 rows[LANES];
  transpose4(diagonal, rows);
  for (int l = 0; l < LANES; l++) store4(out.links[l], rows[l]);
  transpose4(off, rows);
  for (int l = 0; l < LANES; l++) store4(out.links[l] + 4, rows[l]);
}

}    // namespace

/* ---------------------------------------------------------------------- */

void FirstPass::resize(int slots)
{
  int size = 1;
  while (size < std::max(slots, LANES)) size *= 2;
  slot_mask = size - 1;
  blocks_.resize(size / LANES);
}

/* ----------------------------------------------------------------------
   each block's inputs are staged before the one before is computed, so that the
   computation does not wait for the staging stores
------------------------------------------------------------------------- */

template <bool LINKS>
void FirstPass::blocks(const FirstPassInputs &in, const int *positions, int count, BondBlock *out,
                       int first, int mask)
{
  BlockInputs staged[2];
  if (count <= 0) return;
  stage_block<LINKS>(in, positions, std::min(LANES, count), staged[0]);
  for (int k = 0, at = 0; at < count; k++, at += LANES) {
    if (at + LANES < count)
      stage_block<LINKS>(in, positions + at + LANES, std::min(LANES, count - at - LANES),
                  staged[(k + 1) & 1]);
    block_kinematics<LINKS>(staged[k & 1], out[(first + k) & mask]);
  }
}

/* ---------------------------------------------------------------------- */

template <bool LINKS> void FirstPass::range(const FirstPassInputs &in, int begin, int end)
{
  int positions[CHUNK];
  const int ring_mask = static_cast<int>(blocks_.size()) - 1;
  for (int lo = begin; lo < end; lo += CHUNK) {
    const int hi = std::min(lo + CHUNK, end);
    for (int p = lo; p < hi; p++) positions[p - lo] = p;
    blocks<LINKS>(in, positions, hi - lo, blocks_.data(), (lo & slot_mask) / LANES, ring_mask);
  }
}

template void FirstPass::range<false>(const FirstPassInputs &, int, int);
template void FirstPass::range<true>(const FirstPassInputs &, int, int);
template void FirstPass::blocks<true>(const FirstPassInputs &, const int *, int, BondBlock *, int,
                                      int);

}    // namespace DEMShell
