/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell: one layer of particles carrying normal, shear, twist and
   bending springs (Goto, Arai, Nagata), co-rotational with quaternions.
------------------------------------------------------------------------- */

#ifndef LMP_BOND_DEM_SHELL_H
#define LMP_BOND_DEM_SHELL_H

#include "bond.h"
#include "dem_shell_kernel.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class BondDEMShell : public Bond {
 public:
  BondDEMShell(class LAMMPS *);
  ~BondDEMShell() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double equilibrium_distance(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  double single(int, double, int, int, double &) override;
  double memory_usage() override;

  // a bond's normal stiffness E db h / d0 for the stiffest type (contact defaults)
  double typical_normal_stiffness() const;
  // copy the dense history back to the per-atom slots (before they are used)
  void write_back_history();
  // write back and drop the mapping (end of a run: atoms may change before the next)
  void release_history();
  // take bonds broken before this step out of the atoms' bond lists and history slots
  void remove_broken_bonds();
  // energy the bonds that broke took with them, summed over ranks (cumulative)
  double fracture_energy() const;
  // "critical_timestep": the estimate of the last setup (0 before the first)
  void *extract(const char *, int &) override;

 protected:
  // per type input
  double *youngs, *poisson, *thickness, *width, *zeta;
  DEMShell::Section *section;
  DEMShell::Plasticity *plasticity;
  double *r0_max;    // per type, largest reference length seen (ghost cutoff)
  double **frame_normal;    // per type, shell normal of its bonds; zero: the atoms' normals

  std::string normal_name;    // fix property/atom d2_ array holding shell normals
  bool contact_after_break;   // broken bonds leave the special lists (pair contact on)
  class Fix *update_special;  // LAMMPS' BPM fix that takes them out
  bool nan_guard;             // stop at a bond whose force is not finite
  bool nonfinite_seen;        // a bond's force or torque was not finite this step
  double critical_dt;         // Gershgorin estimate of the stable time step
  bool estimate_pending;      // estimate at the next setup force evaluation
  int normal_index;
  std::string id_store;       // fix property/atom holding the per-bond history
  int store_index;
  int nhistory;               // history doubles per bond
  // a bond's slot in the per-atom store: its history, then its partner's atom ID
  int slot_size() const { return nhistory + 1; }

  /* history: between neighbour-list builds a dense array, a row per bond in evaluation
     order; the per-atom slots each row is read from and written back to (the second when
     both atoms are local: newton_bond off keeps a bond at both) */
  std::vector<double> dense;
  std::vector<double *> slot_first, slot_second;
  bool history_mapped, history_dirty;
  class FixDEMShellHistorySync *history_sync;
  // bonds this rank broke and has not yet removed: atom IDs and the step of the break
  struct BrokenBond {
    tagint first, second;
    bigint step;
    double energy;    // what it took away, counted on the rank holding its first atom
  };
  std::vector<BrokenBond> broken_pending;
  // energy the broken bonds took away: all on this rank (bonds whose first, lower-ID
  // atom is local), those already removed, and the latter's total over the ranks, which
  // restart files keep (bonds of the restart step break again in the continuation)
  double fracture_energy_local, removed_energy_local, removed_energy_total;
  void remove_slot(int, tagint);
  void attach_history_sync();
  // the bonds in evaluation order: mode by mode, in atom-ID-pair order (see map_history),
  // each with its bondlist row (whose type the passes read: other fixes may turn it off)
  // and its atoms, lower atom ID first; mode m holds positions [mode_begin[m], mode_begin[m + 1])
  struct BondEntry {
    int n, a, b;
  };
  std::vector<BondEntry> order;
  int mode_begin[DEMShell::NMODES + 1];

  /* first pass: each bond's kinematics, computed in blocks of LANES bonds (a vector
     lane each) and stored field by field in a ring of slots (position & kin_mask), which
     the evaluation reads; for the Poisson coupling also its link direction and the
     products of it, its strain and its curvature that the atoms sum. Without the
     coupling the ring holds the chunk being evaluated.
     Poisson coupling: its fix; each atom's sums over its links, and for each atom that
     sums links the slots of its links' first-pass results in ascending evaluation
     position; the schedule of the pipeline (see map_links). The pipeline needs only the
     results between the bonds it evaluates and its first pass, and the sums of the
     atoms between: the ring, and a ring of sums (atom index & sum_mask), are sized from
     the schedule, so that they stay in cache. The early links have slots of their own,
     the early and ghost atoms (and all atoms with newton_bond on) the fix's per-atom
     sums. */
  class FixDEMShellPoisson *poisson_fix;
  struct BondBlock {
    /* Poisson coupling: the link directions, and per lane the link's row
       xx yy zz eps, xy xz yz kappa of t t^T, its strain and its curvature */
    enum { LINK_EPS = 3, LINK_KAPPA = 7 };
    double t[3][DEMShell::LANES], links[DEMShell::LANES][8];
    double R[3][3][DEMShell::LANES], th[3][DEMShell::LANES], rl[3][DEMShell::LANES];
    double len[DEMShell::LANES], arc[DEMShell::LANES], excess[DEMShell::LANES];
    double tan4[3][DEMShell::LANES];
    long long overturned[DEMShell::LANES];
    void kinematics(int l, DEMShell::Kinematics &k) const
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
  // what the first pass reads of a block's bonds, lane by lane; acts: not broken
  struct BlockInputs {
    DEMShell::Vec4 r[3], qa[4], qb[4], pa[4], pb[4], d0;
    DEMShell::Mask4 acts;
  };
  // slot s of a ring or buffer of blocks is lane s % LANES of block s / LANES
  static const BondBlock &slot_block(const BondBlock *blocks, int s)
  {
    return blocks[static_cast<unsigned>(s) / DEMShell::LANES];
  }
  static int slot_lane(int s) { return static_cast<unsigned>(s) % DEMShell::LANES; }
  std::vector<BondBlock> kin_ring, early_blocks;
  int kin_mask;
  std::vector<double> sum_ring;
  int sum_mask;
  std::vector<double *> sum_rows;    // per atom index, where its sums are
  // transverse means of the bonds coupled_range evaluates next (position & TRANSVERSE_MASK)
  static constexpr int PIPELINE_CHUNK = 64, TRANSVERSE_MASK = PIPELINE_CHUNK - 1;
  DEMShell::Transverse transverse_slots[PIPELINE_CHUNK];
  std::vector<int> links_first, links_of_atom;
  std::vector<char> early_atom;
  std::vector<int> early_atoms, early_links, atom_gate, bond_gate;
  bigint mapped_ncalls;
  int mapped_nmax;
  double **mapped_array;
  int mapped_nbondlist;

  void allocate();
  void update_section(int);
  void map_history();
  void map_links();
  double *find_slot(int, tagint);
  void reconcile_slots(int);
  void capture_reference(int, int, int, double *);
  void break_bond(int, double);
  void estimate_r0_max();
  void estimate_critical_timestep();
  void check_finite();
  template <int MODE, bool DAMP, int EVFLAG, int NEWTON_BOND, bool POISSON>
  void eval(int, int);
  template <int MODE> void eval_mode(bool, int, int, int);
  template <int MODE, bool DAMP> void eval_flags(int, int, int);
  void eval_range(int, int, bool, int);
  void poisson_compute(bool, int);
  void stage_block(const int *, int, BlockInputs &);
  template <bool LINKS> void block_kinematics(const BlockInputs &, BondBlock &);
  template <bool LINKS> void kinematics_blocks(const int *, int, BondBlock *, int, int);
  template <bool LINKS> void kinematics_range(int, int);
  void gather_links(int, const BondBlock *, double *);
  void size_rings();
  void coupled_range(int, int, bool, int);
  void transverse(int, int, int);
};

}    // namespace LAMMPS_NS

#endif
