/* Scalar measures of models: damp, dcgain, bandwidth, margins, stability.
 * (core_stepinfo_compute lives in stepinfo.c, core_zeros in zeros.c.) */
#include "core/measures.h"

#include <assert.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/freqresp.h"
#include "core/lowfreq.h"

static int compare_damp(const void *pa, const void *pb)
{
    const core_damp_entry *a = pa, *b = pb;
    if (a->wn != b->wn)
        return a->wn < b->wn ? -1 : 1;
    double ia = cimag(a->pole), ib = cimag(b->pole);
    if (ia != ib)
        return ia < ib ? -1 : 1;
    return 0;
}

int core_damp(const core_ss *sys, core_damp_entry *out)
{
    if (sys == NULL || (sys->n > 0 && out == NULL))
        return CORE_EINVAL;
    int n = sys->n;
    if (n == 0)
        return CORE_OK;
    double complex *poles = malloc((size_t)n * sizeof *poles);
    if (poles == NULL)
        return CORE_ENOMEM;
    int err = core_ss_poles(sys, poles);
    if (err != CORE_OK)
        goto free_poles;
    for (int k = 0; k < n; k++) {
        double complex p = poles[k];
        double wn = cabs(p);
        out[k].pole = p;
        out[k].wn = wn;
        out[k].zeta = wn > 0.0 ? -creal(p) / wn : -1.0;
        out[k].wd = fabs(cimag(p));
        out[k].tau = creal(p) != 0.0 ? -1.0 / creal(p) : INFINITY;
    }
    qsort(out, (size_t)n, sizeof *out, compare_damp);
free_poles:
    free(poles);
    return err;
}

int core_dcgain(const core_ss *sys, double *G)
{
    if (sys == NULL || G == NULL)
        return CORE_EINVAL;
    int n = sys->n, m = sys->m, p = sys->p;
    memcpy(G, sys->D, (size_t)p * (size_t)m * sizeof *G);
    if (n == 0)
        return CORE_OK;
    size_t nn = (size_t)n * (size_t)n;
    double *lu = malloc(nn * sizeof *lu);
    double *x = malloc((size_t)n * (size_t)m * sizeof *x);
    lapack_int *piv = malloc((size_t)n * sizeof *piv);
    int err = CORE_ENOMEM;
    if (lu == NULL || x == NULL || piv == NULL)
        goto free_work;
    memcpy(lu, sys->A, nn * sizeof *lu);
    memcpy(x, sys->B, (size_t)n * (size_t)m * sizeof *x);
    double anorm = LAPACKE_dlange(LAPACK_ROW_MAJOR, '1', n, n, lu, n);
    lapack_int info = LAPACKE_dgetrf(LAPACK_ROW_MAJOR, n, n, lu, n, piv);
    double rcond = 0.0;
    if (info == 0 && anorm > 0.0
        && LAPACKE_dgecon(LAPACK_ROW_MAJOR, '1', n, lu, n, anorm, &rcond) != 0)
        rcond = 0.0;
    if (info == 0 && rcond > 10.0 * DBL_EPSILON) {
        /* G = D - C A^-1 B. */
        err = CORE_ENUMERIC;
        if (LAPACKE_dgetrs(LAPACK_ROW_MAJOR, 'N', n, m, lu, n, piv, x, m) != 0)
            goto free_work;
        /* An entry within rounding of zero is zero: |G_ij| below 10 n eps (|D_ij| +
         * |c_i| |x_j|), the error bound of the product and of a well-conditioned solve.
         * (q/w_g of an aircraft's short period is exactly 0, computed as ~1e-20.) */
        for (int i = 0; i < p; i++)
            for (int j = 0; j < m; j++) {
                double s = 0.0, cn = 0.0, xn = 0.0;
                for (int k = 0; k < n; k++) {
                    double c = sys->C[(size_t)i * n + k], xk = x[(size_t)k * m + j];
                    s += c * xk;
                    cn += c * c;
                    xn += xk * xk;
                }
                double g = G[(size_t)i * m + j] - s;
                double bound = 10.0 * n * DBL_EPSILON
                               * (fabs(G[(size_t)i * m + j]) + sqrt(cn) * sqrt(xn));
                G[(size_t)i * m + j] = fabs(g) <= bound ? 0.0 : g;
            }
    } else {
        /* A pole at s = 0: each channel from its asymptote K s^order. */
        for (int i = 0; i < p; i++)
            for (int j = 0; j < m; j++) {
                int order = 0;
                double K = 0.0;
                err = core_lowfreq_asymptote(sys, i, j, &order, &K);
                if (err != CORE_OK)
                    goto free_work;
                double g;
                if (K == 0.0 || order > 0)
                    g = 0.0;
                else if (order < 0)
                    g = copysign(INFINITY, K);
                else
                    g = K;
                G[(size_t)i * m + j] = g;
            }
    }
    err = CORE_OK;
free_work:
    free(lu);
    free(x);
    free(piv);
    return err;
}

/* The SISO model of channel (out_i, in_j) into *out (names not copied). */
static int siso_channel(const core_ss *sys, int out_i, int in_j, core_ss *out)
{
    int n = sys->n, m = sys->m;
    int err = core_ss_init(out, n, 1, 1);
    if (err != CORE_OK)
        return err;
    if (n > 0) {
        memcpy(out->A, sys->A, (size_t)n * (size_t)n * sizeof(double));
        for (int k = 0; k < n; k++) {
            out->B[k] = sys->B[(size_t)k * m + in_j];
            out->C[k] = sys->C[(size_t)out_i * n + k];
        }
    }
    out->D[0] = sys->D[(size_t)out_i * m + in_j];
    return CORE_OK;
}

/* |H(jw)|^2 - level of a SISO plan; +INFINITY at a pole. */
static double gain_excess(core_freqresp_plan *plan, double w, double level)
{
    double complex h;
    if (core_freqresp_eval(plan, CMPLX(0.0, w), &h) != CORE_OK)
        return INFINITY;
    double a = cabs(h);
    return a * a - level;
}

int core_bandwidth(const core_ss *sys, int out_i, int in_j, double *bw)
{
    if (sys == NULL || bw == NULL || out_i < 0 || out_i >= sys->p || in_j < 0
        || in_j >= sys->m)
        return CORE_EINVAL;
    *bw = NAN;
    core_ss siso;
    int err = siso_channel(sys, out_i, in_j, &siso);
    if (err != CORE_OK)
        return err;
    core_freqresp_plan *plan = NULL;
    double g0 = 0.0, lo_exp = 0.0, hi_exp = 0.0;
    err = core_dcgain(&siso, &g0);
    if (err != CORE_OK)
        goto free_siso;
    if (g0 == 0.0 || !isfinite(g0))
        goto free_siso; /* NAN, CORE_OK */
    err = core_freq_range_auto(&siso, &lo_exp, &hi_exp);
    if (err != CORE_OK)
        goto free_siso;
    err = core_freqresp_plan_new(&siso, &plan);
    if (err != CORE_OK)
        goto free_siso;
    /* MATLAB: the gain drops to 10^(-3/20) of the DC gain, i.e. |H|^2 = 10^(-0.3) G0^2. */
    double level = g0 * g0 * pow(10.0, -0.3);
    /* Start a decade below the auto range, where |H| is essentially |G0|. */
    const int per_decade = 50;
    double step = pow(10.0, 1.0 / per_decade);
    double a = pow(10.0, lo_exp - 1.0);
    double fa = gain_excess(plan, a, level);
    for (int tries = 0; tries < 20 && !(fa > 0.0); tries++) {
        a /= 10.0;
        fa = gain_excess(plan, a, level);
    }
    double top = pow(10.0, hi_exp + 3.0);
    double b = a, fb = fa;
    int found = 0;
    if (!(fa > 0.0)) {
        *bw = a; /* already below the level at the bottom of the search: report the start */
        err = CORE_OK;
        goto free_plan;
    }
    while (b < top) {
        a = b;
        fa = fb;
        b = a * step;
        fb = gain_excess(plan, b, level);
        if (fb <= 0.0) {
            found = 1;
            break;
        }
    }
    if (!found) {
        *bw = INFINITY;
        err = CORE_OK;
        goto free_plan;
    }
    /* Bisection in log w: f(a) > 0 >= f(b), to the last bit. */
    for (int it = 0; it < 200 && b - a > 2.0 * DBL_EPSILON * b; it++) {
        double c = sqrt(a * b);
        if (!(c > a && c < b))
            break;
        double fc = gain_excess(plan, c, level);
        if (fc > 0.0)
            a = c;
        else
            b = c;
    }
    *bw = 0.5 * (a + b);
    err = CORE_OK;
free_plan:
    core_freqresp_plan_free(plan);
free_siso:
    core_ss_free(&siso);
    return err;
}

static double wrap180(double deg)
{
    return deg - 360.0 * round(deg / 360.0);
}

/* L(jw) of a SISO plan; returns 0 at a pole (treated as no data). */
static int loop_at(core_freqresp_plan *plan, double w, double complex *L)
{
    return core_freqresp_eval(plan, CMPLX(0.0, w), L) == CORE_OK && isfinite(creal(*L))
           && isfinite(cimag(*L)) && *L != 0.0;
}

/* Refines a gain crossover in (a, b) where log|L| changes sign (sa = sign at a). */
static double refine_gain(core_freqresp_plan *plan, double a, double b, int sa)
{
    for (int it = 0; it < 200 && b - a > 2.0 * DBL_EPSILON * b; it++) {
        double c = sqrt(a * b);
        if (!(c > a && c < b))
            break;
        double complex L;
        if (!loop_at(plan, c, &L))
            break;
        int sc = cabs(L) > 1.0;
        if (sc == sa)
            a = c;
        else
            b = c;
    }
    return 0.5 * (a + b);
}

/* Refines a phase crossover in (a, b): the phase continued from pa (unwrapped, at a) crosses
 * level. */
static double refine_phase(core_freqresp_plan *plan, double a, double b, double pa, double level)
{
    double complex La;
    if (!loop_at(plan, a, &La))
        return 0.5 * (a + b);
    int sa = pa > level;
    for (int it = 0; it < 200 && b - a > 2.0 * DBL_EPSILON * b; it++) {
        double c = sqrt(a * b);
        if (!(c > a && c < b))
            break;
        double complex Lc;
        if (!loop_at(plan, c, &Lc))
            break;
        double pc = pa + wrap180((carg(Lc) - carg(La)) * (180.0 / M_PI));
        int sc = pc > level;
        if (sc == sa) {
            a = c;
            La = Lc;
            pa = pc;
        } else {
            b = c;
        }
    }
    return 0.5 * (a + b);
}

/* Keeps the gain margin nearest 0 dB (MATLAB margin); the first candidate wins ties. */
static void consider_gain_margin(core_margins *out, double gm, double w)
{
    double gm_db = 20.0 * log10(gm);
    if (isnan(out->w_phase_crossover) || fabs(gm_db) < fabs(out->gain_margin_db)) {
        out->gain_margin = gm;
        out->gain_margin_db = gm_db;
        out->w_phase_crossover = w;
    }
}

int core_margins_compute(const core_ss *sys, int out_i, int in_j, core_margins *out)
{
    if (sys == NULL || out == NULL || out_i < 0 || out_i >= sys->p || in_j < 0
        || in_j >= sys->m)
        return CORE_EINVAL;
    out->gain_margin = INFINITY;
    out->gain_margin_db = INFINITY;
    out->phase_margin_deg = INFINITY;
    out->w_gain_crossover = NAN;
    out->w_phase_crossover = NAN;
    core_ss siso;
    int err = siso_channel(sys, out_i, in_j, &siso);
    if (err != CORE_OK)
        return err;
    core_freqresp_plan *plan = NULL;
    double *w = NULL;
    double complex *L = NULL;
    double *ph = NULL;
    double lo_exp = 0.0, hi_exp = 0.0;
    err = core_freq_range_auto(&siso, &lo_exp, &hi_exp);
    if (err != CORE_OK)
        goto free_siso;
    lo_exp -= 2.0;
    hi_exp += 2.0;
    size_t nw = (size_t)ceil((hi_exp - lo_exp) * 200.0) + 1;
    w = malloc(nw * sizeof *w);
    L = malloc(nw * sizeof *L);
    ph = malloc(nw * sizeof *ph);
    err = CORE_ENOMEM;
    if (w == NULL || L == NULL || ph == NULL)
        goto free_grid;
    core_grid_log(lo_exp, hi_exp, nw, w);
    err = core_freqresp(&siso, w, nw, L, NULL, NULL);
    if (err != CORE_OK)
        goto free_grid;
    err = core_bode(&siso, w, nw, L, NULL, NULL, ph);
    if (err != CORE_OK)
        goto free_grid;
    err = core_freqresp_plan_new(&siso, &plan);
    if (err != CORE_OK)
        goto free_grid;
    /* A phase crossover at w = 0 (as MATLAB reports it): the low-frequency asymptote K s^k
     * has phase 90k (+180 for K < 0) = -180 mod 360; |L(0)| is infinite for k < 0 (gain
     * margin 0), |K| for k = 0, and 0 for k > 0 (gain margin INFINITY). */
    int order = 0;
    double K = 0.0;
    err = core_lowfreq_asymptote(&siso, 0, 0, &order, &K);
    if (err != CORE_OK)
        goto free_plan;
    if (K != 0.0) {
        int phase0 = 90 * order + (K < 0.0 ? 180 : 0);
        if (((phase0 % 360) + 360) % 360 == 180)
            consider_gain_margin(out, order < 0 ? 0.0 : (order == 0 ? 1.0 / fabs(K) : INFINITY),
                                 0.0);
    }
    double best_pm = INFINITY;
    size_t prev = nw; /* index of the previous finite point */
    for (size_t k = 0; k < nw; k++) {
        if (!isfinite(ph[k]))
            continue;
        if (prev < nw) {
            double a = w[prev], b = w[k];
            int ga = cabs(L[prev]) > 1.0, gb = cabs(L[k]) > 1.0;
            if (ga != gb) {
                double wc = refine_gain(plan, a, b, ga);
                double complex Lc;
                if (loop_at(plan, wc, &Lc)) {
                    double pm = wrap180(180.0 + carg(Lc) * (180.0 / M_PI));
                    if (fabs(pm) < fabs(best_pm)) {
                        best_pm = pm;
                        out->phase_margin_deg = pm;
                        out->w_gain_crossover = wc;
                    }
                }
            }
            /* Odd multiples of 180 between the two unwrapped phases. */
            double ka = floor((ph[prev] - 180.0) / 360.0), kb = floor((ph[k] - 180.0) / 360.0);
            if (ka != kb) {
                double level = 180.0 + 360.0 * (ka > kb ? ka : kb);
                double wc = refine_phase(plan, a, b, ph[prev], level);
                double complex Lc;
                if (loop_at(plan, wc, &Lc))
                    consider_gain_margin(out, 1.0 / cabs(Lc), wc);
            }
        }
        prev = k;
    }
    err = CORE_OK;
free_plan:
    core_freqresp_plan_free(plan);
free_grid:
    free(w);
    free(L);
    free(ph);
free_siso:
    core_ss_free(&siso);
    return err;
}

int core_is_stable(const core_ss *sys)
{
    if (sys == NULL)
        return CORE_EINVAL;
    int n = sys->n;
    if (n == 0)
        return 1;
    double complex *poles = malloc((size_t)n * sizeof *poles);
    if (poles == NULL)
        return CORE_ENOMEM;
    int result = core_ss_poles(sys, poles);
    if (result == CORE_OK) {
        result = 1;
        for (int k = 0; k < n; k++)
            if (!(creal(poles[k]) < 0.0))
                result = 0;
    }
    free(poles);
    return result;
}
