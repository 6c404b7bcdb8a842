/* Fused kernels of the core: each reads its inputs once and writes its output once.
 *
 * Plain C over raw float64 buffers, with no Python API: core/_native.py loads the
 * library with ctypes (which releases the GIL for the call) and passes each array's
 * address. Arrays are C-contiguous rows; a row stride of 0 broadcasts one row. The
 * arithmetic is that of the numpy reference kernels, term for term, in the same order,
 * so the two agree to the last bit unless the compiler contracts a * b + c into a fused
 * multiply-add (-ffp-contract=off forbids it).
 */
#include <math.h>
#include <stdint.h>

typedef int64_t i64;

/* Hamilton products r = p q, quaternions as (w, x, y, z). */
void rs_compose(const double *restrict p, i64 p_stride, const double *restrict q, i64 q_stride,
                double *restrict r, i64 n) {
    for (i64 i = 0; i < n; i++) {
        const double *a = p + i * p_stride, *b = q + i * q_stride;
        double aw = a[0], ax = a[1], ay = a[2], az = a[3];
        double bw = b[0], bx = b[1], by = b[2], bz = b[3];
        double *out = r + 4 * i;
        out[0] = aw * bw - ax * bx - ay * by - az * bz;
        out[1] = aw * bx + ax * bw + ay * bz - az * by;
        out[2] = aw * by - ax * bz + ay * bw + az * bx;
        out[3] = aw * bz + ax * by - ay * bx + az * bw;
    }
}

/* The matrix of one unit quaternion, row-major, column-vector convention (v' = M v). */
static inline void matrix_of(const double *a, double m[9]) {
    double w = a[0], x = a[1], y = a[2], z = a[3];
    double ww = w * w, xx = x * x, yy = y * y, zz = z * z;
    double xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
    m[0] = ww + xx - yy - zz;
    m[1] = 2.0 * xy - 2.0 * wz;
    m[2] = 2.0 * xz + 2.0 * wy;
    m[3] = 2.0 * xy + 2.0 * wz;
    m[4] = ww - xx + yy - zz;
    m[5] = 2.0 * yz - 2.0 * wx;
    m[6] = 2.0 * xz - 2.0 * wy;
    m[7] = 2.0 * yz + 2.0 * wx;
    m[8] = ww - xx - yy + zz;
}

/* Rotation matrices (n, 3, 3) of unit quaternions; rows != 0 gives the transpose (v' = v M). */
void rs_matrix_from_quaternion(const double *restrict q, double *restrict out, i64 n, int rows) {
    for (i64 i = 0; i < n; i++) {
        double m[9];
        matrix_of(q + 4 * i, m);
        double *o = out + 9 * i;
        if (rows) {
            o[0] = m[0]; o[1] = m[3]; o[2] = m[6];
            o[3] = m[1]; o[4] = m[4]; o[5] = m[7];
            o[6] = m[2]; o[7] = m[5]; o[8] = m[8];
        } else {
            for (int k = 0; k < 9; k++) o[k] = m[k];
        }
    }
}

/* v' = R(q) v for 3D vectors, through the matrix of q. */
int rs_rotate(const double *restrict q, i64 q_stride, const double *restrict v, i64 v_stride,
              double *restrict out, i64 n) {
    double m[9] = {0.0};
    int not_finite = 0;
    if (q_stride == 0 && n > 0) matrix_of(q, m);
    for (i64 i = 0; i < n; i++) {
        if (q_stride != 0) matrix_of(q + i * q_stride, m);
        const double *u = v + i * v_stride;
        double *o = out + 3 * i;
        o[0] = m[0] * u[0] + m[1] * u[1] + m[2] * u[2];
        o[1] = m[3] * u[0] + m[4] * u[1] + m[5] * u[2];
        o[2] = m[6] * u[0] + m[7] * u[1] + m[8] * u[2];
        /* in the same pass: a non-finite input, or a sum that overflowed, leaves an inf or NaN here */
        not_finite |= !(fabs(o[0]) <= 1.7976931348623157e308) | !(fabs(o[1]) <= 1.7976931348623157e308) |
                      !(fabs(o[2]) <= 1.7976931348623157e308);
    }
    return not_finite;
}

/* Shepperd's unit quaternions of 3x3 matrices, with each matrix's determinant and orthogonality defect
 * |M^T M - I|_F, in one pass. rows != 0 reads each matrix as its transpose (row-vector convention). Of the four
 * formulas for q, each row uses the one of the largest pivot (the first largest), as the numpy reference does.
 * Returns 0, or bit 1 when a number is not finite and bit 2 when a matrix needs rescaling (an entry beyond 1e100,
 * or a first entry below 1e-100 in size): then the outputs are void, and the caller takes the careful path. */
int rs_shepperd(const double *restrict in, double *restrict q, double *restrict det, double *restrict defect,
                i64 n, int rows) {
    static const int shepperd[4][4] = {{0, 4, 5, 6}, {4, 1, 7, 8}, {5, 7, 2, 9}, {6, 8, 9, 3}};
    int not_finite = 0, out_of_range = 0;
    for (i64 i = 0; i < n; i++) {
        const double *a = in + 9 * i;
        double m[9];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) m[3 * r + c] = rows ? a[3 * c + r] : a[3 * r + c];
        out_of_range |= !(fabs(a[0]) >= 1e-100);
        for (int k = 0; k < 9; k++) {
            not_finite |= !(fabs(a[k]) <= 1.7976931348623157e308);
            out_of_range |= !(fabs(a[k]) <= 1e100);
        }
        double d = m[4] * m[8];
        d -= m[7] * m[5];
        d *= m[0];
        double t = m[7] * m[2];
        t -= m[1] * m[8];
        t *= m[3];
        d += t;
        t = m[1] * m[5];
        t -= m[4] * m[2];
        t *= m[6];
        d += t;
        det[i] = d;
        /* columns k of M: (m[k], m[3 + k], m[6 + k]) */
        double diagonal = 0.0, total;
        for (int k = 0; k < 3; k++) {
            double e = m[k] * m[k] + m[3 + k] * m[3 + k] + m[6 + k] * m[6 + k] - 1.0;
            diagonal = k ? diagonal + e * e : e * e;
        }
        total = diagonal;
        static const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
        for (int k = 0; k < 3; k++) {
            int u = pairs[k][0], v = pairs[k][1];
            double e = m[u] * m[v] + m[3 + u] * m[3 + v] + m[6 + u] * m[6 + v];
            e *= e;
            total += e + e;
        }
        /* entries beyond the float range can make a product inf - inf = NaN: the diagonal then is inf */
        defect[i] = sqrt(fmax(total, diagonal));
        double s[10];
        s[0] = m[0] + m[4] + m[8] + 1.0;
        s[1] = m[0] - m[4] - m[8] + 1.0;
        s[2] = -m[0] + m[4] - m[8] + 1.0;
        s[3] = -m[0] - m[4] + m[8] + 1.0;
        s[4] = -m[5] + m[7];
        s[5] = m[2] - m[6];
        s[6] = -m[1] + m[3];
        s[7] = m[1] + m[3];
        s[8] = m[2] + m[6];
        s[9] = m[5] + m[7];
        double low = s[0] > s[1] ? s[0] : s[1], high = s[2] > s[3] ? s[2] : s[3];
        int pivot = high > low ? (s[3] > s[2] ? 3 : 2) : (s[1] > s[0] ? 1 : 0);
        double *out = q + 4 * i;
        for (int j = 0; j < 4; j++) out[j] = s[shepperd[pivot][j]];
        double scale = 1.0 / sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
        for (int j = 0; j < 4; j++) out[j] *= scale;
    }
    return not_finite | (out_of_range << 1);
}

/* 1 when every one of count numbers is finite, else 0. Blocks of 512 without a branch, then one test each:
 * the compiler vectorizes the blocks, and a bad block ends the scan. */
int rs_all_finite(const double *restrict a, i64 count) {
    for (i64 start = 0; start < count; start += 512) {
        i64 end = start + 512 < count ? start + 512 : count;
        int bad = 0;
        for (i64 i = start; i < end; i++) bad |= !(fabs(a[i]) <= 1.7976931348623157e308);
        if (bad) return 0;
    }
    return 1;
}

/* Points cos(f a) p + sin(f a) u of great circles, for slerp: sample i takes row k = index[i] (k = 0 for all when
 * index is NULL, one segment) of start p, direction u and angle a, at fraction f[i]. Rows are width 4 (3D) or 2. */
void rs_arc(const double *restrict start, const double *restrict direction, const double *restrict angle,
            const int64_t *restrict index, const double *restrict fraction, double *restrict out, i64 n, int width) {
    for (i64 i = 0; i < n; i++) {
        i64 k = index ? index[i] : 0;
        double theta = fraction[i] * angle[k];
        double c = cos(theta), s = sin(theta);
        const double *p = start + width * k, *u = direction + width * k;
        double *o = out + width * i;
        for (int j = 0; j < width; j++) o[j] = c * p[j] + s * u[j];
    }
}

/* Unit quaternions of rotation vectors (radians), given their angles |r| and the tangents of their quarter
 * angles (numpy's tangent is vectorised): the cosine and sine of the half angle follow as in the numpy reference
 * (core._arrays.cos_sin). */
void rs_quaternion_from_rotation_vector(const double *restrict r, const double *restrict angles,
                                        const double *restrict tangents, double *restrict q, i64 n) {
    for (i64 i = 0; i < n; i++) {
        const double *v = r + 3 * i;
        double angle = angles[i], t = tangents[i], t2 = t * t, inv = 1.0 / (1.0 + t2);
        double c = (1.0 - t2) * inv, s = inv * 2.0 * t;
        double scale = angle > 0.0 ? s / angle : 0.5; /* sin(theta/2) / theta, 1/2 at the identity */
        double *o = q + 4 * i;
        o[0] = c;
        o[1] = v[0] * scale;
        o[2] = v[1] * scale;
        o[3] = v[2] * scale;
    }
}

/* Unit quaternions of modified Rodrigues parameters: ((1 - |p|^2), 2 p) / (1 + |p|^2). Returns 1 when |p|^2
 * reaches 1e300: the outputs are void, and the caller takes the shadow-set path. */
int rs_quaternion_from_mrp(const double *restrict p, double *restrict q, i64 n) {
    int big = 0;
    for (i64 i = 0; i < n; i++) {
        const double *v = p + 3 * i;
        double s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        big |= !(s < 1e300);
        double inv = 1.0 / (1.0 + s);
        double *o = q + 4 * i;
        o[0] = (1.0 - s) * inv;
        inv *= 2.0;
        o[1] = v[0] * inv;
        o[2] = v[1] * inv;
        o[3] = v[2] * inv;
    }
    return big;
}

/* Unit quaternions of Euler angles (n rows of 3) through the (8, 4) table of their convention
 * (core._euler._product_table): q = t T with t the 8 products of the half angles' cosines and sines, index
 * 4 a + 2 b + c for (cos or sin) of angles 0, 1, 2; every table row holds one entry, +-1. The caller passes the tangents of the quarter angles
 * (numpy's tangent is vectorised; libm's, one at a time, costs ten times as much); the cosines and sines follow
 * from them as in the numpy reference (core._arrays.cos_sin). */
void rs_quaternion_from_euler(const double *restrict tangents, const double *restrict table, double *restrict q,
                              i64 n) {
    /* Each row of the table has one entry, +-1: product p goes to component slot[p] with sign[p]. In index order,
     * as the reference's matrix product adds them (its zero terms change nothing). */
    int slot[8];
    double sign[8];
    for (int p = 0; p < 8; p++) {
        slot[p] = 0;
        sign[p] = 0.0;
        for (int j = 0; j < 4; j++)
            if (table[4 * p + j] != 0.0) {
                slot[p] = j;
                sign[p] = table[4 * p + j];
            }
    }
    for (i64 i = 0; i < n; i++) {
        double trig[2][3];
        for (int k = 0; k < 3; k++) {
            double t = tangents[3 * i + k], t2 = t * t, inv = 1.0 / (1.0 + t2);
            trig[0][k] = (1.0 - t2) * inv;
            trig[1][k] = inv * 2.0 * t;
        }
        double o[4] = {0.0, 0.0, 0.0, 0.0};
        for (int p = 0; p < 8; p++) o[slot[p]] += sign[p] * (trig[p >> 2][0] * trig[(p >> 1) & 1][1] * trig[p & 1][2]);
        double *out = q + 4 * i;
        for (int j = 0; j < 4; j++) out[j] = o[j];
    }
}

/* Unit rows of width 2 to 4, each divided by its norm, and their defects | |v| - 1 |, in one pass; column k of
 * the output is input column columns[k] (NULL: the same order). Returns 1 when some defect passes tolerance
 * (or is NaN): the outputs are void, and the caller takes the careful path (refuse, project or rescale). */
int rs_unit_rows(const double *restrict in, double *restrict out, double *restrict defect, i64 n, int width,
                 const int64_t *restrict columns, double tolerance) {
    int beyond = 0;
    for (i64 i = 0; i < n; i++) {
        const double *v = in + (i64)width * i;
        double squares = 0.0;
        for (int k = 0; k < width; k++) squares += v[k] * v[k];
        double norm = sqrt(squares), off = fabs(norm - 1.0);
        defect[i] = off;
        beyond |= !(off <= tolerance);
        double inverse = 1.0 / norm;
        double *o = out + (i64)width * i;
        for (int k = 0; k < width; k++) o[k] = v[columns ? columns[k] : k] * inverse;
    }
    return beyond;
}

/* Canonical modified Rodrigues parameters v sign / (1 + |w|) of unit quaternions (core._axis_angle.mrp_from_quaternion):
 * sign makes w > 0, or at w = 0 the first non-zero of x, y, z positive; within half_w of a half turn, w is 0 and
 * the axis's first component beyond tolerance is made positive (+ 0.0: a flipped zero reads as +0.0). */
void rs_mrp_from_quaternion(const double *restrict q, double *restrict out, i64 n, double half_w, double tolerance) {
    for (i64 i = 0; i < n; i++) {
        const double *a = q + 4 * i;
        double w = a[0], x = a[1], y = a[2], z = a[3], sign;
        if (w == 0.0) {
            double lead = x != 0.0 ? x : (y != 0.0 ? y : z);
            sign = lead < 0.0 ? -1.0 : 1.0;
        } else {
            sign = copysign(1.0, w);
        }
        w = fabs(w);
        if (w <= half_w) {
            double lead = x;
            if (fabs(lead) <= tolerance) lead = y;
            if (fabs(lead) <= tolerance) lead = z;
            double flip = lead < 0.0 ? -1.0 : 1.0;
            x = x * flip + 0.0;
            y = y * flip + 0.0;
            z = z * flip + 0.0;
            w = 0.0;
            sign = 1.0;
        }
        double scale = sign / (w + 1.0);
        double *o = out + 3 * i;
        o[0] = x * scale + 0.0; /* + 0.0: the identity of w = -1 has no negative zeros */
        o[1] = y * scale + 0.0;
        o[2] = z * scale + 0.0;
    }
}

/* 2D, inverse and nlerp */

/* Products a b of complex rows (re, im): rotation by both angles (core._planar.complex_multiply), and of points.
 * Returns 1 when an output component is not finite (a non-finite input, or a sum that overflowed), else 0. */
int rs_complex_multiply(const double *restrict a, i64 a_stride, const double *restrict b, i64 b_stride,
                        double *restrict out, i64 n) {
    int not_finite = 0;
    for (i64 i = 0; i < n; i++) {
        const double *u = a + i * a_stride, *v = b + i * b_stride;
        double *o = out + 2 * i;
        o[0] = u[0] * v[0] - u[1] * v[1];
        o[1] = u[0] * v[1] + u[1] * v[0];
        not_finite |= !(fabs(o[0]) <= 1.7976931348623157e308) | !(fabs(o[1]) <= 1.7976931348623157e308);
    }
    return not_finite;
}

/* Conjugates, the inverse rotations: the first component kept, the others negated; rows of width 4
 * (quaternions) or 2 (complex numbers). */
void rs_conjugate(const double *restrict in, double *restrict out, i64 n, int width) {
    if (width == 4) {
        for (i64 i = 0; i < n; i++) {
            const double *a = in + 4 * i;
            double *o = out + 4 * i;
            o[0] = a[0];
            o[1] = -a[1];
            o[2] = -a[2];
            o[3] = -a[3];
        }
    } else {
        for (i64 i = 0; i < n; i++) {
            out[2 * i] = in[2 * i];
            out[2 * i + 1] = -in[2 * i + 1];
        }
    }
}

/* 2x2 matrices [[c, -s], [s, c]] (row-major, column-vector convention) of complex rows (c, s); rows != 0
 * gives the transpose, for row vectors. */
void rs_matrix_2d_from_complex(const double *restrict z, double *restrict out, i64 n, int rows) {
    for (i64 i = 0; i < n; i++) {
        double c = z[2 * i], s = z[2 * i + 1];
        double *o = out + 4 * i;
        o[0] = c;
        o[1] = rows ? s : -s;
        o[2] = rows ? -s : s;
        o[3] = c;
    }
}

/* Full-angle complex numbers s^2 = (a^2 - b^2, 2 a b) of spinors (a, b). */
void rs_complex_from_spinor(const double *restrict s, double *restrict out, i64 n) {
    for (i64 i = 0; i < n; i++) {
        double a = s[2 * i], b = s[2 * i + 1];
        out[2 * i] = a * a - b * b;
        out[2 * i + 1] = 2.0 * a * b;
    }
}

/* Canonical half-angle spinors of unit complex numbers (c, s), by the half-angle identity on whichever of 1 + c
 * and 1 - c is not small (core._planar.spinor_from_complex_reference): a half turn gives exactly (0, 1). */
void rs_spinor_from_complex(const double *restrict z, double *restrict out, i64 n) {
    for (i64 i = 0; i < n; i++) {
        double c = z[2 * i], s = z[2 * i + 1], re, im;
        if (c >= 0) {
            re = sqrt((1.0 + c) / 2.0);
            im = s / (2.0 * re);
        } else {
            double b = sqrt((1.0 - c) / 2.0);
            im = s < 0 ? -b : b;
            re = fabs(s) / (2.0 * b);
        }
        out[2 * i] = re;
        out[2 * i + 1] = im;
    }
}

/* Unit complex numbers (m00 + m11, m10 - m01) / |.| of checked 2x2 matrices (row-major; rows != 0 reads each as
 * its transpose): the polar projection onto the nearest rotation. */
void rs_complex_from_matrix_2d(const double *restrict m, double *restrict out, i64 n, int rows) {
    for (i64 i = 0; i < n; i++) {
        const double *a = m + 4 * i;
        double re = a[0] + a[3], im = rows ? a[1] - a[2] : a[2] - a[1];
        double norm = sqrt(re * re + im * im);
        out[2 * i] = re / norm;
        out[2 * i + 1] = im / norm;
    }
}

#ifdef __GLIBC__
void sincos(double, double *, double *); /* a GNU extension: one argument reduction for both */
#endif

/* Unit complex numbers (cos theta, sin theta) of angles in radians. */
void rs_complex_from_angle(const double *restrict theta, double *restrict out, i64 n) {
    for (i64 i = 0; i < n; i++) {
#ifdef __GLIBC__
        sincos(theta[i], &out[2 * i + 1], &out[2 * i]);
#else
        out[2 * i] = cos(theta[i]);
        out[2 * i + 1] = sin(theta[i]);
#endif
    }
}

/* Angles atan2(s, c) of complex rows (c, s), in (-pi, pi]: the -pi of a -0.0 imaginary part is pi. */
void rs_angle_from_complex(const double *restrict z, double *restrict out, i64 n) {
    for (i64 i = 0; i < n; i++) {
        double angle = atan2(z[2 * i + 1], z[2 * i]);
        out[i] = angle <= -3.141592653589793 ? 3.141592653589793 : angle;
    }
}

/* nlerp: ((1 - f) p + f q) / |(1 - f) p + f q| per sample i, between keys p = keys[k] and q = keys[k + 1] of
 * segment k = index[i] (k = 0 for all when index is NULL, one segment), at fraction f = fraction[i]; rows of
 * width 4 (3D) or 2. With blow != NULL (nlerp_blow), f is first corrected to f + blow[k] f (f - 1) (2 f - 1).
 * For unit keys |(1 - f) p + f q|^2 = (1 - 2 f)^2 + f (1 - f) chord[k], chord[k] = |p + q|^2, as the reference
 * (core.interpolate.nlerp) computes it. */
void rs_nlerp(const double *restrict keys, const double *restrict chord, const double *restrict blow,
              const int64_t *restrict index, const double *restrict fraction, double *restrict out, i64 n, int width) {
    for (i64 i = 0; i < n; i++) {
        i64 k = index ? index[i] : 0;
        double f = fraction[i];
        if (blow) f = f + blow[k] * f * (f - 1.0) * (2.0 * f - 1.0);
        double g = 1.0 - f, d = g - f;
        double inverse = 1.0 / sqrt(d * d + (f * g) * chord[k]);
        double a = g * inverse, b = f * inverse;
        const double *p = keys + (i64)width * k, *q = p + width;
        double *o = out + (i64)width * i;
        for (int j = 0; j < width; j++) o[j] = a * p[j] + b * q[j];
    }
}

/* Unit complex numbers of 2x2 matrices (row-major; rows != 0 reads each as its transpose) with each matrix's
 * determinant and orthogonality defect |M^T M - I|_F, in one pass: the checks of core._matrix
 * (check_rotation_matrices) and the projection of rs_complex_from_matrix_2d, term for term. Returns 0, or as
 * rs_shepperd bit 1 when a number is not finite and bit 2 when a matrix needs rescaling (an entry beyond 1e100,
 * or every entry below 1e-100 in size and one not zero, as _rescale_extreme decides): then the outputs are void,
 * and the caller takes the careful path. */
int rs_complex_from_matrix_2d_checked(const double *restrict in, double *restrict z, double *restrict det,
                                      double *restrict defect, i64 n, int rows) {
    int not_finite = 0, out_of_range = 0;
    for (i64 i = 0; i < n; i++) {
        const double *a = in + 4 * i;
        double m00 = a[0], m01 = rows ? a[2] : a[1], m10 = rows ? a[1] : a[2], m11 = a[3];
        double largest = 0.0;
        for (int k = 0; k < 4; k++) {
            not_finite |= !(fabs(a[k]) <= 1.7976931348623157e308);
            largest = fabs(a[k]) > largest ? fabs(a[k]) : largest;
        }
        out_of_range |= (!(largest <= 1e100)) | ((largest < 1e-100) & (largest > 0.0));
        det[i] = m00 * m11 - m01 * m10;
        /* columns (m00, m10) and (m01, m11) */
        double e = m00 * m00 + m10 * m10 - 1.0, diagonal = e * e;
        e = m01 * m01 + m11 * m11 - 1.0;
        diagonal += e * e;
        e = m00 * m01 + m10 * m11;
        e *= e;
        double total = diagonal + (e + e);
        defect[i] = sqrt(fmax(total, diagonal));
        double re = m00 + m11, im = m10 - m01;
        double norm = sqrt(re * re + im * im);
        z[2 * i] = re / norm;
        z[2 * i + 1] = im / norm;
    }
    return not_finite | (out_of_range << 1);
}
