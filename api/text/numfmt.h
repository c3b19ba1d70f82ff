/* Shortest round-trip formatting of doubles, as JavaScript's Number.prototype.toString
 * writes them (JSON.stringify): the fewest significant digits that parse back to the same
 * double, plain notation for 1e-6 <= |x| < 1e21 ("100", "0.001", "123.456"), exponent form
 * otherwise ("1e-7", "1.5e+300"); "-0" for negative zero. */
#ifndef LTI_API_TEXT_NUMFMT_H
#define LTI_API_TEXT_NUMFMT_H

#include <stddef.h>

#define API_FMT_DOUBLE_MAX 32

/* Room api_fmt_doubles needs for n numbers: at most 25 characters a number
 * ("-0.0000012345678901234567") and a comma, and the last number's API_FMT_DOUBLE_MAX.
 * The caller keeps n below SIZE_MAX / 26 - 2. */
#define API_FMT_DOUBLES_MAX(n) ((size_t)(n) * 26 + API_FMT_DOUBLE_MAX)

/* Writes x into out (at least API_FMT_DOUBLE_MAX bytes, any of which it may write; those
 * past the NUL are unspecified), NUL-terminated, and returns the length. A non-finite x
 * writes "null" (JSON has no literal for it) and returns 4. Cannot fail. */
size_t api_fmt_double(double x, char *out);

/* Writes x[0], x[stride], ..., x[(n - 1) stride] (stride >= 1) as api_fmt_double does,
 * separated by commas, into out (API_FMT_DOUBLES_MAX(n) bytes), and returns the length
 * written; no NUL, the bytes past the length are unspecified. Cannot fail. */
size_t api_fmt_doubles(const double *x, size_t n, size_t stride, char *out);

#endif
