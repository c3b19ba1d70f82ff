/* Correctly rounded decimal -> double for JSON numbers (the reverse of api/text/numfmt.h), fast
 * enough for requests with millions of numbers. */
#ifndef LTI_API_TEXT_NUMPARSE_H
#define LTI_API_TEXT_NUMPARSE_H

#include <stddef.h>

/* Parses the JSON number (RFC 8259 grammar: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?)
 * that starts at s; end is one past the last readable byte. Returns its length in bytes and
 * stores the nearest double (ties to even, as strtod) in *out, +-inf when it overflows; returns
 * 0 (and leaves *out alone) when s does not start with a JSON number. The byte after the
 * number is not looked at: the caller checks that a delimiter follows. Returns -1 only when
 * memory runs out for a very long number. */
long api_parse_number(const char *s, const char *end, double *out);

#endif
