/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   pair_style dem/shell/contact: the repulsion of touching parts of a shell (folds that
   close), the same force as pair_style bpm/spring, summed on each atom in the order of
   its partners' atom IDs, so that the forces do not depend on the decomposition.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(dem/shell/contact,PairDEMShellContact);
// clang-format on
#else

#ifndef LMP_PAIR_DEM_SHELL_CONTACT_H
#define LMP_PAIR_DEM_SHELL_CONTACT_H

#include "pair.h"

#include <vector>

namespace LAMMPS_NS {

class PairDEMShellContact : public Pair {
 public:
  PairDEMShellContact(class LAMMPS *);
  ~PairDEMShellContact() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;

 private:
  double **k, **cut, **gamma;
  // one atom's contacts: its partner's ID (the order of the sum), the pair force
  struct Contact {
    tagint partner;
    double del[3];
    double fpair, energy;
  };
  std::vector<Contact> contacts;

  void allocate();
  double pair_force(int i, int j, int itype, int jtype, double rsq, double factor,
                    const double *del, double &energy) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
