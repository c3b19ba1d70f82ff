/* Zeros of one channel (output i, input j) of a state-space model: its relative degree (the
 * number of zeros at infinity, from the Markov parameters) and its finite transmission zeros
 * (from the system pencil). The lowest analysis layer above the model: lowfreq, freqresp and
 * measures build on it, and it uses nothing of theirs. */
#ifndef LTI_CORE_ZEROS_H
#define LTI_CORE_ZEROS_H

#include <complex.h>

#include "core/core.h"
#include "core/model.h"

/* Relative degree of channel (out_i, in_j): the smallest r >= 0 with a nonzero Markov
 * parameter h_r (h_0 = d, h_r = c A^(r-1) b), stored in *reldeg, and h_r in *lead (the
 * leading coefficient of the numerator over the monic det(sI - A)). For r >= 1, an h_r of at
 * most 1e3 (n + 1) eps |c| |A|^(r-1) |b| (1-norms) is rounding and counts as zero. *reldeg =
 * -1 and *lead = 0 when the channel is identically zero. The indices must be valid (asserted,
 * not checked). CORE_OK, or CORE_ENOMEM (with *reldeg = -1, *lead = 0). */
int core_zeros_reldeg(const core_ss *sys, int out_i, int in_j, int *reldeg, double *lead);

/* Transmission zeros of channel (out_i, in_j): the finite generalized eigenvalues of the
 * pencil [[A, b], [c, d]] - s [[I, 0], [0, 0]] (LAPACK dggev), keeping only the n - r of
 * smallest modulus (r from core_zeros_reldeg; the others belong to the zeros at infinity),
 * sorted by modulus. *nz receives the count (0 when n == 0 or the channel is identically
 * zero); zeros has room for n entries (caller owns). CORE_EINVAL for a NULL sys or nz or an
 * index out of range, CORE_ENOMEM, CORE_ENUMERIC when dggev fails. */
int core_zeros(const core_ss *sys, int out_i, int in_j, double complex *zeros, int *nz);

#endif
