/* Values of command-line flags, shared by both programs: ltid (server/config.c, for its flags
 * and LTID_* variables) and lti (server/lti_main.c, for its limits). One parser for sizes
 * ("64MiB") and durations ("24h"), and one message for a bad value, naming the flag.
 *
 * Depends on the C library only, so that lti, which links no HTTP or SQLite, compiles this
 * file in beside its main. */
#ifndef LTI_SERVER_FLAGVAL_H
#define LTI_SERVER_FLAGVAL_H

#include <stddef.h>
#include <stdint.h>

/* A size in bytes: decimal digits, optional spaces, then optionally a binary multiple K, M,
 * G or T (either case; 2^10 .. 2^40), optionally followed by "i", then optionally "B" (or
 * "b" after a multiple): "16777216", "16MiB", "16M", "64k", "64kb", "1G", "512B". Returns 0
 * with *out set, or -1 (*out untouched) for anything else: a sign, no digits, an unknown
 * suffix, trailing text, or a value past 2^64 - 1. */
int srv_parse_size(const char *s, uint64_t *out);

/* A duration in seconds: decimal digits, then optionally s, m (60), h (3600) or d (86400):
 * "300", "300s", "5m", "24h", "7d". Returns 0 with *out set, or -1 (*out untouched) for
 * anything else (a sign, spaces, another suffix, a value past INT64_MAX). */
int srv_parse_duration(const char *s, int64_t *out);

/* The value of the flag --flag (name without the dashes) in [min, max]: an integer, a size
 * in bytes, a count written like a size (srv_parse_size: "2M" = 2097152) or a duration in
 * seconds. Each returns 0 with *out set, or -1 (*out untouched) with a one-line message in err
 * (errsz bytes, truncated to fit) that names the flag and the value and says what is
 * expected, e.g.
 *   --max-body '12XB': expected a size from 1024 to 4294967296 bytes (suffixes K, M, G, T,
 *   e.g. 16MiB)
 * to which the caller adds where the value came from ("lti: ", "command line: ").
 * srv_flag_int reads a decimal integer as strtoll does (leading spaces and a sign allowed). */
int srv_flag_int(const char *flag, const char *value, int64_t min, int64_t max, int64_t *out,
                 char *err, size_t errsz);
int srv_flag_size(const char *flag, const char *value, uint64_t min, uint64_t max,
                  uint64_t *out, char *err, size_t errsz);
int srv_flag_count(const char *flag, const char *value, uint64_t min, uint64_t max,
                   uint64_t *out, char *err, size_t errsz);
int srv_flag_duration(const char *flag, const char *value, int64_t min, int64_t max,
                      int64_t *out, char *err, size_t errsz);

#endif
