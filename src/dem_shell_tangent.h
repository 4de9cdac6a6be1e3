/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Tangent-plane directions of the Poisson coupling (fix dem/shell/poisson weights
   tangent). On a curved surface two chords of the same row meet at an angle (2 pi / n
   on a ring of n), so with 3-D chord directions each counts as transverse to the other;
   measured in the tangent plane of their shared atom they are opposite.

   At atom i, link k's direction is turned by the rotation that takes the chord's
   reference direction into the atom's tangent plane: c_k = F_k e1 (the reference chord
   carried by atom i's frame F_k = q_i p_k of the bond) turned about n x c_k onto the
   plane normal to n, where n is the atom's normal, the mean of its links' reference
   normals F_k e3 carried by the atom (links of a type with its own section normal, webs
   and stiffeners, do not count; with none left the chords are used). Both c_k and n turn
   with the atom (the bond history's p_k are constant), so the rotation
   is a constant of the reference geometry carried by the atom: what the deformation turns
   a link out of the plane still counts as with chord directions, and on a flat reference
   (c_k normal to n) the directions are the chords' to rounding.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_TANGENT_H
#define DEMSHELL_TANGENT_H

#include "dem_shell_math.h"

#include <cmath>

namespace DEMShell {

// a link whose reference chord leaves the tangent plane by more than 60 degrees (a web at
// a junction) keeps its chord direction: |n . c| at and above this
constexpr double TANGENT_TILT_LIMIT = 0.8660254037844386;

// |s| < limit ? s : 0, and x > 0 ? 1/x : 0, of one value or lane by lane
inline double below_or_zero(double s, double limit)
{
  return std::fabs(s) < limit ? s : 0.0;
}
DEMSHELL_INLINE Vec4 below_or_zero(const Vec4 &s, double limit)
{
  return select4(abs4(s) < limit, s, Vec4{});
}
inline double inverse_or_zero(double x)
{
  return x > 0.0 ? 1.0 / x : 0.0;
}
DEMSHELL_INLINE Vec4 inverse_or_zero(const Vec4 &x)
{
  const Mask4 positive = x > 0.0;
  return select4(positive, 1.0 / select4(positive, x, splat4(1.0)), Vec4{});
}

// unit n of a sum of normals, zero for a zero sum (an atom without acting links); of one
// atom (T = double) or of a lane each (Vec4)
template <class T> inline void unit_normal(const T *sum, T *n)
{
  const T inv = inverse_or_zero(root(dot3(sum, sum)));
  const T unit[3] = {sum[0] * inv, sum[1] * inv, sum[2] * inv};    // n may be sum
  for (int c = 0; c < 3; c++) n[c] = unit[c];
}

/* t turned by the rotation in the plane of c and n that takes the unit c onto the plane
   normal to the unit n (through the angle asin(n . c)); t itself when n is zero or c too
   steep (s = 0 then, and the rotation is the identity exactly). With s = n . c,
   g = sqrt(1 - s^2), u = (c - s n)/g: the rotation maps (t.u) u + (t.n) n to
   ((t.u) g + (t.n) s) u + ((t.n) g - (t.u) s) n */
template <class T> inline void tangent_direction(const T *t, const T *c, const T *n, T *out)
{
  const T s = below_or_zero(dot3(n, c), TANGENT_TILT_LIMIT);
  const T g = root(1.0 - s * s);
  const T g_minus_1 = -s * s / (1.0 + g);    // g - 1 without cancellation
  const T inv_g = 1.0 / g;
  const T u[3] = {(c[0] - s * n[0]) * inv_g, (c[1] - s * n[1]) * inv_g,
                  (c[2] - s * n[2]) * inv_g};
  const T tu = dot3(t, u), tn = dot3(t, n);
  const T along_u = g_minus_1 * tu + s * tn, along_n = g_minus_1 * tn - s * tu;
  for (int k = 0; k < 3; k++) out[k] = t[k] + along_u * u[k] + along_n * n[k];
}

// (I - u u^T) : S of a symmetric S (diagonal xx yy zz, off-diagonal xy xz yz) and unit u,
// i.e. the sum over an atom's links of x_k (1 - (u . u_k)^2) when S = sum x_k u_k u_k^T
template <class T> inline T tangent_weighted(const T *u, const T *diagonal, const T *off)
{
  return (diagonal[0] + diagonal[1] + diagonal[2]) -
      (u[0] * u[0] * diagonal[0] + u[1] * u[1] * diagonal[1] + u[2] * u[2] * diagonal[2] +
       2.0 * (u[0] * u[1] * off[0] + u[0] * u[2] * off[1] + u[1] * u[2] * off[2]));
}

}    // namespace DEMShell

#endif
