/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The material laws of the normal and bending springs as registered sub-models: each law
   is one entry of Laws, with its name, the parsing, checks and canonical text of its
   coefficients, its history size and initial state, and its kernel (dem_shell_material.h).
   with_law() turns a law's index into its entry, so that code templated on the law (the
   evaluation, single(), the NaN guard) is written once for every law. A new law is a new
   entry: a struct of this shape and its name in Laws.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_LAWS_H
#define DEMSHELL_LAWS_H

#include "dem_shell_kernel.h"
#include "dem_shell_ludwik_lanes.h"
#include "dem_shell_width_fibres.h"

#include <string>
#include <tuple>
#include <utility>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace DEMShell {

// The words of a bond_coeff command from a position on, read in order; every reader stops
// LAMMPS with a message naming the value and what was expected.
class CoeffReader {
 public:
  CoeffReader(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg, int next) :
      lmp(lmp), narg(narg), arg(arg), next(next)
  {
  }
  bool more() const { return next < narg; }
  // the next word; `usage` is the command's syntax, named when the word is missing
  const char *word(const char *usage);
  // a word as a number (any finite or infinite double LAMMPS accepts)
  double value(const char *text) const;
  // finite and > 0 (or >= 0); `what` names the value in the message
  double positive(const char *usage, const char *what);
  double non_negative(const char *usage, const char *what);
  int integer(const char *usage);
  // stops LAMMPS: "bond_coeff dem/shell: <message>"
  [[noreturn]] void fail(const std::string &message) const;

 private:
  LAMMPS_NS::LAMMPS *lmp;
  int narg;
  char **arg;
  int next;
};

// Members every law has (ElasticLaw shows them all); plastic laws add the words of
// 'plastic NAME ...' (parse), their keywords, their text and their kernel (respond).
struct ElasticLaw {
  static constexpr const char *name = "elastic";    // the default: no 'plastic' keyword
  static constexpr bool plastic = false;
  // with the Poisson coupling the springs take the plane-stress equivalents of stretch and
  // bending rotation (dem_shell_kernel.h); false: the law takes the real strains and the
  // transverse means itself
  static constexpr bool plane_stress_springs = true;
  // elastic_tangent depends on the bond's state (else on its type and d0 only)
  static constexpr bool state_tangent = false;
  // the law may take the in-plane bending too (respond_inplane, when pl.nwidth > 1)
  static constexpr bool inplane_fibres = false;
  // the evaluation may take up to four bonds' laws at once (ludwik_lanes, for the types
  // where ludwik_lanes_apply holds)
  static constexpr bool lane_blocks = false;
  // its keywords besides 'plastic NAME ...', separated by spaces
  static constexpr const char *keywords = "";
  static void parse(CoeffReader &, double, Plasticity &) {}
  // a keyword of this law's (its words read from the reader); false: not one
  static bool keyword(const std::string &, CoeffReader &, Plasticity &) { return false; }
  // the data derived from the coefficients
  static void derive(Plasticity &) {}
  // the coefficients as parse() and keyword() read them
  static std::string text(const Plasticity &) { return ""; }
  static int history_size(const Plasticity &) { return NREF; }
  // a new bond's law state (after its reference, all zero)
  static void init_history(const Plasticity &, const LawSection &, double, double *) {}
  // mean absolute plastic strain of the bond (compute bond/local b13)
  static double plastic_strain(const Plasticity &, const double *) { return 0.0; }
  /* the stiffness of the normal, bending and in-plane bending springs for small changes
     about the bond's state (stretch, bending and in-plane rotations, history), elastic:
     dN/du, dN/dtheta = dM/du, dM/dtheta, dN/dtheta_i = dM_i/du, dM/dtheta_i = dM_i/dtheta
     and dM_i/dtheta_i, for the time-step estimate; a plastic law gives its elastic
     (unloading) tangent, which bounds its plastic one from above */
  static void elastic_tangent(const LawSection &sec, const Plasticity &, double d0, double,
                              double, double, const double *, double k[6])
  {
    k[0] = sec.E * sec.area / d0;
    k[1] = 0.0;
    k[2] = 1.0 / (sec.inv_EIb * d0);
    k[3] = k[4] = 0.0;
    k[5] = sec.EIi / d0;
  }
};

// 'plastic perfect stress S | strain e': elastic-perfectly-plastic normal spring and
// secant bending spring (paper eq. 10)
struct PerfectLaw : ElasticLaw {
  static constexpr const char *name = "perfect";
  static constexpr bool plastic = true;
  static void parse(CoeffReader &in, double E, Plasticity &pl);
  static std::string text(const Plasticity &pl);
  static int history_size(const Plasticity &) { return H_BACKBONE_P + 1; }
  static void init_history(const Plasticity &, const LawSection &sec, double d0, double *hist)
  {
    hist[H_THETASTAR] = sec.yield_curvature * d0;    // theta_y: the backbone is virgin
  }
  static DEMSHELL_INLINE Resultants respond(const LawSection &sec, const Plasticity &pl,
                                            double d0, double inv_d0, double kb,
                                            double stretch, double theta,
                                            const Transverse *, double *hist)
  {
    return perfect_law(sec, pl, d0, inv_d0, kb, stretch, theta, hist);
  }
  static double plastic_strain(const Plasticity &, const double *hist)
  {
    return std::fabs(hist[H_EPSP]);
  }
};

// 'plastic ludwik sigma_y K n [layers N] [width_layers M] [twist elastic|plastic]': Ludwik
// fibres through the thickness (eqs. 14-19), with M > 1 across the width too (in-plane
// bending plastic), with twist plastic shear points for the twist moment
struct LudwikLaw : ElasticLaw {
  static constexpr const char *name = "ludwik";
  static constexpr bool plastic = true;
  static constexpr bool state_tangent = true;
  static constexpr bool inplane_fibres = true;
  static constexpr bool lane_blocks = true;
  static constexpr const char *keywords = "layers width_layers twist";
  static void parse(CoeffReader &in, double E, Plasticity &pl);
  static bool keyword(const std::string &key, CoeffReader &in, Plasticity &pl);
  static void derive(Plasticity &pl);
  static std::string text(const Plasticity &pl);
  static int history_size(const Plasticity &pl)
  {
    return twist_slot(pl) + (pl.twist_plastic ? TW_POINTS + 2 * pl.nlayer : 0);
  }
  static DEMSHELL_INLINE Resultants respond_inplane(const LawSection &sec, const Plasticity &pl,
                                                    double d0, double inv_d0, double stretch,
                                                    double theta, double theta_i, double *hist)
  {
    return ludwik_law_2d(sec, pl, d0, inv_d0, stretch, theta, theta_i, hist);
  }
  static DEMSHELL_INLINE Resultants respond(const LawSection &sec, const Plasticity &pl,
                                            double d0, double inv_d0, double /*kb*/,
                                            double stretch, double theta,
                                            const Transverse *, double *hist)
  {
    return ludwik_law(sec, pl, d0, inv_d0, stretch, theta, hist);
  }
  static double plastic_strain(const Plasticity &pl, const double *hist)
  {
    double mean = 0.0;
    for (int j = 0; j < pl.nwidth; j++)
      for (int k = 0; k < pl.nlayer; k++)
        mean += pl.weight_y[j] * pl.weight[k] * std::fabs(hist[H_LAYERS + 2 * (j * pl.nlayer + k)]);
    return mean;
  }
  // the nominal stress's elastic tangent, fibre by fibre (ludwik_tangent): it grows as
  // links shorten, up to about 4 E at the crush strain; with width_layers the columns'
  // (ludwik_tangent_2d), else the in-plane spring
  static void elastic_tangent(const LawSection &sec, const Plasticity &pl, double d0,
                              double stretch, double theta, double theta_i, const double *hist,
                              double k[6])
  {
    if (pl.nwidth > 1) {
      ludwik_tangent_2d(sec, pl, d0, stretch, theta, theta_i, hist, k);
      return;
    }
    ludwik_tangent(sec, pl, d0, stretch, theta, hist, k);
    k[3] = k[4] = 0.0;
    k[5] = sec.EIi / d0;
  }
};

// 'plastic j2 sigma_y K n [layers N]': the Ludwik fibres as plane-stress von Mises (J2)
// points, coupled to the transverse strain and curvature of fix dem/shell/poisson
struct J2Law : LudwikLaw {
  static constexpr const char *name = "j2";
  static constexpr bool plane_stress_springs = false;
  static constexpr bool inplane_fibres = false;
  static constexpr bool lane_blocks = false;
  static constexpr const char *keywords = "layers";
  static bool keyword(const std::string &key, CoeffReader &in, Plasticity &pl);
  static void parse(CoeffReader &in, double E, Plasticity &pl);
  static std::string text(const Plasticity &pl);
  static int history_size(const Plasticity &pl) { return H_LAYERS + J2_STRIDE * pl.nlayer; }
  static DEMSHELL_INLINE Resultants respond(const LawSection &sec, const Plasticity &pl,
                                            double /*d0*/, double inv_d0, double /*kb*/,
                                            double stretch, double theta,
                                            const Transverse *tr, double *hist)
  {
    const bool coupled = tr && tr->present;
    return j2_law(sec, pl, inv_d0, stretch, theta, coupled, coupled ? tr->eps : 0.0,
                  coupled ? tr->kappa : 0.0, hist);
  }
  static double plastic_strain(const Plasticity &pl, const double *hist)
  {
    double mean = 0.0;
    for (int k = 0; k < pl.nlayer; k++)
      mean += pl.weight[k] * std::fabs(hist[H_LAYERS + J2_STRIDE * k + J2_EPX]);
    return mean;
  }
  // the Ludwik fibres' tangent with the points' strain along the link (the Poisson
  // coupling of the estimate adds the plane-stress factor and the transverse means)
  static void elastic_tangent(const LawSection &sec, const Plasticity &pl, double d0,
                              double stretch, double theta, double, const double *hist,
                              double k[6])
  {
    ludwik_tangent(sec, pl, d0, stretch, theta, hist, k, J2_STRIDE, J2_EPX);
    k[3] = k[4] = 0.0;
    k[5] = sec.EIi / d0;
  }
};

// the registry: a law's index is its position here; 0, the elastic law, is the default
using Laws = std::tuple<ElasticLaw, PerfectLaw, LudwikLaw, J2Law>;
constexpr int NLAWS = static_cast<int>(std::tuple_size_v<Laws>);

template <class F, std::size_t... I>
DEMSHELL_INLINE void with_law(int law, F &f, std::index_sequence<I...>)
{
  (void) ((law == static_cast<int>(I) ? (f(std::tuple_element_t<I, Laws>{}), true) : false) ||
          ...);
}

// calls f(Law{}) with the entry of law index `law`
template <class F> DEMSHELL_INLINE void with_law(int law, F &&f)
{
  with_law(law, f, std::make_index_sequence<NLAWS>{});
}

template <class F, std::size_t... I> void for_each_law(F &f, std::index_sequence<I...>)
{
  (f(std::tuple_element_t<I, Laws>{}, static_cast<int>(I)), ...);
}

// calls f(Law{}, index) for every law
template <class F> void for_each_law(F &&f)
{
  for_each_law(f, std::make_index_sequence<NLAWS>{});
}

// the index of the plastic law named `name`, -1 if there is none
int plastic_law(const std::string &name);
// the plastic laws' names for messages: 'perfect' or 'ludwik'
std::string plastic_law_names();
// the plastic laws that take keyword `key`, for messages: 'plastic ludwik' and 'plastic j2'
std::string laws_taking(const std::string &key);
// every law's keywords, each once, for messages: 'layers', ...
std::string law_keyword_names();

}    // namespace DEMShell

#endif
