/* Zeros of one channel of a state-space model (see zeros.h): the relative degree from the
 * Markov parameters, and the transmission zeros from the system pencil, of which exactly
 * n - (relative degree) are finite. */
#include "core/zeros.h"

#include <assert.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The 1-norm of a rows x cols row-major matrix: its largest column sum of |a_ij|. */
static double norm1(const double *a, int rows, int cols)
{
    double best = 0.0;
    for (int j = 0; j < cols; j++) {
        double s = 0.0;
        for (int i = 0; i < rows; i++)
            s += fabs(a[(size_t)i * cols + j]);
        if (s > best)
            best = s;
    }
    return best;
}

int core_zeros_reldeg(const core_ss *sys, int out_i, int in_j, int *reldeg, double *lead)
{
    assert(sys != NULL && out_i >= 0 && out_i < sys->p && in_j >= 0 && in_j < sys->m);
    int n = sys->n, m = sys->m;
    double d = sys->D[(size_t)out_i * m + in_j];
    *reldeg = -1;
    *lead = 0.0;
    if (d != 0.0) {
        *reldeg = 0;
        *lead = d;
        return CORE_OK;
    }
    if (n == 0)
        return CORE_OK;
    double *v = malloc(2 * (size_t)n * sizeof *v); /* A^(r-1) b, then room for the next */
    if (v == NULL)
        return CORE_ENOMEM;
    double *t = v + n;
    const double *c = sys->C + (size_t)out_i * n;
    double cn = 0.0, vn = 0.0;
    for (int k = 0; k < n; k++) {
        v[k] = sys->B[(size_t)k * m + in_j];
        cn += fabs(c[k]);
        vn += fabs(v[k]);
    }
    double an = norm1(sys->A, n, n);
    /* |h_r| is bounded by |c| |A|^(r-1) |b|; rounding leaves about n eps of that bound. */
    double bound = cn * vn;
    for (int r = 1; r <= n; r++) {
        double h = 0.0;
        for (int k = 0; k < n; k++)
            h += c[k] * v[k];
        if (fabs(h) > 1e3 * (n + 1) * DBL_EPSILON * bound && bound > 0.0) {
            *reldeg = r;
            *lead = h;
            break;
        }
        for (int i = 0; i < n; i++) {
            double s = 0.0;
            for (int k = 0; k < n; k++)
                s += sys->A[(size_t)i * n + k] * v[k];
            t[i] = s;
        }
        memcpy(v, t, (size_t)n * sizeof *v);
        bound *= an;
    }
    free(v);
    return CORE_OK;
}

/* Orders candidate zeros by modulus, infinite ones (beta == 0) last. */
typedef struct zero_candidate {
    double complex z;
    double modulus;
} zero_candidate;

static int compare_candidate(const void *pa, const void *pb)
{
    const zero_candidate *a = pa, *b = pb;
    if (a->modulus != b->modulus)
        return a->modulus < b->modulus ? -1 : 1;
    double ia = cimag(a->z), ib = cimag(b->z);
    return (ia > ib) - (ia < ib);
}

int core_zeros(const core_ss *sys, int out_i, int in_j, double complex *zeros, int *nz)
{
    if (sys == NULL || nz == NULL || out_i < 0 || out_i >= sys->p || in_j < 0
        || in_j >= sys->m)
        return CORE_EINVAL;
    *nz = 0;
    int n = sys->n, m = sys->m;
    if (n == 0)
        return CORE_OK;
    /* The numerator of the channel over det(sI - A) has degree n - r (r the relative degree):
     * exactly that many generalized eigenvalues of the pencil are finite. The others belong to
     * the infinite eigenvalue, which dggev resolves only to about eps^(1/r), so a threshold on
     * beta alone is unreliable: keep the n - r of smallest modulus instead. */
    int r = 0;
    double lead = 0.0;
    int err = core_zeros_reldeg(sys, out_i, in_j, &r, &lead);
    if (err != CORE_OK || r < 0)
        return err;
    int nf = n - r;
    if (nf <= 0)
        return CORE_OK;
    int N = n + 1;
    size_t NN = (size_t)N * (size_t)N;
    double *a = calloc(NN, sizeof *a);
    double *b = calloc(NN, sizeof *b);
    double *ar = malloc((size_t)N * sizeof *ar);
    double *ai = malloc((size_t)N * sizeof *ai);
    double *be = malloc((size_t)N * sizeof *be);
    zero_candidate *cand = malloc((size_t)N * sizeof *cand);
    err = CORE_ENOMEM;
    if (a == NULL || b == NULL || ar == NULL || ai == NULL || be == NULL || cand == NULL)
        goto free_work;
    /* Column-major pencil [[A, b], [c, d]] - s [[I, 0], [0, 0]]. */
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            a[(size_t)j * N + i] = sys->A[(size_t)i * n + j];
        a[(size_t)n * N + i] = sys->B[(size_t)i * m + in_j];
        a[(size_t)i * N + n] = sys->C[(size_t)out_i * n + i];
        b[(size_t)i * N + i] = 1.0;
    }
    a[(size_t)n * N + n] = sys->D[(size_t)out_i * m + in_j];
    err = CORE_ENUMERIC;
    if (LAPACKE_dggev(LAPACK_COL_MAJOR, 'N', 'N', N, a, N, b, N, ar, ai, be, NULL, 1, NULL, 1)
        != 0)
        goto free_work;
    for (int k = 0; k < N; k++) {
        if (be[k] != 0.0) {
            cand[k].z = CMPLX(ar[k] / be[k], ai[k] / be[k]);
            cand[k].modulus = cabs(cand[k].z);
        } else {
            cand[k].z = CMPLX(INFINITY, 0.0);
            cand[k].modulus = INFINITY;
        }
    }
    qsort(cand, (size_t)N, sizeof *cand, compare_candidate);
    int count = 0;
    for (int k = 0; k < nf; k++)
        if (isfinite(cand[k].modulus))
            zeros[count++] = cand[k].z;
    *nz = count;
    err = CORE_OK;
free_work:
    free(a);
    free(b);
    free(ar);
    free(ai);
    free(be);
    free(cand);
    return err;
}
