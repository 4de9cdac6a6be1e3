/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Coefficients of the material laws, see dem_shell_laws.h.
------------------------------------------------------------------------- */

#include "dem_shell_laws.h"

#include "error.h"
#include "lammps.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <vector>

using namespace LAMMPS_NS;

namespace DEMShell {

/* ---------------------------------------------------------------------- */

const char *CoeffReader::word(const char *usage)
{
  if (next >= narg) utils::missing_cmd_args(FLERR, usage, lmp->error);
  return arg[next++];
}

double CoeffReader::value(const char *text) const
{
  return utils::numeric(FLERR, text, false, lmp);
}

double CoeffReader::positive(const char *usage, const char *what)
{
  const char *text = word(usage);
  const double v = value(text);
  if (!(v > 0.0) || !std::isfinite(v)) fail(fmt::format("{} = {} must be finite and > 0", what, text));
  return v;
}

double CoeffReader::non_negative(const char *usage, const char *what)
{
  const char *text = word(usage);
  const double v = value(text);
  if (!(v >= 0.0) || !std::isfinite(v))
    fail(fmt::format("{} = {} must be finite and >= 0", what, text));
  return v;
}

int CoeffReader::integer(const char *usage)
{
  return utils::inumeric(FLERR, word(usage), false, lmp);
}

void CoeffReader::fail(const std::string &message) const
{
  lmp->error->all(FLERR, "bond_coeff dem/shell: " + message);
}

/* ----------------------------------------------------------------------
   plastic perfect stress S | strain e
------------------------------------------------------------------------- */

void PerfectLaw::parse(CoeffReader &in, double E, Plasticity &pl)
{
  const char *usage = "bond_coeff dem/shell plastic perfect stress|strain V";
  const std::string kind = in.word(usage);
  if (kind == "stress")
    pl.sigma_y = in.positive(usage, "yield stress");
  else if (kind == "strain")
    pl.sigma_y = E * in.positive(usage, "yield strain");
  else
    in.fail(fmt::format("plastic perfect: yield given as '{}', expected 'stress' or 'strain'", kind));
}

std::string PerfectLaw::text(const Plasticity &pl)
{
  return fmt::format(" plastic perfect stress {:.17g}", pl.sigma_y);
}

/* ----------------------------------------------------------------------
   plastic ludwik sigma_y K n, layers N
------------------------------------------------------------------------- */

namespace {
// sigma_y K n of Ludwik's hardening curve sigma~ = sigma_y + K eps_p^n
void parse_ludwik_hardening(CoeffReader &in, Plasticity &pl, const char *usage)
{
  pl.sigma_y = in.positive(usage, "Ludwik yield stress sigma_y");
  pl.K = in.non_negative(usage, "Ludwik hardening coefficient K");
  const char *n = in.word(usage);
  pl.n = in.value(n);
  if (!(pl.n > 0.0 && pl.n <= 1.0))
    in.fail(fmt::format("Ludwik hardening exponent n = {} must lie in (0, 1]", n));
}
}    // namespace

void LudwikLaw::parse(CoeffReader &in, double /*E*/, Plasticity &pl)
{
  parse_ludwik_hardening(in, pl, "bond_coeff dem/shell plastic ludwik sigma_y K n");
}

namespace {
bool layers_keyword(const std::string &key, CoeffReader &in, Plasticity &pl)
{
  if (key != "layers") return false;
  pl.nlayer = in.integer("bond_coeff dem/shell layers");
  if (pl.nlayer < 3 || pl.nlayer > MAX_LAYERS)
    in.fail(fmt::format("layers N = {} must lie in 3..{} (Gauss-Lobatto points through the "
                        "thickness; 3 integrate elastic bending exactly)",
                        pl.nlayer, MAX_LAYERS));
  return true;
}
}    // namespace

bool LudwikLaw::keyword(const std::string &key, CoeffReader &in, Plasticity &pl)
{
  if (layers_keyword(key, in, pl)) return true;
  if (key == "twist") {
    const std::string kind = in.word("bond_coeff dem/shell twist elastic|plastic");
    if (kind != "elastic" && kind != "plastic")
      in.fail(fmt::format("twist '{}': expected 'elastic' (the paper's spring) or 'plastic' "
                          "(shear points through the thickness)", kind));
    pl.twist_plastic = kind == "plastic";
    return true;
  }
  if (key != "width_layers") return false;
  pl.nwidth = in.integer("bond_coeff dem/shell width_layers");
  if (pl.nwidth != 1 && (pl.nwidth < 3 || pl.nwidth > MAX_WIDTH_LAYERS))
    in.fail(fmt::format("width_layers M = {} must be 1 (in-plane bending elastic) or lie in "
                        "3..{} (Gauss-Lobatto points across the width; 3 integrate elastic "
                        "in-plane bending exactly)",
                        pl.nwidth, MAX_WIDTH_LAYERS));
  return true;
}

void LudwikLaw::derive(Plasticity &pl)
{
  lobatto_rule(pl.nlayer, pl.fibre_z, pl.weight);
  pl.fibre_z2 = 0.0;
  for (int k = 0; k < pl.nlayer; k++) {
    pl.fibre_z2 += pl.weight[k] * pl.fibre_z[k] * pl.fibre_z[k];
    pl.fibre_inv_z[k] = pl.fibre_z[k] != 0.0 ? 1.0 / pl.fibre_z[k] : 0.0;
  }
  pl.ludwik_power = ludwik_integer_power(pl.n);
  if (pl.nwidth > 1) {
    lobatto_rule(pl.nwidth, pl.fibre_y, pl.weight_y);
  } else {
    pl.fibre_y[0] = 0.0;
    pl.weight_y[0] = 1.0;
  }
}

std::string LudwikLaw::text(const Plasticity &pl)
{
  return fmt::format(" plastic ludwik {:.17g} {:.17g} {:.17g} layers {}{}{}", pl.sigma_y, pl.K,
                     pl.n, pl.nlayer, pl.nwidth > 1 ? fmt::format(" width_layers {}", pl.nwidth) : "",
                     pl.twist_plastic ? " twist plastic" : "");
}

/* ----------------------------------------------------------------------
   plastic j2 sigma_y K n, layers N (as ludwik's)
------------------------------------------------------------------------- */

bool J2Law::keyword(const std::string &key, CoeffReader &in, Plasticity &pl)
{
  return layers_keyword(key, in, pl);
}

void J2Law::parse(CoeffReader &in, double /*E*/, Plasticity &pl)
{
  parse_ludwik_hardening(in, pl, "bond_coeff dem/shell plastic j2 sigma_y K n");
}

std::string J2Law::text(const Plasticity &pl)
{
  return fmt::format(" plastic j2 {:.17g} {:.17g} {:.17g} layers {}", pl.sigma_y, pl.K, pl.n,
                     pl.nlayer);
}

/* ---------------------------------------------------------------------- */

namespace {
bool has_keyword(const char *keywords, const std::string &key)
{
  for (const auto &word : utils::split_words(keywords))
    if (word == key) return true;
  return false;
}

std::string quoted_list(const std::vector<std::string> &items, const char *last)
{
  std::string list;
  for (size_t k = 0; k < items.size(); k++)
    list += (k == 0 ? "" : (k + 1 == items.size() ? last : ", ")) + items[k];
  return list;
}
}    // namespace

int plastic_law(const std::string &name)
{
  int found = -1;
  for_each_law([&](auto law, int index) {
    if (law.plastic && name == law.name) found = index;
  });
  return found;
}

std::string plastic_law_names()
{
  std::vector<std::string> names;
  for_each_law([&](auto law, int) {
    if (law.plastic) names.push_back(fmt::format("'{}'", law.name));
  });
  return quoted_list(names, " or ");
}

std::string laws_taking(const std::string &key)
{
  std::vector<std::string> names;
  for_each_law([&](auto law, int) {
    if (has_keyword(law.keywords, key)) names.push_back(fmt::format("'plastic {}'", law.name));
  });
  return quoted_list(names, " and ");
}

std::string law_keyword_names()
{
  std::vector<std::string> names;
  for_each_law([&](auto law, int) {
    for (const auto &word : utils::split_words(law.keywords))
      if (std::find(names.begin(), names.end(), word) == names.end()) names.push_back(word);
  });
  std::string list;
  for (const auto &word : names) list += fmt::format("'{}', ", word);
  return list;
}

}    // namespace DEMShell
