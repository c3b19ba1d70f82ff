/* Real polynomials in descending powers (MATLAB order): c[0] s^d + ... + c[d]. */
#ifndef LTI_CORE_POLY_H
#define LTI_CORE_POLY_H

#include <complex.h>

/* Roots of c[0..n-1] (degree n-1 after stripping leading zeros) by the eigenvalues of the
 * companion matrix. Writes the degree to *nroots and the roots to roots (caller owns, room for
 * n-1). Errors: CORE_EINVAL (all zero, n < 1), CORE_ENOMEM, CORE_ENUMERIC. */
int core_poly_roots(const double *c, int n, double complex *roots, int *nroots);
/* Monic polynomial with the given roots: nroots+1 real coefficients into c (caller owns).
 * Imaginary parts that cancel between conjugates are dropped. CORE_OK, CORE_EINVAL (nroots
 * < 0, NULL arrays) or CORE_ENOMEM. */
int core_poly_from_roots(const double complex *roots, int nroots, double *c);
/* Evaluates c[0..n-1] at the complex point s (Horner). Cannot fail; 0 for n == 0. */
double complex core_poly_eval(const double *c, int n, double complex s);

#endif
