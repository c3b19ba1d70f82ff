/* Body of the batch evaluation of core/freqresp.c: core_freqresp_eval for BW frequencies at
 * once, one per lane of a vector of BW doubles, for single-input plans. Included by
 * core/freqresp.c once per width (no include guard, on purpose), with these defined:
 *   BW          lanes (2 or 4)
 *   BV, BM      vector of BW doubles, vector of BW 64-bit integers (a mask: lanes 0 or -1)
 *   BFN(name)   name with the width's suffix
 *   BATTR       attributes of every function here (the target of the width)
 *   BSPLAT(x)   BV with x in every lane
 *   BANY(m)     nonzero when some lane of mask m is set
 * and the scalar helpers of core/freqresp.c in scope (exceeds_modulus, modulus_within,
 * pivot_threshold). The file undefines the seven macros at its end.
 *
 * The same bits as the scalar code, lane by lane: every value is computed by the same IEEE
 * operations on the same operands in the same order as in solve_hessenberg_siso,
 * eval_siso_order2 and the output loop of core_freqresp_eval (zero terms included: the
 * imaginary parts 0.0 of H's entries are multiplied and added as there), and every choice
 * between the two pivots is made per lane: both candidates' operands are formed and one is
 * kept by a bitwise blend, so only the chosen lane's value enters later operations. The
 * comparisons of exceeds_modulus and modulus_within are made on |re| and |im| with vector
 * compares; where they do not decide (the band where hypot matters, and NaN), the scalar
 * function answers for that lane. What the vector code does not reproduce it refuses: a
 * function returns -1 when some lane is singular (a zero pivot, or a pivot under the
 * threshold: the scalar path sets those outputs to INFINITY and counts them) or ends in a
 * NaN (whose payload may depend on the order of the operands of a commutative operation,
 * which the compiler is free to choose), and the caller redoes the group frequency by
 * frequency with core_freqresp_eval. Nothing here may be contracted into fused
 * multiply-adds: the targets do not include FMA. */

/* a where m is set, b elsewhere (bit for bit). */
static inline BATTR BV BFN(blend)(BM m, BV a, BV b)
{
    return (BV)(((BM)a & m) | ((BM)b & ~m));
}

/* |v| per lane (clears the sign bit, as fabs). */
static inline BATTR BV BFN(vabs)(BV v)
{
    return (BV)((BM)v & ~(BM)BSPLAT(-0.0));
}

static inline BATTR BV BFN(load)(const double *x)
{
    BV v;
    memcpy(&v, x, sizeof v);
    return v;
}

/* exceeds_modulus(x, re, im) per lane, as a mask. */
static inline BATTR BM BFN(exceeds)(double x, BV re, BV im)
{
    BV xv = BSPLAT(x), are = BFN(vabs)(re), aim = BFN(vabs)(im);
    BM no = (BM)(xv <= are) | (BM)(xv <= aim);
    BM yes = (BM)(xv > are + aim) & ~no;
    BM band = ~(no | yes);
    if (BANY(band)) {
        for (int l = 0; l < BW; l++)
            if (band[l])
                yes[l] = exceeds_modulus(x, re[l], im[l]) ? -1 : 0;
    }
    return yes;
}

/* Whether modulus_within(re, im, tiny) holds in some lane. */
static inline BATTR int BFN(any_within)(BV re, BV im, BV tiny)
{
    BM in = ~((BM)(BFN(vabs)(re) > tiny) | (BM)(BFN(vabs)(im) > tiny));
    if (!BANY(in))
        return 0;
    for (int l = 0; l < BW; l++)
        if (in[l] && modulus_within(re[l], im[l], tiny[l]))
            return 1;
    return 0;
}

/* pivot_threshold per lane; on the imaginary axis (s_re == 0, core_freqresp's case) |s| is
 * |s_im| and the vector operations are the scalar ones. */
static inline BATTR BV BFN(threshold)(const core_freqresp_plan *plan, double s_re, BV s_im)
{
    BV tiny;
    if (s_re == 0.0)
        return DBL_EPSILON * (BFN(vabs)(s_im) + plan->hnorm);
    for (int l = 0; l < BW; l++)
        tiny[l] = pivot_threshold(plan, s_re, s_im[l]);
    return tiny;
}

/* Stores the lanes of one channel's response and returns a mask of the NaN lanes. */
static inline BATTR BM BFN(store)(BV o_re, BV o_im, double complex *H)
{
    for (int l = 0; l < BW; l++)
        H[l] = CMPLX(o_re[l], o_im[l]);
    return (BM)(o_re != o_re) | (BM)(o_im != o_im);
}

/* One column of an elimination step: the entry U goes to row k of the factor, and the
 * carried row's entry becomes R - l U. In the pivot-on-row-k+1 branch U is the entry of row
 * k+1 of sI - H and R the carried one; in the other branch the other way round: this is the
 * arithmetic of both branches of solve_hessenberg_siso. */
static inline BATTR void BFN(column)(BV *u_re, BV *u_im, BV *r_re, BV *r_im, BV U_re, BV U_im,
                                     BV R_re, BV R_im, BV l_re, BV l_im)
{
    *u_re = U_re;
    *u_im = U_im;
    *r_re = R_re - (l_re * U_re - l_im * U_im);
    *r_im = R_im - (l_re * U_im + l_im * U_re);
}

/* core_freqresp_eval for a single-input plan (m == 1, n >= 1) at s_re + j s_im[l], l < BW:
 * H[c * stride + l] for every channel c. ws: n (n + 1) + 4 n entries (U's upper triangle
 * packed row by row, r and x, real and imaginary parts), aligned. Returns 0, or -1
 * when the group must be redone by the scalar path (H partly written). */
static BATTR int BFN(batch_siso)(const core_freqresp_plan *plan, double s_re,
                                 const double *s_im_lanes, BV *restrict ws, double complex *H,
                                 size_t stride)
{
    int n = plan->n, p = plan->p;
    const double *h = plan->h, *bt = plan->bt;
    size_t tri = (size_t)n * (size_t)(n + 1) / 2;
    BV *u_re = ws, *u_im = ws + tri, *r_re = u_im + tri, *r_im = r_re + n;
    BV *x_re = r_im + n, *x_im = x_re + n;
    BV s_im = BFN(load)(s_im_lanes);
    BV tiny = BFN(threshold)(plan, s_re, s_im);
    BV zero = BSPLAT(0.0);

    /* first_row: row 0 of sI - H */
    for (int j = 0; j < n; j++) {
        r_re[j] = BSPLAT(-h[j]);
        r_im[j] = zero;
    }
    r_re[0] = BSPLAT(-h[0] + s_re);
    r_im[0] = zero + s_im;
    BV y_re = BSPLAT(bt[0]), y_im = zero;
    /* Row k of U is at u[off - k + j], j >= k, off = k n - k (k - 1) / 2. */
    size_t off = 0;
    for (int k = 0; k < n - 1; k++) {
        const double *next = h + (size_t)(k + 1) * n;
        BV *uk_re = u_re + off - k, *uk_im = u_im + off - k;
        double bnext = bt[k + 1];
        double sub = -next[k];
        BV d_re = BSPLAT(-next[k + 1] + s_re), d_im = 0.0 + s_im;
        BV p_re = r_re[k], p_im = r_im[k];
        BM a = BFN(exceeds)(fabs(sub), p_re, p_im); /* lanes pivoting on row k + 1 */
        BV den = p_re * p_re + p_im * p_im;
        if (BANY((BM)(den == zero) & ~a))
            return -1;
        BV subv = BSPLAT(sub), q = BFN(blend)(a, subv, den);
        BV l_re = BFN(blend)(a, p_re, subv * p_re) / q;
        BV l_im = BFN(blend)(a, p_im, BSPLAT(-sub) * p_im) / q;
        uk_re[k] = BFN(blend)(a, subv, p_re);
        uk_im[k] = BFN(blend)(a, zero, p_im);
        if (BFN(any_within)(uk_re[k], uk_im[k], tiny))
            return -1;
        {
            BV o_re = r_re[k + 1], o_im = r_im[k + 1];
            BFN(column)(&uk_re[k + 1], &uk_im[k + 1], &r_re[k + 1], &r_im[k + 1],
                        BFN(blend)(a, d_re, o_re), BFN(blend)(a, d_im, o_im),
                        BFN(blend)(a, o_re, d_re), BFN(blend)(a, o_im, d_im), l_re, l_im);
        }
        /* Columns k + 2.. (entries -h + 0j of row k + 1): one loop per kind of group, the
         * blends only where the lanes disagree. */
        int all = BANY(a) ? (BANY(~a) ? 0 : 1) : -1;
        if (all > 0) {
            for (int j = k + 2; j < n; j++)
                BFN(column)(&uk_re[j], &uk_im[j], &r_re[j], &r_im[j], BSPLAT(-next[j]), zero,
                            r_re[j], r_im[j], l_re, l_im);
        } else if (all < 0) {
            for (int j = k + 2; j < n; j++)
                BFN(column)(&uk_re[j], &uk_im[j], &r_re[j], &r_im[j], r_re[j], r_im[j],
                            BSPLAT(-next[j]), zero, l_re, l_im);
        } else {
            for (int j = k + 2; j < n; j++) {
                BV v_re = BSPLAT(-next[j]), o_re = r_re[j], o_im = r_im[j];
                BM t = ((BM)v_re ^ (BM)o_re) & a;
                BFN(column)(&uk_re[j], &uk_im[j], &r_re[j], &r_im[j], (BV)((BM)o_re ^ t),
                            (BV)((BM)o_im & ~a), (BV)((BM)v_re ^ t), (BV)((BM)o_im & a),
                            l_re, l_im);
            }
        }
        x_re[k] = BFN(blend)(a, BSPLAT(bnext), y_re);
        x_im[k] = BFN(blend)(a, zero, y_im);
        BV ya_re = y_re - l_re * bnext, ya_im = y_im - l_im * bnext;
        BV yb_re = bnext - (l_re * y_re - l_im * y_im);
        BV yb_im = -(l_re * y_im + l_im * y_re);
        y_re = BFN(blend)(a, ya_re, yb_re);
        y_im = BFN(blend)(a, ya_im, yb_im);
        off += (size_t)(n - k);
    }
    /* off is now the start of row n - 1, its only entry the diagonal. */
    u_re[off] = r_re[n - 1];
    u_im[off] = r_im[n - 1];
    x_re[n - 1] = y_re;
    x_im[n - 1] = y_im;
    if (BFN(any_within)(u_re[off], u_im[off], tiny))
        return -1;
    for (int k = n - 1; k >= 0; k--) {
        const BV *uk_re = u_re + off - k, *uk_im = u_im + off - k;
        BV p_re = uk_re[k], p_im = uk_im[k];
        BV den = p_re * p_re + p_im * p_im;
        BV i_re = p_re / den, i_im = -p_im / den;
        BV a_re = x_re[k], a_im = x_im[k];
        for (int j = k + 1; j < n; j++) {
            BV xr = x_re[j], xi = x_im[j];
            a_re -= uk_re[j] * xr - uk_im[j] * xi;
            a_im -= uk_re[j] * xi + uk_im[j] * xr;
        }
        x_re[k] = a_re * i_re - a_im * i_im;
        x_im[k] = a_re * i_im + a_im * i_re;
        if (k > 0)
            off -= (size_t)(n - k + 1);
    }
    BM nan = (BM)zero;
    for (int i = 0; i < p; i++) {
        const double *ci = plan->ct + (size_t)i * n;
        BV a_re = BSPLAT(plan->d[i]), a_im = zero;
        for (int k = 0; k < n; k++) {
            a_re += ci[k] * x_re[k];
            a_im += ci[k] * x_im[k];
        }
        nan |= BFN(store)(a_re, a_im, H + (size_t)i * stride);
    }
    return BANY(nan) ? -1 : 0;
}

/* batch_siso for order 2 written out as eval_siso_order2 (any number of outputs), without
 * workspace. */
static BATTR int BFN(batch_order2)(const core_freqresp_plan *plan, double s_re,
                                   const double *s_im_lanes, double complex *H, size_t stride)
{
    const double *h = plan->h, *bt = plan->bt, *ct = plan->ct;
    BV s_im = BFN(load)(s_im_lanes);
    BV tiny = BFN(threshold)(plan, s_re, s_im);
    BV zero = BSPLAT(0.0);
    BV r0_re = BSPLAT(-h[0] + s_re), r0_im = 0.0 + s_im; /* row 0 of sI - H */
    BV r1_re = BSPLAT(-h[1]), r1_im = zero;
    double sub = -h[2];
    BV d_re = BSPLAT(-h[3] + s_re), d_im = 0.0 + s_im; /* entry (1, 1) of sI - H */
    BM a = BFN(exceeds)(fabs(sub), r0_re, r0_im);       /* lanes pivoting on row 1 */
    BV den = r0_re * r0_re + r0_im * r0_im;
    if (BANY((BM)(den == zero) & ~a))
        return -1;
    BV subv = BSPLAT(sub), q = BFN(blend)(a, subv, den);
    BV l_re = BFN(blend)(a, r0_re, subv * r0_re) / q;
    BV l_im = BFN(blend)(a, r0_im, BSPLAT(-sub) * r0_im) / q;
    BV u00_re = BFN(blend)(a, subv, r0_re), u00_im = BFN(blend)(a, zero, r0_im);
    BV u01_re = BFN(blend)(a, d_re, r1_re), u01_im = BFN(blend)(a, d_im, r1_im);
    BV R_re = BFN(blend)(a, r1_re, d_re), R_im = BFN(blend)(a, r1_im, d_im);
    r1_re = R_re - (l_re * u01_re - l_im * u01_im);
    r1_im = R_im - (l_re * u01_im + l_im * u01_re);
    BV x0_re = BFN(blend)(a, BSPLAT(bt[1]), BSPLAT(bt[0])), x0_im = zero;
    BV y0_re = BSPLAT(bt[0]), y0_im = zero;
    BV ya_re = y0_re - l_re * bt[1], ya_im = y0_im - l_im * bt[1];
    BV yb_re = bt[1] - (l_re * y0_re - l_im * y0_im);
    BV yb_im = -(l_re * y0_im + l_im * y0_re);
    BV y_re = BFN(blend)(a, ya_re, yb_re), y_im = BFN(blend)(a, ya_im, yb_im);
    if (BFN(any_within)(u00_re, u00_im, tiny) || BFN(any_within)(r1_re, r1_im, tiny))
        return -1;
    BV den1 = r1_re * r1_re + r1_im * r1_im;
    BV i1_re = r1_re / den1, i1_im = -r1_im / den1;
    BV x1_re = y_re * i1_re - y_im * i1_im;
    BV x1_im = y_re * i1_im + y_im * i1_re;
    BV den0 = u00_re * u00_re + u00_im * u00_im;
    BV i0_re = u00_re / den0, i0_im = -u00_im / den0;
    BV a_re = x0_re, a_im = x0_im;
    a_re -= u01_re * x1_re - u01_im * x1_im;
    a_im -= u01_re * x1_im + u01_im * x1_re;
    x0_re = a_re * i0_re - a_im * i0_im;
    x0_im = a_re * i0_im + a_im * i0_re;
    BM nan = (BM)zero;
    for (int i = 0; i < plan->p; i++) {
        BV o_re = BSPLAT(plan->d[i]), o_im = zero;
        o_re += ct[2 * i] * x0_re;
        o_im += ct[2 * i] * x0_im;
        o_re += ct[2 * i + 1] * x1_re;
        o_im += ct[2 * i + 1] * x1_im;
        nan |= BFN(store)(o_re, o_im, H + (size_t)i * stride);
    }
    return BANY(nan) ? -1 : 0;
}

/* The width's parameters end here, so that the next inclusion can define them again. */
#undef BW
#undef BV
#undef BM
#undef BFN
#undef BATTR
#undef BSPLAT
#undef BANY
