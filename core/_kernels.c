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
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef int64_t i64;

/* A kernel whose loop the compiler vectorises, built twice on x86-64 with glibc: for the baseline's 2 lanes and
 * for AVX2's 4, the loader choosing by the CPU (an ifunc). The same operations, so the same bits; measured at
 * N = 1,000,000 on one thread, AVX2 took the 2D matrix decoder from 7.7 to 4.8 ms, the spinor encoder from 4.4 to
 * 2.7, 2D products from 2.5 to 2.0, quaternion -> matrix from 7.1 to 6.3, the rotation of vectors from 8.1 to
 * 7.2, nlerp from 7.0 to 5.5 (8.8 to 7.0 among 50 keyframes) and Euler angles -> quaternion from 25.8 to 18.6
 * with its table's products summed as a vectorisable loop (others gained nothing, or lost, and are built once:
 * slerp's arc lost 10% among 50 keyframes). */
#if defined(__x86_64__) && defined(__GLIBC__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define RS_WIDE __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef RS_WIDE
#define RS_WIDE
#endif

/* Rows per block of the kernels that work a block at a time: their scratch stays in the L1 cache. */
#define RS_BLOCK 256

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
RS_WIDE void rs_matrix_from_quaternion(const double *restrict q, double *restrict out, i64 n, int rows) {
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
RS_WIDE int rs_rotate(const double *restrict q, i64 q_stride, const double *restrict v, i64 v_stride,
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
 * or a first entry below 1e-100 in size): then the outputs are void, and the caller takes the careful path. The
 * body is inlined twice, with rows a constant, and picks its pivot's row by selections, not a branch: 11% less time
 * than a switch on random rotations (17.1 against 19.2 ms for 1M). rs_shepperd (below) takes it for the last
 * rows, after the same steps on several matrices at once (RS_SHEPPERD_LANES). */
static inline __attribute__((always_inline)) int shepperd(const double *restrict in, double *restrict q,
                                                          double *restrict det, double *restrict defect, i64 n,
                                                          const int rows) {
    double not_finite = 0.0, out_of_range = 0.0;
    for (i64 i = 0; i < n; i++) {
        const double *a = in + 9 * i;
        double m[9];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) m[3 * r + c] = rows ? a[3 * c + r] : a[3 * r + c];
        /* x * 0 is 0 for a finite x and NaN for an inf or a NaN (a NaN entry also fails the size test): a sum and a
         * maximum the compiler vectorizes, rather than two tests an entry */
        double zero = 0.0, largest = 0.0;
        for (int k = 0; k < 9; k++) {
            zero += a[k] * 0.0;
            double size = fabs(a[k]);
            largest = size > largest ? size : largest;
        }
        not_finite = !(zero == 0.0) ? 1.0 : not_finite;
        out_of_range = !(fabs(a[0]) >= 1e-100) | !(largest <= 1e100) ? 1.0 : out_of_range;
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
        defect[i] = sqrt(total > diagonal ? total : diagonal); /* fmax: total is NaN when diagonal is */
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
        int top = high > low, pick = top ? s[3] > s[2] : s[1] > s[0]; /* pivot 2 top + pick */
        /* the rows of Shepperd's table, by pivot, as selections (the loop vectorises) */
        double o[4];
        o[0] = top ? (pick ? s[6] : s[5]) : (pick ? s[4] : s[0]);
        o[1] = top ? (pick ? s[8] : s[7]) : (pick ? s[1] : s[4]);
        o[2] = top ? (pick ? s[9] : s[2]) : (pick ? s[7] : s[5]);
        o[3] = top ? (pick ? s[3] : s[9]) : (pick ? s[8] : s[6]);
        double scale = 1.0 / sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3]);
        double *out = q + 4 * i;
        for (int j = 0; j < 4; j++) out[j] = o[j] * scale;
    }
    return (not_finite != 0.0) | ((out_of_range != 0.0) << 1);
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

static void sincos_block(const double *restrict x, double *restrict sine, double *restrict cosine, i64 n);

/* Segments and fractions of n sample times t among k >= 2 increasing keyframe times: index[i] is the last j in
 * [0, k - 2] with times[j] <= t[i] (numpy's searchsorted(times, t, "right") - 1, clipped) and fraction[i] is
 * (t - times[j]) / (times[j + 1] - times[j]), as core.interpolate._base._locate_reference computes them; with
 * k == 2 (one segment) index is not written. Samples are finite and within [times[0], times[k - 1]] (checked
 * before). */
static inline __attribute__((always_inline)) void locate_rows(const double *restrict times, i64 k,
                                                              const double *restrict t, int64_t *restrict index,
                                                              double *restrict fraction, i64 n) {
    if (k == 2) {
        double start = times[0], span = times[1] - times[0];
        for (i64 i = 0; i < n; i++) fraction[i] = (t[i] - start) / span;
        return;
    }
    /* 8 samples at a time. Where all 8 lie in the segment of the 8 before (times[j] <= t < times[j + 1], so j is
     * their index), as ordered samples nearly always do, that is their segment; else a branch-free binary search
     * (the answer is in [low, low + size), and each step halves size) on the 8 in step: the searches' loads do not
     * wait on one another, and the steps depend on k alone. */
    enum { lanes = 8 };
    i64 last = 0;
    for (i64 i = 0; i < n; i += lanes) {
        i64 m = n - i < lanes ? n - i : lanes, low[lanes];
        double x[lanes];
        for (int j = 0; j < lanes; j++) x[j] = t[i + (j < m ? j : 0)];
        double begin = times[last], end = times[last + 1];
        int inside = 1;
        for (int j = 0; j < lanes; j++) inside &= (begin <= x[j]) & (x[j] < end);
        if (inside) {
            if (m == lanes)
                for (int j = 0; j < lanes; j++) {
                    index[i + j] = last;
                    fraction[i + j] = (x[j] - begin) / (end - begin);
                }
            else
                for (int j = 0; j < m; j++) {
                    index[i + j] = last;
                    fraction[i + j] = (x[j] - begin) / (end - begin);
                }
            continue;
        }
        for (int j = 0; j < lanes; j++) low[j] = 0;
        for (i64 size = k - 1; size > 1;) {
            i64 half = size / 2;
            for (int j = 0; j < lanes; j++) low[j] = times[low[j] + half] <= x[j] ? low[j] + half : low[j];
            size -= half;
        }
        /* a full group stored with a fixed count, here and above: a loop of m stores became the compiler's
         * memcpy, a rep movsq (a microcoded string move) per group. At 1M samples among 50 keyframes on one
         * thread, 2.7 -> 2.0 ms ordered and 7.4 -> 6.5 shuffled, the same bits */
        if (m == lanes)
            for (int j = 0; j < lanes; j++) index[i + j] = low[j];
        else
            for (int j = 0; j < m; j++) index[i + j] = low[j];
        for (int j = 0; j < m; j++) {
            i64 at = low[j];
            fraction[i + j] = (x[j] - times[at]) / (times[at + 1] - times[at]);
        }
        last = low[m - 1];
    }
}

void rs_locate(const double *restrict times, i64 k, const double *restrict t, int64_t *restrict index,
               double *restrict fraction, i64 n) {
    locate_rows(times, k, t, index, fraction, n);
}


/* The rows of one block of rs_arc, given their cosines and sines; inlined for each width, so that its loop over
 * the components unrolls. */
static inline __attribute__((always_inline)) void arc_rows(const double *restrict start,
                                                           const double *restrict direction,
                                                           const int64_t *restrict index, const double *restrict s,
                                                           const double *restrict c, double *restrict out, i64 m,
                                                           int width) {
    for (i64 i = 0; i < m; i++) {
        i64 k = index ? index[i] : 0;
        const double *p = start + width * k, *u = direction + width * k;
        double *o = out + width * i;
        for (int j = 0; j < width; j++) o[j] = c[i] * p[j] + s[i] * u[j];
    }
}

/* Slerp at n sample times t among k keyframe times: the points cos(f a) p + sin(f a) u of great circles, where
 * sample i falls in segment j at fraction f (locate_rows) and takes row j of start p, direction u and angle a.
 * Rows are width 4 (3D) or 2. Each block's segments, fractions and the cosines and sines (the vectorised sine and
 * cosine at the end of this file) stay in scratch: the kernel reads the times and writes the points. */
void rs_arc(const double *restrict start, const double *restrict direction, const double *restrict angle,
            const double *restrict times, i64 k, const double *restrict t, double *restrict out, i64 n, int width) {
    double theta[RS_BLOCK], s[RS_BLOCK], c[RS_BLOCK], fraction[RS_BLOCK];
    int64_t index[RS_BLOCK];
    int64_t *segment = k == 2 ? NULL : index;
    for (i64 first = 0; first < n; first += RS_BLOCK) {
        i64 m = n - first < RS_BLOCK ? n - first : RS_BLOCK;
        locate_rows(times, k, t + first, index, fraction, m);
        for (i64 i = 0; i < m; i++) theta[i] = fraction[i] * angle[segment ? segment[i] : 0];
        sincos_block(theta, s, c, m);
        if (width == 4)
            arc_rows(start, direction, segment, s, c, out + 4 * first, m, 4);
        else
            arc_rows(start, direction, segment, s, c, out + 2 * first, m, 2);
    }
}

/* Unit quaternions (cos(theta/2), sin(theta/2) r / theta) of rotation vectors r (radians), with their angles
 * theta = |r| = sqrt(x^2 + y^2 + z^2) (added as core._arrays.sum_squares adds them) written to angles, a block at a
 * time. The half angles' cosines and sines come from the vectorised sine and cosine, within an ulp of libm's (the
 * numpy reference takes them from one tangent, core._arrays.cos_sin, a few ulps from libm's). Returns 1, the
 * outputs void, when an angle reaches 1e150 (|r|^2 may have overflowed) or is NaN: the caller takes the careful
 * path. */
int rs_quaternion_from_rotation_vector(const double *restrict r, double *restrict q, double *restrict angles, i64 n) {
    double half[RS_BLOCK], s[RS_BLOCK], c[RS_BLOCK];
    for (i64 first = 0; first < n; first += RS_BLOCK) {
        i64 m = n - first < RS_BLOCK ? n - first : RS_BLOCK;
        double large = 0.0;
        for (i64 i = 0; i < m; i++) {
            const double *v = r + 3 * (first + i);
            double angle = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            angles[first + i] = angle;
            half[i] = angle * 0.5;
            large = !(angle < 1e150) ? 1.0 : large;
        }
        if (large != 0.0) return 1;
        sincos_block(half, s, c, m);
        for (i64 i = 0; i < m; i++) {
            const double *v = r + 3 * (first + i);
            double angle = angles[first + i];
            double scale = angle > 0.0 ? s[i] / angle : 0.5; /* sin(theta/2) / theta, 1/2 at the identity */
            double *o = q + 4 * (first + i);
            o[0] = c[i];
            o[1] = v[0] * scale;
            o[2] = v[1] * scale;
            o[3] = v[2] * scale;
        }
    }
    return 0;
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

/* Unit quaternions of Euler angles (n rows of 3, radians) through the (8, 4) table of their convention
 * (core._euler._product_table): q = t T with t the 8 products of the half angles' cosines and sines, index
 * 4 a + 2 b + c for (cos or sin) of angles 0, 1, 2; every table row holds one entry, +-1. The cosines and sines
 * come from the vectorised sine and cosine, a block of rows at a time, within an ulp of libm's (the numpy
 * reference takes them from one tangent, core._arrays.cos_sin, a few ulps from libm's). */
RS_WIDE void rs_quaternion_from_euler(const double *restrict angles, double *restrict q, i64 n,
                                      const double *restrict table) {
    /* Component j of a row is the sum over p, in index order from 0.0, of table[p][j] times product p: the
     * reference's matrix product. Each row of the table holds one entry, so the other seven terms add +-0,
     * which leaves every sum as it is (a sum from 0.0 is never -0.0), and the loop has no indexing that hangs on
     * the table: the compiler vectorises it across rows. Same bits as the loop that added each product into its
     * own component, and at N = 1,000,000 on one thread 18.6 ms against its 25.8 (3M sines and cosines alone take
     * 12). */
    double w[8][4];
    memcpy(w, table, sizeof w);
    /* the half angles, their cosines and sines by angle: angle k of row i at k * m + i */
    double half[3 * RS_BLOCK], s[3 * RS_BLOCK], c[3 * RS_BLOCK];
    for (i64 first = 0; first < n; first += RS_BLOCK) {
        i64 m = n - first < RS_BLOCK ? n - first : RS_BLOCK;
        for (int k = 0; k < 3; k++)
            for (i64 i = 0; i < m; i++) half[k * m + i] = angles[3 * (first + i) + k] * 0.5;
        sincos_block(half, s, c, 3 * m);
        const double *c0 = c, *c1 = c + m, *c2 = c + 2 * m, *s0 = s, *s1 = s + m, *s2 = s + 2 * m;
        double *restrict out = q + 4 * first;
        for (i64 i = 0; i < m; i++) {
            double cc = c0[i] * c1[i], cs = c0[i] * s1[i], sc = s0[i] * c1[i], ss = s0[i] * s1[i];
            double t[8] = {cc * c2[i], cc * s2[i], cs * c2[i], cs * s2[i],
                           sc * c2[i], sc * s2[i], ss * c2[i], ss * s2[i]};
            for (int j = 0; j < 4; j++) {
                double o = 0.0;
                for (int p = 0; p < 8; p++) o += w[p][j] * t[p];
                out[4 * i + j] = o;
            }
        }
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

/* The canonical sign of a unit quaternion (core._quaternion.canonical_sign) and its vector part and |w| with half
 * turns snapped (core._axis_angle._snap_half_turns) (sign makes w > 0, or at w = 0 the first non-zero
 * of x, y, z positive; within half_w of a half turn w is 0 and the axis's first component beyond tolerance is made
 * positive, + 0.0: a flipped zero reads as +0.0). */
static inline double canonical_snapped(const double *restrict a, double half_w, double tolerance, double v[3],
                                       double *w_out) {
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
    v[0] = x;
    v[1] = y;
    v[2] = z;
    *w_out = w;
    return sign;
}

/* 3D encoders */

/* The encoders to Euler angles, rotation vectors and axis-angle need an arctangent per angle. libm's atan2 (numpy's
 * arctan2 calls it, one number at a time) costs 30 to 45 ns here, three times what the rest of a row costs, so
 * these kernels take theirs from a vectorised atan2 (below), several rows at once: a first pass over a block of
 * rows puts the arctangents' arguments into contiguous scratch, the atan2 runs over the scratch, and a last pass
 * finishes the rows. Measured at N = 1,000,000 (x86-64, 2 shared cores): numpy's arctan2 30 ms, libm's in a C loop
 * 27 to 47 ms, this one 21 ms with SSE2 (2 lanes, the x86-64 baseline) and 8.6 ms with AVX2 (4 lanes, chosen at
 * run time). The kernels at 1M (best of 5): Euler angles 41 to 48 ms for each of the 24 conventions against the
 * numpy reference's 116 to 180 and scipy's as_euler 156 to 169; rotation vectors 17 ms (reference 72, scipy 574);
 * axis-angle 15 ms (reference 98); libm's atan2, three to a row, would alone cost 80 to 140 ms for Euler angles.
 * The vectorised atan2 is within 1 ulp of glibc's and equal to it for 99.5% of 20 million random arguments; the
 * kernels' results are within 1e-15 of the numpy reference's. Where a result sits within a few ulps of
 * a decision (a gimbal-lock bound, or +-pi, where an angle wraps), the row is finished again with libm's atan2, so
 * those decisions are the reference's exactly. */

/* atan2 over LANES numbers at once, in the compiler's vector extensions (SSE2 or AVX2 on x86-64, NEON on arm64): no
 * branch, and every step an IEEE operation, so each width gives the same bits. With u = min(|x|, |y|) and
 * v = max(|x|, |y|), atan(u / v) in [0, pi/4] is k + atan(s) for k = 0, atan(1/2) or pi/4 (fdlibm's reduction,
 * s = u / v, (2u - v) / (2v + u) or (u - v) / (u + v), each numerator exact by Sterbenz's lemma), atan(s) is
 * fdlibm's polynomial (|s| <= 7/16), and the octant adds 0, pi/2 or pi. The quotient's rounding error is carried
 * (Dekker's exact product, with a v below 1 first scaled by a power of two into [1, 2)), and the final sums are
 * two-sums, so the result is rounded once, nearly as a correctly rounded atan2 would be. */
#define RS_ATAN2_LANES(NAME, VD, VI, ATTRIBUTES)                                                                     \
    static inline ATTRIBUTES VD NAME(VD y, VD x) {                                                                   \
        const VD zero = {0}, one = zero + 1.0;                                                                       \
        const VI sign_bit = (VI){0} + INT64_MIN;                                                                     \
        VD ax = (VD)((VI)x & ~sign_bit), ay = (VD)((VI)y & ~sign_bit);                                               \
        VI swap = ay > ax;                                                                                           \
        VD u = RS_SELECT(VI, swap, ax, ay), v = RS_SELECT(VI, swap, ay, ax);                                         \
        v = RS_SELECT(VI, v > 0.0, v, one); /* atan2(+-0, +-0): u = 0 */                                             \
        /* v below 1 (from 2^-1074) or beyond 2^900 scaled by 2^(1023 - e) into [1, 2), else by 1: scaling u down  \
         * would round it where it is subnormal */                                                                 \
        /* in the exponent's place, with no shift: AVX2 has no 64-bit arithmetic shift, and emulating one cost \
         * a fifth of this function */                                                                             \
        VI exponent = (VI)v & 0x7ff0000000000000, bits = 0x7fe0000000000000 - exponent; /* (2046 - e) << 52 */     \
        bits = RS_SELECT(VI, (exponent < 0x3ff0000000000000) | (exponent > 0x7830000000000000), bits,                \
                         (VI){0} + 0x3ff0000000000000);                                                             \
        VD scale = (VD)bits;                                                                                         \
        u *= scale;                                                                                                  \
        v *= scale;                                                                                                  \
        VI mid = u >= v * 0.4375, top = u >= v * 0.6875;                                                             \
        VD twice = RS_SELECT(VI, mid & ~top, one + one, one), minus = (VD)(mid & (VI)one);                           \
        VD k_hi = (VD)(mid & (VI)RS_SELECT(VI, top, zero + 7.85398163397448278999e-01, zero + 4.63647609000806093515e-01)); \
        VD k_lo = (VD)(mid & (VI)RS_SELECT(VI, top, zero + 3.06161699786838301793e-17, zero + 2.26987774529616870924e-17)); \
        VD numerator = twice * u - minus * v;                                                                        \
        VD da = twice * v, db = minus * u; /* the denominator v, 2v + u or v + u, as d + d_lo */                     \
        VD d = da + db, dz = d - da, d_lo = (da - (d - dz)) + (db - dz);                                             \
        VD s = numerator / d;                                                                                        \
        VD cs = s * 134217729.0, s_h = cs - (cs - s), s_l = s - s_h;                                                 \
        VD cd = d * 134217729.0, d_h = cd - (cd - d), d_l = d - d_h;                                                 \
        VD p = s * d, p_lo = ((s_h * d_h - p) + s_h * d_l + s_l * d_h) + s_l * d_l;                                  \
        VD s_lo = ((numerator - p) - p_lo - s * d_lo) / d;                                                           \
        VD z = s * s, w = z * z;                                                                                     \
        VD s1 = z * (3.33333333333329318027e-01 +                                                                    \
                     w * (1.42857142725034663711e-01 +                                                               \
                          w * (9.09088713343650656196e-02 +                                                          \
                               w * (6.66107313738753120669e-02 +                                                     \
                                    w * (4.97687799461593236017e-02 + w * 1.62858201153657823623e-02)))));           \
        VD s2 = w * (-1.99999999998764832476e-01 +                                                                   \
                     w * (-1.11111104054623557880e-01 +                                                              \
                          w * (-7.69187620504482999495e-02 +                                                         \
                               w * (-5.83357013379057348645e-02 + w * -3.65315727442169155270e-02))));               \
        /* below 2^-511, atan(s) = s, and Dekker's products would underflow */                                      \
        VD tail = (VD)(((VI)(zero + 0x1p-511) < (VI)((VD)((VI)s & ~sign_bit))) & (VI)(s_lo - s * (s1 + s2)));       \
        VI negative = ((VI)x & sign_bit) != 0;                                                                       \
        VD sigma = RS_SELECT(VI, swap ^ negative, -one, one);                                                        \
        VD o_hi = RS_SELECT(VI, swap, zero + 1.5707963267948966, (VD)(negative & (VI)(zero + 3.141592653589793)));  \
        VD o_lo = RS_SELECT(VI, swap, zero + 6.123233995736766e-17, (VD)(negative & (VI)(zero + 1.2246467991473532e-16))); \
        VD sk = sigma * k_hi, a = o_hi + sk, az = a - o_hi, a_lo = ((o_hi - (a - az)) + (sk - az)) + (o_lo + sigma * k_lo); \
        VD ss = sigma * s, h = a + ss, hz = h - a, e = (a - (h - hz)) + (ss - hz);                                   \
        VD r = h + (e + (a_lo + sigma * tail));                                                                      \
        return (VD)(((VI)r & ~sign_bit) | ((VI)y & sign_bit));                                                       \
    }
#define RS_SELECT(VI, mask, a, b) ((__typeof__(a))(((mask) & (VI)(a)) | (~(mask) & (VI)(b))))
/* atan2 over n numbers, LANES at a time, the last few padded */
#define RS_ATAN2_BLOCK(NAME, LANES_FUNCTION, VD, ATTRIBUTES)                                                        \
    static ATTRIBUTES void NAME(const double *restrict y, const double *restrict x, double *restrict out, i64 n) {  \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        i64 i = 0;                                                                                                   \
        for (; i + lanes <= n; i += lanes) {                                                                         \
            VD a, b;                                                                                                 \
            memcpy(&a, y + i, sizeof a);                                                                             \
            memcpy(&b, x + i, sizeof b);                                                                             \
            VD r = LANES_FUNCTION(a, b);                                                                             \
            memcpy(out + i, &r, sizeof r);                                                                           \
        }                                                                                                            \
        if (i < n) {                                                                                                 \
            VD a = {0}, b = {0};                                                                                     \
            memcpy(&a, y + i, (size_t)(n - i) * sizeof(double));                                                     \
            memcpy(&b, x + i, (size_t)(n - i) * sizeof(double));                                                     \
            VD r = LANES_FUNCTION(a, b);                                                                             \
            memcpy(out + i, &r, (size_t)(n - i) * sizeof(double));                                                   \
        }                                                                                                            \
    }

typedef double rs_d2 __attribute__((vector_size(16)));
typedef int64_t rs_i2 __attribute__((vector_size(16)));
RS_ATAN2_LANES(atan2_lanes2, rs_d2, rs_i2, )
RS_ATAN2_BLOCK(atan2_block2, atan2_lanes2, rs_d2, )

#if defined(__x86_64__) && defined(__GNUC__)
typedef double rs_d4 __attribute__((vector_size(32)));
typedef int64_t rs_i4 __attribute__((vector_size(32)));
RS_ATAN2_LANES(atan2_lanes4, rs_d4, rs_i4, __attribute__((target("avx2"))))
RS_ATAN2_BLOCK(atan2_block4, atan2_lanes4, rs_d4, __attribute__((target("avx2"))))

/* Whether the CPU has AVX2, asked once: a benign race, every thread stores the same answer. */
static int has_avx2(void) {
    static int avx2 = -1;
    if (avx2 < 0) {
        __builtin_cpu_init();
        avx2 = __builtin_cpu_supports("avx2") ? 1 : 0;
    }
    return avx2;
}

static void atan2_block(const double *restrict y, const double *restrict x, double *restrict out, i64 n) {
    if (has_avx2())
        atan2_block4(y, x, out, n);
    else
        atan2_block2(y, x, out, n);
}
#else
#define atan2_block atan2_block2
#endif

/* columns[k], k < width: component k of the LANES rows of width numbers from rows, the rows as vector lanes */
#define RS_COLUMNS(VD, columns, rows, width)                                                                        \
    for (int k_ = 0; k_ < (width); k_++) {                                                                           \
        double part_[sizeof(VD) / sizeof(double)];                                                                   \
        for (size_t l_ = 0; l_ < sizeof(VD) / sizeof(double); l_++) part_[l_] = (rows)[(width) * l_ + k_];          \
        memcpy(&(columns)[k_], part_, sizeof part_);                                                                 \
    }

/* shepperd() over LANES matrices at once, in the compiler's vector types: the compiler does not vectorise the
 * scalar loop (rows of nine numbers), so each step is written once for all lanes, the same IEEE operations in the
 * same order, and gives the same bits. Takes the first n - n % LANES rows; returns their status. */
#define RS_SHEPPERD_LANES(NAME, VD, VI, ATTRIBUTES)                                                                 \
    static ATTRIBUTES int NAME(const double *restrict in, double *restrict q, double *restrict det,                  \
                               double *restrict defect, i64 n, const int rows) {                                     \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        const VD zero = {0};                                                                                         \
        const VI sign_bit = (VI){0} + INT64_MIN;                                                                     \
        VI not_finite = {0}, out_of_range = {0};                                                                     \
        for (i64 i = 0; i + lanes <= n; i += lanes) {                                                                \
            VD a[9], m[9];                                                                                           \
            RS_COLUMNS(VD, a, in + 9 * i, 9);                                                                        \
            for (int r = 0; r < 3; r++)                                                                              \
                for (int c = 0; c < 3; c++) m[3 * r + c] = rows ? a[3 * c + r] : a[3 * r + c];                       \
            VD z = zero, largest = zero;                                                                             \
            for (int k = 0; k < 9; k++) {                                                                            \
                z += a[k] * 0.0;                                                                                     \
                VD size = (VD)((VI)a[k] & ~sign_bit);                                                                \
                largest = RS_SELECT(VI, size > largest, size, largest);                                              \
            }                                                                                                        \
            not_finite |= ~(z == 0.0);                                                                               \
            out_of_range |= ~((VD)((VI)a[0] & ~sign_bit) >= 1e-100) | ~(largest <= 1e100);                            \
            VD d = m[4] * m[8];                                                                                      \
            d -= m[7] * m[5];                                                                                        \
            d *= m[0];                                                                                               \
            VD t = m[7] * m[2];                                                                                      \
            t -= m[1] * m[8];                                                                                        \
            t *= m[3];                                                                                               \
            d += t;                                                                                                  \
            t = m[1] * m[5];                                                                                         \
            t -= m[4] * m[2];                                                                                        \
            t *= m[6];                                                                                               \
            d += t;                                                                                                  \
            memcpy(det + i, &d, sizeof d);                                                                           \
            VD diagonal = zero, total;                                                                               \
            for (int k = 0; k < 3; k++) {                                                                            \
                VD e = m[k] * m[k] + m[3 + k] * m[3 + k] + m[6 + k] * m[6 + k] - 1.0;                                \
                diagonal = k ? diagonal + e * e : e * e;                                                             \
            }                                                                                                        \
            total = diagonal;                                                                                        \
            static const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};                                                 \
            for (int k = 0; k < 3; k++) {                                                                            \
                int u = pairs[k][0], v = pairs[k][1];                                                                \
                VD e = m[u] * m[v] + m[3 + u] * m[3 + v] + m[6 + u] * m[6 + v];                                      \
                e *= e;                                                                                              \
                total += e + e;                                                                                      \
            }                                                                                                        \
            VD w = RS_SELECT(VI, total > diagonal, total, diagonal), root = zero;                                    \
            for (int l = 0; l < lanes; l++) root[l] = sqrt(w[l]);                                                    \
            memcpy(defect + i, &root, sizeof root);                                                                  \
            VD s0 = m[0] + m[4] + m[8] + 1.0, s1 = m[0] - m[4] - m[8] + 1.0;                                         \
            VD s2 = -m[0] + m[4] - m[8] + 1.0, s3 = -m[0] - m[4] + m[8] + 1.0;                                       \
            VD s4 = -m[5] + m[7], s5 = m[2] - m[6], s6 = -m[1] + m[3];                                               \
            VD s7 = m[1] + m[3], s8 = m[2] + m[6], s9 = m[5] + m[7];                                                 \
            VD low = RS_SELECT(VI, s0 > s1, s0, s1), high = RS_SELECT(VI, s2 > s3, s2, s3);                          \
            VI top = high > low, pick = RS_SELECT(VI, top, s3 > s2, s1 > s0);                                        \
            VD o[4];                                                                                                 \
            o[0] = RS_SELECT(VI, top, RS_SELECT(VI, pick, s6, s5), RS_SELECT(VI, pick, s4, s0));                     \
            o[1] = RS_SELECT(VI, top, RS_SELECT(VI, pick, s8, s7), RS_SELECT(VI, pick, s1, s4));                     \
            o[2] = RS_SELECT(VI, top, RS_SELECT(VI, pick, s9, s2), RS_SELECT(VI, pick, s7, s5));                     \
            o[3] = RS_SELECT(VI, top, RS_SELECT(VI, pick, s3, s9), RS_SELECT(VI, pick, s8, s6));                     \
            VD norm = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3], scale = zero;                           \
            for (int l = 0; l < lanes; l++) scale[l] = sqrt(norm[l]);                                                \
            scale = 1.0 / scale;                                                                                     \
            for (int j = 0; j < 4; j++) o[j] *= scale;                                                               \
            for (int l = 0; l < lanes; l++)                                                                          \
                for (int j = 0; j < 4; j++) q[4 * (i + l) + j] = o[j][l];                                            \
        }                                                                                                            \
        int bad = 0, range = 0;                                                                                      \
        for (int l = 0; l < lanes; l++) {                                                                            \
            bad |= not_finite[l] != 0;                                                                               \
            range |= out_of_range[l] != 0;                                                                           \
        }                                                                                                            \
        return bad | (range << 1);                                                                                   \
    }

RS_SHEPPERD_LANES(shepperd_lanes2, rs_d2, rs_i2, )
#if defined(__x86_64__) && defined(__GNUC__)
RS_SHEPPERD_LANES(shepperd_lanes4, rs_d4, rs_i4, __attribute__((target("avx2"))))
#endif

/* Shepperd's kernel with its checks (shepperd()), LANES matrices at a time: 4 with AVX2, else 2 (lanes = 2 asks
 * for 2, for the tests), the last few one at a time. At N = 1,000,000 on one thread (outputs touched before):
 * 30.3 ms one at a time, 23.6 on 2 lanes, 13.5 on 4, where a copy of 72 MB takes 8.0. */
int rs_shepperd(const double *restrict in, double *restrict q, double *restrict det, double *restrict defect,
                i64 n, int rows, int lanes) {
#if defined(__x86_64__) && defined(__GNUC__)
    lanes = lanes != 2 && has_avx2() ? 4 : 2;
    int status = lanes == 4 ? shepperd_lanes4(in, q, det, defect, n, rows)
                            : shepperd_lanes2(in, q, det, defect, n, rows);
#else
    lanes = 2;
    int status = shepperd_lanes2(in, q, det, defect, n, rows);
#endif
    i64 done = n - n % lanes; /* the last rows, fewer than the lanes, one at a time */
    in += 9 * done;
    q += 4 * done;
    det += done;
    defect += done;
    return status | (rows ? shepperd(in, q, det, defect, n - done, 1) : shepperd(in, q, det, defect, n - done, 0));
}

/* canonical_snapped() of LANES rows of q at once, in the compiler's vector types, as selections: the same
 * operations, so the same bits. Returns the signs; v, the vector parts, and w, the scalar parts. With it, at
 * N = 1,000,000 on one thread, the rotation-vector encoder took 16.6 ms against 20.0 one row at a time, the
 * axis-angle encoder 17.2 against 21.3, the MRP encoder 5.6 against 9.0. */
#define RS_SNAP_LANES(NAME, VD, VI, ATTRIBUTES)                                                                     \
    static inline __attribute__((always_inline)) ATTRIBUTES VD NAME(const double *restrict q, double half_w,       \
                                                                   double tolerance, VD v[3], VD *w_out) {          \
        const VD zero = {0}, one = zero + 1.0;                                                                       \
        const VI sign_bit = (VI){0} + INT64_MIN;                                                                     \
        VD c[4];                                                                                                     \
        RS_COLUMNS(VD, c, q, 4);                                                                                     \
        VD w = c[0], x = c[1], y = c[2], z = c[3];                                                                   \
        VD first = RS_SELECT(VI, x != 0.0, x, RS_SELECT(VI, y != 0.0, y, z));                                        \
        VD unit = (VD)(((VI)w & sign_bit) | (VI)one); /* copysign(1.0, w) */                                        \
        VD sign = RS_SELECT(VI, w == 0.0, RS_SELECT(VI, first < 0.0, -one, one), unit);                              \
        w = (VD)((VI)w & ~sign_bit);                                                                                 \
        VI snap = w <= half_w;                                                                                       \
        VD lead = x;                                                                                                 \
        lead = RS_SELECT(VI, (VD)((VI)lead & ~sign_bit) <= tolerance, y, lead);                                      \
        lead = RS_SELECT(VI, (VD)((VI)lead & ~sign_bit) <= tolerance, z, lead);                                      \
        VD flip = RS_SELECT(VI, lead < 0.0, -one, one);                                                              \
        v[0] = RS_SELECT(VI, snap, x * flip + 0.0, x);                                                               \
        v[1] = RS_SELECT(VI, snap, y * flip + 0.0, y);                                                               \
        v[2] = RS_SELECT(VI, snap, z * flip + 0.0, z);                                                               \
        *w_out = RS_SELECT(VI, snap, zero, w);                                                                       \
        return RS_SELECT(VI, snap, one, sign);                                                                       \
    }

/* The first n - n % LANES rows of the MRP encoder (rs_mrp_from_quaternion); returns how many it took. */
#define RS_MRP_LANES(NAME, SNAP, VD, ATTRIBUTES)                                                                    \
    static ATTRIBUTES i64 NAME(const double *restrict q, double *restrict out, i64 n, double half_w,                \
                               double tolerance) {                                                                   \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        i64 i = 0;                                                                                                   \
        for (; i + lanes <= n; i += lanes) {                                                                         \
            VD v[3], w, sign = SNAP(q + 4 * i, half_w, tolerance, v, &w);                                            \
            VD scale = sign / (w + 1.0);                                                                             \
            for (int k = 0; k < 3; k++) v[k] = v[k] * scale + 0.0;                                                   \
            for (int l = 0; l < lanes; l++)                                                                          \
                for (int k = 0; k < 3; k++) out[3 * (i + l) + k] = v[k][l];                                          \
        }                                                                                                            \
        return i;                                                                                                    \
    }

/* The first pass of the rotation-vector and axis-angle encoders over the first m - m % LANES rows of a block:
 * signs, vector parts v (3 a row), scalar parts x and norms |v| y, added as core._arrays.sum_squares adds them.
 * Returns how many rows it took. */
#define RS_SNAP_ROWS_LANES(NAME, SNAP, VD, ATTRIBUTES)                                                              \
    static ATTRIBUTES i64 NAME(const double *restrict q, i64 m, double half_w, double tolerance, double *restrict v, \
                               double *restrict x, double *restrict sign, double *restrict y) {                     \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        i64 i = 0;                                                                                                   \
        for (; i + lanes <= m; i += lanes) {                                                                         \
            VD u[3], w, s = SNAP(q + 4 * i, half_w, tolerance, u, &w);                                               \
            VD squares = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];                                                    \
            double root[lanes];                                                                                      \
            for (int l = 0; l < lanes; l++) root[l] = sqrt(squares[l]);                                              \
            memcpy(y + i, root, sizeof root);                                                                        \
            memcpy(x + i, &w, sizeof w);                                                                             \
            memcpy(sign + i, &s, sizeof s);                                                                          \
            for (int l = 0; l < lanes; l++)                                                                          \
                for (int k = 0; k < 3; k++) v[3 * (i + l) + k] = u[k][l];                                            \
        }                                                                                                            \
        return i;                                                                                                    \
    }

RS_SNAP_LANES(snap_lanes2, rs_d2, rs_i2, )
RS_MRP_LANES(mrp_rows2, snap_lanes2, rs_d2, )
RS_SNAP_ROWS_LANES(snap_rows2, snap_lanes2, rs_d2, )
#if defined(__x86_64__) && defined(__GNUC__)
RS_SNAP_LANES(snap_lanes4, rs_d4, rs_i4, __attribute__((target("avx2"))))
RS_MRP_LANES(mrp_rows4, snap_lanes4, rs_d4, __attribute__((target("avx2"))))
RS_SNAP_ROWS_LANES(snap_rows4, snap_lanes4, rs_d4, __attribute__((target("avx2"))))
static i64 mrp_rows(const double *restrict q, double *restrict out, i64 n, double half_w, double tolerance) {
    return has_avx2() ? mrp_rows4(q, out, n, half_w, tolerance) : mrp_rows2(q, out, n, half_w, tolerance);
}
static i64 snap_rows(const double *restrict q, i64 m, double half_w, double tolerance, double *restrict v,
                     double *restrict x, double *restrict sign, double *restrict y) {
    if (has_avx2()) return snap_rows4(q, m, half_w, tolerance, v, x, sign, y);
    return snap_rows2(q, m, half_w, tolerance, v, x, sign, y);
}
#else
#define mrp_rows mrp_rows2
#define snap_rows snap_rows2
#endif

/* Canonical modified Rodrigues parameters v sign / (1 + |w|) of unit quaternions (core._axis_angle.mrp_from_quaternion),
 * half turns snapped as canonical_snapped does. */
void rs_mrp_from_quaternion(const double *restrict q, double *restrict out, i64 n, double half_w, double tolerance) {
    for (i64 i = mrp_rows(q, out, n, half_w, tolerance); i < n; i++) {
        double v[3], w;
        double sign = canonical_snapped(q + 4 * i, half_w, tolerance, v, &w);
        double scale = sign / (w + 1.0);
        double *o = out + 3 * i;
        o[0] = v[0] * scale + 0.0; /* + 0.0: the identity of w = -1 has no negative zeros */
        o[1] = v[1] * scale + 0.0;
        o[2] = v[2] * scale + 0.0;
    }
}

/* atan2(y, x) of n pairs, as the encoders compute them (for the tests). */
void rs_atan2(const double *restrict y, const double *restrict x, double *restrict out, i64 n) {
    atan2_block(y, x, out, n);
}

/* The first pass of rs_euler_from_quaternion over LANES rows at once, in the compiler's vector types (the
 * compiler does not vectorise the scalar loop, whose components are picked by the tables): the same operations in
 * the same order, so the same bits. Takes the first m - m % LANES rows of the block and returns how many it took. */
#define RS_EULER_TERMS_LANES(NAME, VD, ATTRIBUTES)                                                                  \
    static ATTRIBUTES i64 NAME(const double *restrict q, i64 m, const int64_t *restrict index,                      \
                               const double *restrict coefficient, double *restrict y, double *restrict x) {        \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        i64 i = 0;                                                                                                   \
        for (; i + lanes <= m; i += lanes) {                                                                         \
            VD column[4], s[4];                                                                                      \
            RS_COLUMNS(VD, column, q + 4 * i, 4);                                                                    \
            for (int k = 0; k < 4; k++)                                                                              \
                s[k] = (0.0 + coefficient[2 * k] * column[index[2 * k]]) +                                          \
                       coefficient[2 * k + 1] * column[index[2 * k + 1]];                                           \
            VD b = s[0], d = s[1], aa = s[2], c = s[3], across = d * d + c * c, along = b * b + aa * aa;             \
            double root[2][lanes];                                                                                   \
            for (int l = 0; l < lanes; l++) {                                                                        \
                root[0][l] = sqrt(across[l]);                                                                        \
                root[1][l] = sqrt(along[l]);                                                                         \
            }                                                                                                        \
            memcpy(y + i, root[0], sizeof root[0]);                                                                  \
            memcpy(x + i, root[1], sizeof root[1]);                                                                  \
            memcpy(y + RS_BLOCK + i, &b, sizeof b);                                                                  \
            memcpy(x + RS_BLOCK + i, &aa, sizeof aa);                                                                \
            memcpy(y + 2 * RS_BLOCK + i, &d, sizeof d);                                                              \
            memcpy(x + 2 * RS_BLOCK + i, &c, sizeof c);                                                              \
        }                                                                                                            \
        return i;                                                                                                    \
    }

RS_EULER_TERMS_LANES(euler_terms2, rs_d2, )
#if defined(__x86_64__) && defined(__GNUC__)
RS_EULER_TERMS_LANES(euler_terms4, rs_d4, __attribute__((target("avx2"))))
static i64 euler_terms(const double *restrict q, i64 m, const int64_t *restrict index,
                       const double *restrict coefficient, double *restrict y, double *restrict x) {
    return has_avx2() ? euler_terms4(q, m, index, coefficient, y, x) : euler_terms2(q, m, index, coefficient, y, x);
}
#else
#define euler_terms euler_terms2
#endif

/* One row's Euler angles from its three arctangents (core._euler.euler_of_spec): middle = atan2(|(d, c)|, |(b, a)|),
 * half_sum = atan2(b, a) and half_diff = atan2(d, c). Returns 1, writing nothing, when the middle angle is within
 * a few ulps of a gimbal-lock bound or the first or third angle within a few ulps of +-pi: those decisions must
 * be the reference's, so the caller finishes the row again with libm's atan2. With exact != 0 it always writes. */
static inline int euler_finish(double middle, double half_sum, double half_diff, const double *restrict outer,
                               int proper, int extrinsic, double third_sign, double low, double high,
                               double *restrict angles, uint8_t *restrict locked, int exact) {
    middle *= 2.0;
    double first = outer[0] * half_sum + outer[2] * half_diff, third = outer[1] * half_sum + outer[3] * half_diff;
    int at_zero = middle <= low, at_pi = middle >= high, lock = at_zero | at_pi;
    if (lock) {
        double scale = extrinsic ? 2.0 : 2.0 * third_sign;
        first = at_zero ? scale * half_sum : (extrinsic ? -2.0 : 2.0 * third_sign) * half_diff;
        third = 0.0;
    }
    const double pi = 3.141592653589793;
    if (!exact && (fabs(middle - low) <= 1e-14 * low || fabs(middle - high) <= 1e-14 || fabs(fabs(first) - pi) <= 1e-14 ||
                   fabs(fabs(third) - pi) <= 1e-14))
        return 1;
    /* core._euler._wrap_once: into (-pi, pi], a -0.0 becoming +0.0 */
    first -= first > pi ? 2.0 * pi : 0.0;
    first += first <= -pi ? 2.0 * pi : 0.0;
    third -= third > pi ? 2.0 * pi : 0.0;
    third += third <= -pi ? 2.0 * pi : 0.0;
    angles[0] = first;
    angles[1] = proper ? middle : middle - pi / 2;
    angles[2] = third;
    *locked = (uint8_t)lock;
    return 0;
}

/* euler_finish over LANES rows at once, with exact = 0: the same operations in the same order, as selections.
 * Writes every row it takes (the first m - m % LANES of the block), and again[i] = 1 where euler_finish would
 * have returned 1: the caller finishes those rows again. Returns how many rows it took. With the first pass's
 * (RS_EULER_TERMS_LANES), 28.8 against 36.8 ms for 1M rows (ZYX) on one thread, of which the arctangents take 23. */
#define RS_EULER_FINISH_LANES(NAME, VD, VI, ATTRIBUTES)                                                             \
    static ATTRIBUTES i64 NAME(const double *restrict t, const double *restrict outer, int proper, int extrinsic,    \
                               double third_sign, double low, double high, double *restrict angles,                 \
                               uint8_t *restrict locked, uint8_t *restrict again, i64 m) {                          \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        const double pi = 3.141592653589793;                                                                         \
        const VD zero = {0};                                                                                         \
        const VI sign_bit = (VI){0} + INT64_MIN;                                                                     \
        const double scale = extrinsic ? 2.0 : 2.0 * third_sign, other = extrinsic ? -2.0 : 2.0 * third_sign;        \
        i64 i = 0;                                                                                                   \
        for (; i + lanes <= m; i += lanes) {                                                                         \
            VD middle, half_sum, half_diff;                                                                          \
            memcpy(&middle, t + i, sizeof middle);                                                                   \
            memcpy(&half_sum, t + RS_BLOCK + i, sizeof half_sum);                                                    \
            memcpy(&half_diff, t + 2 * RS_BLOCK + i, sizeof half_diff);                                              \
            middle *= 2.0;                                                                                           \
            VD first = outer[0] * half_sum + outer[2] * half_diff, third = outer[1] * half_sum + outer[3] * half_diff; \
            VI at_zero = middle <= low, at_pi = middle >= high, lock = at_zero | at_pi;                              \
            first = RS_SELECT(VI, lock, RS_SELECT(VI, at_zero, scale * half_sum, other * half_diff), first);         \
            third = RS_SELECT(VI, lock, zero, third);                                                                \
            VD size_first = (VD)((VI)first & ~sign_bit), size_third = (VD)((VI)third & ~sign_bit);                   \
            VD off_low = (VD)((VI)(middle - low) & ~sign_bit), off_high = (VD)((VI)(middle - high) & ~sign_bit);     \
            VD off_first = (VD)((VI)(size_first - pi) & ~sign_bit);                                                  \
            VD off_third = (VD)((VI)(size_third - pi) & ~sign_bit);                                                  \
            VI near = (off_low <= 1e-14 * low) | (off_high <= 1e-14) | (off_first <= 1e-14) | (off_third <= 1e-14);  \
            first -= RS_SELECT(VI, first > pi, zero + 2.0 * pi, zero);                                               \
            first += RS_SELECT(VI, first <= -pi, zero + 2.0 * pi, zero);                                             \
            third -= RS_SELECT(VI, third > pi, zero + 2.0 * pi, zero);                                               \
            third += RS_SELECT(VI, third <= -pi, zero + 2.0 * pi, zero);                                             \
            VD second = proper ? middle : middle - pi / 2;                                                           \
            for (int l = 0; l < lanes; l++) {                                                                        \
                double *o = angles + 3 * (i + l);                                                                    \
                o[0] = first[l];                                                                                     \
                o[1] = second[l];                                                                                    \
                o[2] = third[l];                                                                                     \
                locked[i + l] = (uint8_t)(lock[l] != 0);                                                             \
                again[i + l] = (uint8_t)(near[l] != 0);                                                              \
            }                                                                                                        \
        }                                                                                                            \
        return i;                                                                                                    \
    }

RS_EULER_FINISH_LANES(euler_finish_rows2, rs_d2, rs_i2, )
#if defined(__x86_64__) && defined(__GNUC__)
RS_EULER_FINISH_LANES(euler_finish_rows4, rs_d4, rs_i4, __attribute__((target("avx2"))))
static i64 euler_finish_rows(const double *restrict t, const double *restrict outer, int proper, int extrinsic,
                             double third_sign, double low, double high, double *restrict angles,
                             uint8_t *restrict locked, uint8_t *restrict again, i64 m) {
    if (has_avx2())
        return euler_finish_rows4(t, outer, proper, extrinsic, third_sign, low, high, angles, locked, again, m);
    return euler_finish_rows2(t, outer, proper, extrinsic, third_sign, low, high, angles, locked, again, m);
}
#else
#define euler_finish_rows euler_finish_rows2
#endif

/* Euler angles (n, 3) and gimbal-lock flags of unit quaternions (n, 4), as core._euler.euler_of_spec computes them,
 * for one convention's tables: (b, d, a, c) = q @ linear, each a sum of at most two terms, given as column k's
 * component indices index[2k], index[2k + 1] and coefficients coefficient[2k], coefficient[2k + 1] (0 for none);
 * outer (2, 2) row-major; low and high, the middle angle's lock bounds. */
void rs_euler_from_quaternion(const double *restrict q, double *restrict angles, uint8_t *restrict locked, i64 n,
                              const int64_t *restrict index, const double *restrict coefficient,
                              const double *restrict outer, int proper, int extrinsic, double third_sign, double low,
                              double high) {
    double y[3 * RS_BLOCK], x[3 * RS_BLOCK], t[3 * RS_BLOCK];
    uint8_t again[RS_BLOCK];
    for (i64 start = 0; start < n; start += RS_BLOCK) {
        i64 m = n - start < RS_BLOCK ? n - start : RS_BLOCK;
        for (i64 i = euler_terms(q + 4 * start, m, index, coefficient, y, x); i < m; i++) {
            const double *a = q + 4 * (start + i);
            double s[4];
            for (int k = 0; k < 4; k++) /* as a matrix product adds them: from +0.0 (no -0.0 sum) */
                s[k] = (0.0 + coefficient[2 * k] * a[index[2 * k]]) + coefficient[2 * k + 1] * a[index[2 * k + 1]];
            double b = s[0], d = s[1], aa = s[2], c = s[3];
            y[i] = sqrt(d * d + c * c);
            x[i] = sqrt(b * b + aa * aa);
            y[RS_BLOCK + i] = b;
            x[RS_BLOCK + i] = aa;
            y[2 * RS_BLOCK + i] = d;
            x[2 * RS_BLOCK + i] = c;
        }
        atan2_block(y, x, t, m);
        atan2_block(y + RS_BLOCK, x + RS_BLOCK, t + RS_BLOCK, m);
        atan2_block(y + 2 * RS_BLOCK, x + 2 * RS_BLOCK, t + 2 * RS_BLOCK, m);
        i64 done = euler_finish_rows(t, outer, proper, extrinsic, third_sign, low, high, angles + 3 * start,
                                     locked + start, again, m);
        for (i64 i = 0; i < m; i++) {
            double *o = angles + 3 * (start + i);
            uint8_t *l = locked + start + i;
            if (i < done ? again[i]
                         : euler_finish(t[i], t[RS_BLOCK + i], t[2 * RS_BLOCK + i], outer, proper, extrinsic,
                                        third_sign, low, high, o, l, 0))
                euler_finish(atan2(y[i], x[i]), atan2(y[RS_BLOCK + i], x[RS_BLOCK + i]),
                             atan2(y[2 * RS_BLOCK + i], x[2 * RS_BLOCK + i]), outer, proper, extrinsic, third_sign,
                             low, high, o, l, 1);
        }
    }
}

/* Canonical rotation vectors v sign 2 atan2(|v|, |w|) / |v| (n, 3) of unit quaternions
 * (core._axis_angle.rotation_vector_from_quaternion), half turns snapped, zeros +0.0. */
void rs_rotation_vector_from_quaternion(const double *restrict q, double *restrict out, i64 n, double half_w,
                                        double tolerance) {
    double y[RS_BLOCK], x[RS_BLOCK], t[RS_BLOCK], v[3 * RS_BLOCK], sign[RS_BLOCK];
    for (i64 start = 0; start < n; start += RS_BLOCK) {
        i64 m = n - start < RS_BLOCK ? n - start : RS_BLOCK;
        for (i64 i = snap_rows(q + 4 * start, m, half_w, tolerance, v, x, sign, y); i < m; i++) {
            double *u = v + 3 * i;
            sign[i] = canonical_snapped(q + 4 * (start + i), half_w, tolerance, u, x + i);
            y[i] = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]); /* as core._arrays.sum_squares adds them */
        }
        atan2_block(y, x, t, m);
        for (i64 i = 0; i < m; i++) {
            double angle = t[i] * 2.0, norm = y[i];
            double scale = norm > 0.0 ? angle / norm : 0.0;
            scale *= sign[i];
            const double *u = v + 3 * i;
            double *o = out + 3 * (start + i);
            o[0] = u[0] * scale + 0.0;
            o[1] = u[1] * scale + 0.0;
            o[2] = u[2] * scale + 0.0;
        }
    }
}

/* Canonical unit axes (n, 3) and angles 2 atan2(|v|, |w|) (n,) of unit quaternions
 * (core._axis_angle.axis_angle_from_quaternion), half turns snapped: axis = v sign / |v|, or where |v| < 1e-150, v
 * scaled by its largest component before it is divided by its norm, and +x for the identity. (The reference takes
 * the scaled form for the whole batch when one row needs it: then the other rows' axes differ by an ulp or so.) */
void rs_axis_angle_from_quaternion(const double *restrict q, double *restrict axis, double *restrict angle, i64 n,
                                   double half_w, double tolerance) {
    double y[RS_BLOCK], x[RS_BLOCK], v[3 * RS_BLOCK], sign[RS_BLOCK];
    for (i64 start = 0; start < n; start += RS_BLOCK) {
        i64 m = n - start < RS_BLOCK ? n - start : RS_BLOCK;
        for (i64 i = snap_rows(q + 4 * start, m, half_w, tolerance, v, x, sign, y); i < m; i++) {
            double *u = v + 3 * i;
            sign[i] = canonical_snapped(q + 4 * (start + i), half_w, tolerance, u, x + i);
            y[i] = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]); /* as core._arrays.sum_squares adds them */
        }
        atan2_block(y, x, angle + start, m);
        for (i64 i = 0; i < m; i++) {
            double norm = y[i], *o = axis + 3 * (start + i);
            const double *u = v + 3 * i;
            angle[start + i] *= 2.0;
            if (norm >= 1e-150) {
                double scale = sign[i] / norm;
                for (int k = 0; k < 3; k++) o[k] = u[k] * scale + 0.0; /* no negative zeros */
            } else {
                double largest = fmax(fabs(u[0]), fmax(fabs(u[1]), fabs(u[2])));
                if (largest == 0.0) {
                    o[0] = 1.0;
                    o[1] = 0.0;
                    o[2] = 0.0;
                } else {
                    double s[3], length;
                    for (int k = 0; k < 3; k++) s[k] = u[k] / largest;
                    length = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
                    for (int k = 0; k < 3; k++) o[k] = s[k] / length * sign[i] + 0.0;
                }
            }
        }
    }
}

/* 2D, inverse and nlerp */

/* Products a b of complex rows (re, im): rotation by both angles (core._planar.complex_multiply), and of points.
 * Returns 1 when an output component is not finite (a non-finite input, or a sum that overflowed), else 0. */
RS_WIDE int rs_complex_multiply(const double *restrict a, i64 a_stride, const double *restrict b, i64 b_stride,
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
#if defined(__x86_64__) && defined(__GNUC__)
#include <emmintrin.h>
/* Conjugates by streaming stores, which write around the cache: a plain store first reads its line in, so a
 * conjugate moved 1.5 times its bytes. Only for a call's output of 8 MiB or more (half the last-level cache here:
 * it would mostly leave the cache anyway), aligned to 16 bytes (numpy's buffers are). At N = 1,000,000 quaternions
 * on one thread: 4.35 -> 3.1 ms, against numpy-quaternion's 4.1. The same bits: the signs flipped by an exclusive
 * or, as negation flips them. Compose and quaternion -> matrix gained nothing from such stores, measured. */
#define RS_STREAM_BYTES (8 * 1024 * 1024)
static int conjugate_streamed(const double *restrict in, double *restrict out, i64 n, int width) {
    if ((i64)sizeof(double) * width * n < RS_STREAM_BYTES || ((uintptr_t)out & 15) != 0) return 0;
    const __m128d flip_second = _mm_set_pd(-0.0, 0.0), flip_both = _mm_set_pd(-0.0, -0.0);
    if (width == 4)
        for (i64 i = 0; i < n; i++) {
            _mm_stream_pd(out + 4 * i, _mm_xor_pd(_mm_loadu_pd(in + 4 * i), flip_second));
            _mm_stream_pd(out + 4 * i + 2, _mm_xor_pd(_mm_loadu_pd(in + 4 * i + 2), flip_both));
        }
    else
        for (i64 i = 0; i < n; i++) _mm_stream_pd(out + 2 * i, _mm_xor_pd(_mm_loadu_pd(in + 2 * i), flip_second));
    _mm_sfence(); /* streaming stores are weakly ordered: visible to every thread before the kernel returns */
    return 1;
}
#else
static int conjugate_streamed(const double *restrict in, double *restrict out, i64 n, int width) {
    (void)in, (void)out, (void)n, (void)width;
    return 0;
}
#endif

void rs_conjugate(const double *restrict in, double *restrict out, i64 n, int width) {
    if (conjugate_streamed(in, out, n, width)) return;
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
RS_WIDE void rs_spinor_from_complex(const double *restrict z, double *restrict out, i64 n) {
    /* both branches as selections, one square root and one quotient each, so that the loop vectorises */
    for (i64 i = 0; i < n; i++) {
        double c = z[2 * i], s = z[2 * i + 1];
        int right = c >= 0;
        double r = sqrt(right ? (1.0 + c) / 2.0 : (1.0 - c) / 2.0);
        double q = (right ? s : fabs(s)) / (2.0 * r);
        out[2 * i] = right ? r : q;
        out[2 * i + 1] = right ? q : (s < 0 && q > 0 ? -r : r); /* re = 0 (a subnormal s) takes im > 0 */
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

/* Unit complex numbers (cos theta, sin theta) of angles in radians, by the vectorised sine and cosine (at the end
 * of this file: within an ulp of libm's, numpy's), a block of angles at a time. */
void rs_complex_from_angle(const double *restrict theta, double *restrict out, i64 n) {
    double s[RS_BLOCK], c[RS_BLOCK];
    for (i64 start = 0; start < n; start += RS_BLOCK) {
        i64 m = n - start < RS_BLOCK ? n - start : RS_BLOCK;
        sincos_block(theta + start, s, c, m);
        double *o = out + 2 * start;
        for (i64 i = 0; i < m; i++) {
            o[2 * i] = c[i];
            o[2 * i + 1] = s[i];
        }
    }
}

/* Angles atan2(s, c) of complex rows (c, s), in (-pi, pi]: the -pi of a -0.0 imaginary part is pi. By the
 * encoders' vectorised atan2, a block of rows at a time; a row whose angle lies within 1e-14 of +-pi, or with a
 * number not finite, is done again with libm's atan2, so the wrap is decided as the reference decides it. */
void rs_angle_from_complex(const double *restrict z, double *restrict out, i64 n) {
    const double pi = 3.141592653589793;
    double y[RS_BLOCK], x[RS_BLOCK];
    for (i64 start = 0; start < n; start += RS_BLOCK) {
        i64 m = n - start < RS_BLOCK ? n - start : RS_BLOCK;
        const double *a = z + 2 * start;
        for (i64 i = 0; i < m; i++) {
            x[i] = a[2 * i];
            y[i] = a[2 * i + 1];
        }
        double *o = out + start;
        atan2_block(y, x, o, m);
        /* whether some row is to be done again, in a loop that vectorises; then those rows. Only they can wrap:
         * an angle at -pi is within 1e-14 of it. */
        double again = 0.0; /* a double, as the loop's other numbers are, so that it vectorises */
        for (i64 i = 0; i < m; i++)
            again = !(fabs(fabs(o[i]) - pi) > 1e-14) | !(fabs(x[i]) <= 1.7976931348623157e308) |
                            !(fabs(y[i]) <= 1.7976931348623157e308)
                        ? 1.0
                        : again;
        if (again != 0.0)
            for (i64 i = 0; i < m; i++)
                if (!(fabs(fabs(o[i]) - pi) > 1e-14) | !(fabs(x[i]) <= 1.7976931348623157e308) |
                    !(fabs(y[i]) <= 1.7976931348623157e308)) {
                    double angle = atan2(y[i], x[i]);
                    o[i] = angle <= -pi ? pi : angle;
                }
    }
}

/* nlerp at n sample times t among k keyframe times: ((1 - f) p + f q) / |(1 - f) p + f q| per sample, where it
 * falls in segment j at fraction f (locate_rows), between keys p = keys[j] and q = keys[j + 1]; rows of width 4
 * (3D) or 2. With blow != NULL (nlerp_blow), f is first corrected to f + blow[j] f (f - 1) (2 f - 1). For unit
 * keys |(1 - f) p + f q|^2 = (1 - 2 f)^2 + f (1 - f) chord[j], chord[j] = |p + q|^2, as the reference
 * (core.interpolate.nlerp) computes it. */
static inline __attribute__((always_inline)) void nlerp_body(const double *restrict keys, const double *restrict chord,
                                                             const double *restrict blow, const double *restrict times,
                                                             i64 k, const double *restrict t, double *restrict out,
                                                             i64 n, const int width, const int corrected) {
    /* per block: the segments and fractions, the segments' chords (and coefficients) gathered, then the weights
     * in a loop that vectorises (its square roots and quotients), then the sums; all in scratch */
    double c[RS_BLOCK], coefficient[RS_BLOCK], a[RS_BLOCK], b[RS_BLOCK], fraction[RS_BLOCK];
    int64_t index[RS_BLOCK];
    const int one_segment = k == 2;
    for (i64 start = 0; start < n; start += RS_BLOCK) {
        i64 m = n - start < RS_BLOCK ? n - start : RS_BLOCK;
        locate_rows(times, k, t + start, index, fraction, m);
        for (i64 i = 0; i < m; i++) {
            i64 j = one_segment ? 0 : index[i];
            c[i] = chord[j];
            if (corrected) coefficient[i] = blow[j];
        }
        for (i64 i = 0; i < m; i++) {
            double f = fraction[i];
            if (corrected) f = f + coefficient[i] * f * (f - 1.0) * (2.0 * f - 1.0);
            double g = 1.0 - f, d = g - f;
            double inverse = 1.0 / sqrt(d * d + (f * g) * c[i]);
            a[i] = g * inverse;
            b[i] = f * inverse;
        }
        for (i64 i = 0; i < m; i++) {
            i64 j = one_segment ? 0 : index[i];
            const double *p = keys + (i64)width * j, *q = p + width;
            double *o = out + (i64)width * (start + i);
            for (int l = 0; l < width; l++) o[l] = a[i] * p[l] + b[i] * q[l];
        }
    }
}

RS_WIDE void rs_nlerp(const double *restrict keys, const double *restrict chord, const double *restrict blow,
                      const double *restrict times, i64 k, const double *restrict t, double *restrict out, i64 n,
                      int width) {
    if (width == 4)
        blow ? nlerp_body(keys, chord, blow, times, k, t, out, n, 4, 1)
             : nlerp_body(keys, chord, blow, times, k, t, out, n, 4, 0);
    else
        blow ? nlerp_body(keys, chord, blow, times, k, t, out, n, 2, 1)
             : nlerp_body(keys, chord, blow, times, k, t, out, n, 2, 0);
}

/* Unit complex numbers of 2x2 matrices (row-major; rows != 0 reads each as its transpose) with each matrix's
 * determinant and orthogonality defect |M^T M - I|_F, in one pass: the checks of core._matrix
 * (check_rotation_matrices) and the projection of rs_complex_from_matrix_2d, term for term. Returns 0, or as
 * rs_shepperd bit 1 when a number is not finite and bit 2 when a matrix needs rescaling (an entry beyond 1e100,
 * or every entry below 1e-100 in size and one not zero, as _rescale_extreme decides): then the outputs are void,
 * and the caller takes the careful path. The body is inlined twice, with rows a constant, so that each copy
 * vectorises. */
static inline __attribute__((always_inline)) int complex_from_matrix_2d_checked(
    const double *restrict in, double *restrict z, double *restrict det, double *restrict defect, i64 n,
    const int rows) {
    /* the checks as conditional double reductions, so that the loop vectorises: zero is NaN when a number is not
     * finite (x * 0), and a NaN largest entry sets out_of_range too, which is void then */
    double not_finite = 0.0, out_of_range = 0.0;
    for (i64 i = 0; i < n; i++) {
        const double *a = in + 4 * i;
        double m00 = a[0], m01 = rows ? a[2] : a[1], m10 = rows ? a[1] : a[2], m11 = a[3];
        double zero = (m00 * 0.0 + m01 * 0.0) + (m10 * 0.0 + m11 * 0.0);
        double high = fabs(m00) > fabs(m01) ? fabs(m00) : fabs(m01);
        double low = fabs(m10) > fabs(m11) ? fabs(m10) : fabs(m11);
        double largest = high > low ? high : low;
        not_finite = !(zero == 0.0) ? 1.0 : not_finite;
        out_of_range = (!(largest <= 1e100)) | ((largest < 1e-100) & (largest > 0.0)) ? 1.0 : out_of_range;
        det[i] = m00 * m11 - m01 * m10;
        /* columns (m00, m10) and (m01, m11) */
        double e = m00 * m00 + m10 * m10 - 1.0, diagonal = e * e;
        e = m01 * m01 + m11 * m11 - 1.0;
        diagonal += e * e;
        e = m00 * m01 + m10 * m11;
        e *= e;
        double total = diagonal + (e + e);
        defect[i] = sqrt(total > diagonal ? total : diagonal); /* fmax: total is NaN when diagonal is */
        double re = m00 + m11, im = m10 - m01;
        double norm = sqrt(re * re + im * im);
        z[2 * i] = re / norm;
        z[2 * i + 1] = im / norm;
    }
    return (not_finite != 0.0) | ((out_of_range != 0.0) << 1);
}

RS_WIDE int rs_complex_from_matrix_2d_checked(const double *restrict in, double *restrict z, double *restrict det,
                                      double *restrict defect, i64 n, int rows) {
    return rows ? complex_from_matrix_2d_checked(in, z, det, defect, n, 1)
                : complex_from_matrix_2d_checked(in, z, det, defect, n, 0);
}

/* vectorised sine and cosine */

/* The 2D angle decoder and slerp need a cosine and a sine per angle. libm's (numpy's sin and cos call them, one
 * number at a time) cost 20 to 30 ns the pair here, where writing the pair costs 1 or 2, so those kernels
 * take theirs from a vectorised sine and cosine (below), a block of angles at a time, as the encoders take their
 * atan2. Measured at N = 1,000,000 on one thread (x86-64 with AVX2, 2 shared cores), the kernels with libm's
 * sincos and with these, in one run, best of 7: angle -> complex 22 and 5.2 ms, slerp's arc 23 and 6.9 (3D) and
 * 22 and 5.4 (2D); through the core (benchmarks/bench_core.py, best of 5), angle -> complex 5.0 ms against the
 * numpy reference's 33, slerp at 1M times 10.8 against 46. The sine and cosine are within 1 ulp of glibc's, and
 * its very bits for about 97% of random arguments.
 *
 * sin and cos over LANES numbers at once, in the compiler's vector extensions as atan2_lanes is (SSE2 or AVX2 on
 * x86-64, NEON on arm64): every step an IEEE operation, so each width gives the same bits. One argument reduction
 * serves both: x = n pi/2 + r, |r| <= pi/4 (a little more, by rounding), r carried as y0 + y1, by fdlibm's
 * __ieee754_rem_pio2 medium case: n = rint(x 2/pi), then pi/2 in three parts of 33 bits, each with its tail. Its
 * precision check is kept: the second part is taken where the first subtraction cancelled more than 16 bits, the
 * third where the second cancelled more than 49, so each lane's (y0, y1) is fdlibm's; one branch skips both for a
 * vector where no lane needs them (x within 2^-16 of a multiple of pi/2, relatively, is rare). The bound: below
 * 2^20 pi/2, |n| <= 2^20 has at most 21 bits, so n times each 33-bit part is exact, and the three parts carry pi/2
 * to 151 bits, where the doubles nearest a multiple of pi/2 cancel at most 73 (an exhaustive search over n; the
 * tests hold the closest). Beyond it, and for inf and NaN, the lane computes 0 and is flagged, and the block
 * redoes those numbers with libm's sin and cos: angles of slerp and of rotations lie far inside. sin(r) and cos(r)
 * are fdlibm's __kernel_sin and __kernel_cos (FreeBSD's, with y1), and n mod 4 picks and signs them. */
#define RS_SINCOS_BOUND 1647099.3291652855 /* 2^20 pi/2, rounded down */
#define RS_SINCOS_LANES(NAME, VD, VI, ATTRIBUTES)                                                                    \
    static inline ATTRIBUTES VI NAME(VD x, VD *restrict sine, VD *restrict cosine) {                                \
        const VD zero = {0}, one = zero + 1.0;                                                                       \
        const VI sign_bit = (VI){0} + INT64_MIN, exponent_mask = (VI){0} + 0x7ff0000000000000;                      \
        VI slow = ~((VD)((VI)x & ~sign_bit) < RS_SINCOS_BOUND); /* also inf and NaN */                              \
        x = RS_SELECT(VI, slow, zero, x);                                                                            \
        VD shifted = x * 6.36619772367581382433e-01 + 0x1.8p52; /* rint by the 1.5 2^52 shift: n in the low bits */ \
        VD fn = shifted - 0x1.8p52;                                                                                  \
        VI n = (VI)shifted;                                                                                          \
        VD r = x - fn * 1.57079632673412561417e+00, w = fn * 6.07710050650619224932e-11, y0 = r - w;                \
        /* exponents compared in their place, with no shift (AVX2 has no 64-bit arithmetic shift) */             \
        VI j = (VI)x & exponent_mask;                                                                                \
        VI second = (j - ((VI)y0 & exponent_mask)) > 0x0100000000000000; /* more than 16 */                          \
        int any = 0;                                                                                                 \
        for (int k = 0; k < (int)(sizeof(VD) / sizeof(double)); k++) any |= second[k] != 0;                          \
        if (any) { /* rare: x within 2^-16 of a multiple of pi/2, relatively */                                      \
            VD t = r, w2 = fn * 6.07710050630396597660e-11, r2 = t - w2;                                            \
            w2 = fn * 2.02226624879595063154e-21 - ((t - r2) - w2);                                                  \
            VD y2 = r2 - w2;                                                                                         \
            VI third = second & ((j - ((VI)y2 & exponent_mask)) > 0x0310000000000000); /* more than 49 */           \
            t = r2;                                                                                                  \
            VD w3 = fn * 2.02226624871116645580e-21, r3 = t - w3;                                                   \
            w3 = fn * 8.47842766036889956997e-32 - ((t - r3) - w3);                                                  \
            VD y3 = r3 - w3;                                                                                         \
            r = RS_SELECT(VI, third, r3, RS_SELECT(VI, second, r2, r));                                              \
            w = RS_SELECT(VI, third, w3, RS_SELECT(VI, second, w2, w));                                              \
            y0 = RS_SELECT(VI, third, y3, RS_SELECT(VI, second, y2, y0));                                            \
        }                                                                                                            \
        VD y1 = (r - y0) - w;                                                                                        \
        VD z = y0 * y0, zz = z * z, v = z * y0;                                                                      \
        VD rs = 8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06) +  \
                z * zz * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);                             \
        VD s = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * -1.66666666666666324348e-01);                             \
        VD rc = z * (4.16666666666666019037e-02 +                                                                    \
                     z * (-1.38888888888741095749e-03 + z * 2.48015872894767294178e-05)) +                           \
                zz * zz * (-2.75573143513906633035e-07 +                                                            \
                           z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11));                      \
        VD hz = 0.5 * z, ww = one - hz;                                                                              \
        VD c = ww + (((one - ww) - hz) + (z * rc - y0 * y1));                                                        \
        VI odd = (n & 1) != 0;                                                                                       \
        VD sin_r = RS_SELECT(VI, odd, c, s), cos_r = RS_SELECT(VI, odd, s, c);                                       \
        /* bit 1 of n as a mask by a comparison, with no shift (AVX2 has no 64-bit arithmetic shift) */          \
        *sine = (VD)((VI)sin_r ^ (((n & 2) != 0) & sign_bit));         /* negated for n = 2, 3 mod 4 */          \
        *cosine = (VD)((VI)cos_r ^ ((((n + 1) & 2) != 0) & sign_bit)); /* for n = 1, 2 mod 4 */                  \
        return slow;                                                                                                 \
    }
/* sin and cos of n numbers, LANES at a time, the last few padded; the flagged ones again with libm's */
#define RS_SINCOS_BLOCK(NAME, LANES_FUNCTION, VD, VI, ATTRIBUTES)                                                    \
    static ATTRIBUTES void NAME(const double *restrict x, double *restrict sine, double *restrict cosine, i64 n) {  \
        enum { lanes = sizeof(VD) / sizeof(double) };                                                                \
        VI slow = {0};                                                                                               \
        VD s, c;                                                                                                     \
        i64 i = 0;                                                                                                   \
        for (; i + lanes <= n; i += lanes) {                                                                         \
            VD a;                                                                                                    \
            memcpy(&a, x + i, sizeof a);                                                                             \
            slow |= LANES_FUNCTION(a, &s, &c);                                                                       \
            memcpy(sine + i, &s, sizeof s);                                                                          \
            memcpy(cosine + i, &c, sizeof c);                                                                        \
        }                                                                                                            \
        if (i < n) {                                                                                                 \
            VD a = {0};                                                                                              \
            memcpy(&a, x + i, (size_t)(n - i) * sizeof(double));                                                     \
            slow |= LANES_FUNCTION(a, &s, &c);                                                                       \
            memcpy(sine + i, &s, (size_t)(n - i) * sizeof(double));                                                  \
            memcpy(cosine + i, &c, (size_t)(n - i) * sizeof(double));                                                \
        }                                                                                                            \
        int any = 0;                                                                                                 \
        for (int k = 0; k < lanes; k++) any |= slow[k] != 0;                                                         \
        if (any)                                                                                                     \
            for (i = 0; i < n; i++)                                                                                  \
                if (!(fabs(x[i]) < RS_SINCOS_BOUND)) {                                                               \
                    sine[i] = sin(x[i]);                                                                             \
                    cosine[i] = cos(x[i]);                                                                           \
                }                                                                                                    \
    }

RS_SINCOS_LANES(sincos_lanes2, rs_d2, rs_i2, )
RS_SINCOS_BLOCK(sincos_block2, sincos_lanes2, rs_d2, rs_i2, )

#if defined(__x86_64__) && defined(__GNUC__)
RS_SINCOS_LANES(sincos_lanes4, rs_d4, rs_i4, __attribute__((target("avx2"))))
RS_SINCOS_BLOCK(sincos_block4, sincos_lanes4, rs_d4, rs_i4, __attribute__((target("avx2"))))

static void sincos_block(const double *restrict x, double *restrict sine, double *restrict cosine, i64 n) {
    if (has_avx2())
        sincos_block4(x, sine, cosine, n);
    else
        sincos_block2(x, sine, cosine, n);
}
#else
static void sincos_block(const double *restrict x, double *restrict sine, double *restrict cosine, i64 n) {
    sincos_block2(x, sine, cosine, n); /* declared before the kernels that use it, so a function, not a macro */
}
#endif

/* sin and cos of n numbers, as the kernels compute them (for the tests): lanes 2 forces the two-lane version,
 * 0 takes the widest this processor has. */
void rs_sincos(const double *restrict x, double *restrict sine, double *restrict cosine, i64 n, int lanes) {
    if (lanes == 2)
        sincos_block2(x, sine, cosine, n);
    else
        sincos_block(x, sine, cosine, n);
}
