/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Tangent-plane directions of the Poisson coupling (fix dem/shell/poisson weights
   tangent). On a curved surface two chords of the same row meet at an angle (2 pi / n
   on a ring of n), so with 3-D chord directions each counts as transverse to the other;
   measured in the tangent plane of their shared atom they are opposite.

   At atom i, link k's direction is turned by the rotation that takes the chord's
   reference direction into the atom's tangent plane: c_k = F_k e1 (the reference chord
   carried by atom i's frame F_k = q_i p_k of the bond) turned about n x c_k onto the
   plane normal to n, where n = q_i n0 is the atom's reference normal carried by the atom:
   n0 the unit mean, in the atom's body frame, of its links' reference normals p_k e3 when
   the atom's normal is first made (links of a type with its own section normal, webs and
   stiffeners, do not count; with none the chords are used). Both c_k and n turn with the
   atom, so the rotation is a constant of the reference geometry: its sine s = n0 . p_k e1
   (the tilt, TangentTilt) is made once per neighbour-list build, not every step; what the
   deformation turns a link out of the plane still counts as with chord directions, and on
   a flat reference (c_k normal to n) the directions are the chords' to rounding.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_TANGENT_H
#define DEMSHELL_TANGENT_H

#include "dem_shell_math.h"

#include <cmath>

namespace DEMShell {

// a link whose reference chord leaves the tangent plane by more than 60 degrees (a web at
// a junction) keeps its chord direction: |n . c| at and above this
constexpr double TANGENT_TILT_LIMIT = 0.8660254037844386;

// |s| < limit ? s : 0, of one value or lane by lane
inline double below_or_zero(double s, double limit)
{
  return std::fabs(s) < limit ? s : 0.0;
}
DEMSHELL_INLINE Vec4 below_or_zero(const Vec4 &s, double limit)
{
  return select4(abs4(s) < limit, s, Vec4{});
}

/* the rotation in the plane of the unit c and the unit n that takes c onto the plane
   normal to n (through the angle asin(n . c)), by its sine s = n . c: g = sqrt(1 - s^2),
   with g - 1 and 1 / g; the identity (s = 0) when n is zero or c too steep */
template <class T> struct TangentTilt {
  T s, g_minus_1, inv_g;
};
template <class T> inline TangentTilt<T> tangent_tilt(const T &n_dot_c)
{
  const T s = below_or_zero(n_dot_c, TANGENT_TILT_LIMIT);
  const T g = root(1.0 - s * s);
  return {s, -s * s / (1.0 + g), 1.0 / g};    // g - 1 without cancellation
}

/* t turned by the tilt's rotation: with u = (c - s n)/g it maps (t.u) u + (t.n) n to
   ((t.u) g + (t.n) s) u + ((t.n) g - (t.u) s) n */
template <class T>
inline void tangent_direction(const T *t, const T *c, const T *n, const TangentTilt<T> &tilt,
                              T *out)
{
  const T u[3] = {(c[0] - tilt.s * n[0]) * tilt.inv_g, (c[1] - tilt.s * n[1]) * tilt.inv_g,
                  (c[2] - tilt.s * n[2]) * tilt.inv_g};
  const T tu = dot3(t, u), tn = dot3(t, n);
  const T along_u = tilt.g_minus_1 * tu + tilt.s * tn;
  const T along_n = tilt.g_minus_1 * tn - tilt.s * tu;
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
