/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Small vector and unit-quaternion helpers (the wheel ships no math_extra.h).
   Quaternions are (w, x, y, z) and rotate body vectors into the space frame.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_MATH_H
#define DEMSHELL_MATH_H

#include <cmath>
#include <cstring>

#if defined(__AVX__)
#include <immintrin.h>
#endif

// the per-bond kernels are called once per bond and step: always inline them
#if defined(__GNUC__)
#define DEMSHELL_INLINE inline __attribute__((always_inline))
#else
#define DEMSHELL_INLINE inline
#endif

namespace DEMShell {

// dot3, norm3, qmul, qconjmul, quat_to_mat and rotate_by also work on blocks of bonds (T = Vec4)
template <class T> inline T dot3(const T *a, const T *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// c = a * b (Hamilton product)
template <class T> inline void qmul(const T *a, const T *b, T *c)
{
  c[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  c[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  c[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  c[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// c = conj(a) * b
template <class T> inline void qconjmul(const T *a, const T *b, T *c)
{
  c[0] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  c[1] = a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
  c[2] = a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1];
  c[3] = a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0];
}

inline void qnormalize(double *q)
{
  const double inv = 1.0 / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  q[0] *= inv;
  q[1] *= inv;
  q[2] *= inv;
  q[3] *= inv;
}

// four doubles in one vector register (GCC and Clang vector extension)
typedef double Vec4 __attribute__((vector_size(4 * sizeof(double))));

DEMSHELL_INLINE Vec4 load4(const double *p)
{
  Vec4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

DEMSHELL_INLINE void store4(double *p, const Vec4 &v)
{
  std::memcpy(p, &v, sizeof(v));
}

/* a block of bonds is computed a lane of Vec4 each: the same arithmetic in every lane,
   so a bond's result does not depend on its lane or on the other bonds of its block.
   (Eight lanes in 512-bit registers were slower on this project's test machine, which
   lowers its clock for them.) Comparisons of Vec4 give Mask4, whose lanes are 0 or -1 */
constexpr int LANES = 4;
typedef long long Mask4 __attribute__((vector_size(4 * sizeof(long long))));

// columns[c][l] = rows[l][c]
DEMSHELL_INLINE void transpose4(const Vec4 rows[4], Vec4 columns[4])
{
#if defined(__clang__)
#define DEMSHELL_SHUFFLE(a, b, i, j, k, l) __builtin_shufflevector(a, b, i, j, k, l)
#else
#define DEMSHELL_SHUFFLE(a, b, i, j, k, l) __builtin_shuffle(a, b, Mask4{i, j, k, l})
#endif
  const Vec4 even01 = DEMSHELL_SHUFFLE(rows[0], rows[1], 0, 4, 2, 6);
  const Vec4 odd01 = DEMSHELL_SHUFFLE(rows[0], rows[1], 1, 5, 3, 7);
  const Vec4 even23 = DEMSHELL_SHUFFLE(rows[2], rows[3], 0, 4, 2, 6);
  const Vec4 odd23 = DEMSHELL_SHUFFLE(rows[2], rows[3], 1, 5, 3, 7);
  columns[0] = DEMSHELL_SHUFFLE(even01, even23, 0, 1, 4, 5);
  columns[1] = DEMSHELL_SHUFFLE(odd01, odd23, 0, 1, 4, 5);
  columns[2] = DEMSHELL_SHUFFLE(even01, even23, 2, 3, 6, 7);
  columns[3] = DEMSHELL_SHUFFLE(odd01, odd23, 2, 3, 6, 7);
#undef DEMSHELL_SHUFFLE
}

// lane by lane, a where mask is set (-1), b where it is not (0)
DEMSHELL_INLINE Vec4 select4(const Mask4 &mask, const Vec4 &a, const Vec4 &b)
{
  return (Vec4)(((Mask4)a & mask) | ((Mask4)b & ~mask));
}

inline double root(double x)
{
  return std::sqrt(x);
}

// vectorised by the compiler (with -fno-math-errno, as the plugin is built)
DEMSHELL_INLINE Vec4 root(const Vec4 &v)
{
  Vec4 result;
  for (int l = 0; l < LANES; l++) result[l] = std::sqrt(v[l]);
  return result;
}

// loops over groups of lanes that run side by side: unrolled
#if defined(__clang__)
#define DEMSHELL_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define DEMSHELL_UNROLL _Pragma("GCC unroll 4")
#else
#define DEMSHELL_UNROLL
#endif

/* Helpers for four values at a time (fibres of a section), a lane of Vec4 each: every
   lane's result depends on its own inputs only. */
DEMSHELL_INLINE Vec4 splat4(double x)
{
  return Vec4{x, x, x, x};
}

DEMSHELL_INLINE Vec4 abs4(const Vec4 &x)
{
  return (Vec4)((Mask4)x & Mask4{~(1LL << 63), ~(1LL << 63), ~(1LL << 63), ~(1LL << 63)});
}

// lane by lane, a where mask is set (-1), b where it is not (0); one blend with AVX
DEMSHELL_INLINE Vec4 blend4(const Mask4 &mask, const Vec4 &a, const Vec4 &b)
{
#if defined(__AVX__)
  return (Vec4) _mm256_blendv_pd((__m256d) b, (__m256d) a, (__m256d) mask);
#else
  return select4(mask, a, b);
#endif
}

DEMSHELL_INLINE bool any4(const Mask4 &m)
{
#if defined(__AVX__)
  return _mm256_movemask_pd((__m256d) m) != 0;
#else
  return (m[0] | m[1] | m[2] | m[3]) != 0;
#endif
}

DEMSHELL_INLINE bool all4(const Mask4 &m)
{
#if defined(__AVX__)
  return _mm256_movemask_pd((__m256d) m) == 15;
#else
  return (m[0] & m[1] & m[2] & m[3]) != 0;
#endif
}

/* log1p of four values x > -1, finite: the fdlibm/musl algorithm (1 + x = 2^k u with u
   in [sqrt(2)/2, sqrt(2)), a correction term for the rounding of 1 + x, and a
   degree-14 odd polynomial in s = f / (2 + f), f = u - 1), without branches. Error
   below 1 ulp (0.74 ulp measured on 4e6 arguments in [-0.5, 1e6) against long double;
   glibc's log1p, which the scalar code called, 0.85 ulp: the two differ by 1 ulp in
   about 0.6 % of the arguments). */
DEMSHELL_INLINE Vec4 log1p4(const Vec4 &x)
{
  const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  const double Lg1 = 6.666666666666735130e-01, Lg2 = 3.999999999940941908e-01,
               Lg3 = 2.857142874366239149e-01, Lg4 = 2.222219843214978396e-01,
               Lg5 = 1.818357216161805012e-01, Lg6 = 1.531383769920937332e-01,
               Lg7 = 1.479819860511658591e-01;
  const Vec4 one = splat4(1.0), zero = splat4(0.0);
  // sqrt(2)/2 <= 1 + x < sqrt(2): no reduction, f = x exactly, no correction
  const Mask4 near = (x < 0.41421356237309492343) & (x > -0.29289321881345243);
  Vec4 f = x, correction = zero, dk = zero;
  if (!all4(near)) {    // strains beyond -0.29 .. 0.41: 1 + x = 2^k u
    const Vec4 u = one + x;
    Mask4 hu = ((Mask4)u >> 32) + (0x3ff00000 - 0x3fe6a09e);    // high words, shifted
    const Mask4 k = (hu >> 20) - 0x3ff;
    // the rounding of 1 + x, relative: log(1 + x) - log(u) to first order
    const Vec4 c = blend4(k >= 2, one - (u - x), x - (u - one)) / u;
    hu = (hu & 0x000fffff) + 0x3fe6a09e;
    const Vec4 reduced = (Vec4)((hu << 32) | ((Mask4)u & 0xffffffffLL));
    f = blend4(near, x, reduced - one);
    correction = blend4(near | (k >= 54), zero, c);
    // k as a double (|k| < 2^51): the bits of 1.5 2^52 + k, less 1.5 2^52
    dk = (Vec4)((k & ~near) + 0x4338000000000000LL) - 6755399441055744.0;
  }
  const Vec4 hfsq = 0.5 * f * f;
  const Vec4 s = f / (2.0 + f);
  const Vec4 z = s * s, w = z * z;
  const Vec4 t1 = w * (Lg2 + w * (Lg4 + w * Lg6));
  const Vec4 t2 = z * (Lg1 + w * (Lg3 + w * (Lg5 + w * Lg7)));
  return s * (hfsq + (t2 + t1)) + (dk * ln2_lo + correction) - hfsq + f + dk * ln2_hi;
}

// the sum of the four lanes, in a fixed order
DEMSHELL_INLINE double lane_sum(const Vec4 &v) { return (v[0] + v[1]) + (v[2] + v[3]); }

// the first `count` values of p (count <= 4), zero beyond
DEMSHELL_INLINE Vec4 load_part4(const double *p, int count)
{
  if (count >= LANES) return load4(p);
  Vec4 v = splat4(0.0);
  for (int l = 0; l < count; l++) v[l] = p[l];
  return v;
}


template <class T> inline T norm3(const T *a)
{
  return root(dot3(a, a));
}

// rotation matrix R(q), row-major: space = R * body; columns are the body axes in space
template <class T> inline void quat_to_mat(const T *q, T R[3][3])
{
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  R[0][0] = w * w + x * x - y * y - z * z;
  R[0][1] = 2.0 * (x * y - w * z);
  R[0][2] = 2.0 * (x * z + w * y);
  R[1][0] = 2.0 * (x * y + w * z);
  R[1][1] = w * w - x * x + y * y - z * z;
  R[1][2] = 2.0 * (y * z - w * x);
  R[2][0] = 2.0 * (x * z - w * y);
  R[2][1] = 2.0 * (y * z + w * x);
  R[2][2] = w * w - x * x - y * y + z * z;
}

// v turned by the unit quaternion q (body to space, as quat_to_mat): v + w t + q_v x t
// with t = 2 q_v x v
template <class T> inline void rotate_by(const T *q, const T *v, T *out)
{
  const T t[3] = {2.0 * (q[2] * v[2] - q[3] * v[1]), 2.0 * (q[3] * v[0] - q[1] * v[2]),
                  2.0 * (q[1] * v[1] - q[2] * v[0])};
  const T turned[3] = {v[0] + q[0] * t[0] + (q[2] * t[2] - q[3] * t[1]),
                       v[1] + q[0] * t[1] + (q[3] * t[0] - q[1] * t[2]),
                       v[2] + q[0] * t[2] + (q[1] * t[1] - q[2] * t[0])};
  for (int c = 0; c < 3; c++) out[c] = turned[c];
}

// unit quaternion of the orthonormal frame whose columns are e1, e2, e3 (Shepperd's method)
inline void frame_to_quat(const double *e1, const double *e2, const double *e3, double *q)
{
  const double m00 = e1[0], m11 = e2[1], m22 = e3[2];
  const double tr = m00 + m11 + m22;
  if (tr >= m00 && tr >= m11 && tr >= m22) {
    const double s = 2.0 * std::sqrt(1.0 + tr);
    q[0] = 0.25 * s;
    q[1] = (e2[2] - e3[1]) / s;
    q[2] = (e3[0] - e1[2]) / s;
    q[3] = (e1[1] - e2[0]) / s;
  } else if (m00 >= m11 && m00 >= m22) {
    const double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);
    q[0] = (e2[2] - e3[1]) / s;
    q[1] = 0.25 * s;
    q[2] = (e2[0] + e1[1]) / s;
    q[3] = (e3[0] + e1[2]) / s;
  } else if (m11 >= m22) {
    const double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);
    q[0] = (e3[0] - e1[2]) / s;
    q[1] = (e2[0] + e1[1]) / s;
    q[2] = 0.25 * s;
    q[3] = (e3[1] + e2[2]) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);
    q[0] = (e1[1] - e2[0]) / s;
    q[1] = (e3[0] + e1[2]) / s;
    q[2] = (e3[1] + e2[2]) / s;
    q[3] = 0.25 * s;
  }
  qnormalize(q);
}

/* Rotation of angle theta about n in the quarter-angle form t = tan(theta/4) n, x = |t|^2:
   atan(|t|)/|t| and (arc - 1)/theta^2 with arc = (theta/2)/sin(theta/2) = (1 + x) atan(|t|)/|t|.
   For theta <= 0.2 (x <= 0.0025) both are power series in x, truncated below 2e-17 of
   their value and evaluated by Estrin's scheme so that the two short chains run side by
   side; the closed form of the excess loses digits there by cancellation. Beyond, the
   library atan and the closed form. */
template <class T> DEMSHELL_INLINE void quarter_angle_power_series(const T &x, T &ratio, T &excess)
{
  const T x2 = x * x, x4 = x2 * x2;
  ratio = (1.0 - x * (1.0 / 3.0)) + x2 * (1.0 / 5.0 - x * (1.0 / 7.0)) +
      x4 * (1.0 / 9.0 - x * (1.0 / 11.0));
  excess = (1.0 / 24.0 + x * (7.0 / 360.0)) + x2 * (-1.0 / 210.0 + x * (67.0 / 28350.0)) +
      x4 * (-197.0 / 133650.0 + x * (439441.0 / 425675250.0));
}

inline void quarter_angle_closed_form(double x, double theta2_of_ratio_sq, double &ratio,
                                      double &excess)
{
  const double t = std::sqrt(x);
  ratio = std::atan(t) / t;
  excess = ((1.0 + x) * ratio - 1.0) / (theta2_of_ratio_sq * ratio * ratio);
}

inline void quarter_angle_series(double x, double theta2_of_ratio_sq, double &ratio,
                                 double &excess)
{
  if (x <= 0.0025)
    quarter_angle_power_series(x, ratio, excess);
  else
    quarter_angle_closed_form(x, theta2_of_ratio_sq, ratio, excess);
}

// the same for a block of rotations: the series in every lane, the closed form where needed
inline void quarter_angle_series(const Vec4 &x, const Vec4 &theta2_of_ratio_sq, Vec4 &ratio,
                                 Vec4 &excess)
{
  quarter_angle_power_series(x, ratio, excess);
  for (int l = 0; l < LANES; l++)
    if (x[l] > 0.0025) {
      double lane_ratio, lane_excess;
      quarter_angle_closed_form(x[l], theta2_of_ratio_sq[l], lane_ratio, lane_excess);
      ratio[l] = lane_ratio;
      excess[l] = lane_excess;
    }
}

}    // namespace DEMShell

#endif
