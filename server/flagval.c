/* Sizes, durations and integers given to command-line flags, and the message for a bad one
 * (see flagval.h). */
#include "server/flagval.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>

int srv_parse_size(const char *s, uint64_t *out)
{
    char *end = NULL;
    if (s == NULL || !isdigit((unsigned char)s[0]))
        return -1;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno != 0)
        return -1;
    while (*end == ' ')
        end++;
    unsigned shift = 0;
    switch (toupper((unsigned char)*end)) {
    case 'K': shift = 10; end++; break;
    case 'M': shift = 20; end++; break;
    case 'G': shift = 30; end++; break;
    case 'T': shift = 40; end++; break;
    default: break;
    }
    if (shift != 0 && *end == 'i')
        end++;
    if (*end == 'B' || (shift != 0 && *end == 'b'))
        end++;
    if (*end != '\0')
        return -1;
    if (shift != 0 && v > (UINT64_MAX >> shift))
        return -1;
    *out = (uint64_t)v << shift;
    return 0;
}

int srv_parse_duration(const char *s, int64_t *out)
{
    char *end = NULL;
    if (s == NULL || !isdigit((unsigned char)s[0]))
        return -1;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (errno != 0)
        return -1;
    int64_t mult = 1;
    switch (*end) {
    case '\0': break;
    case 's': mult = 1; end++; break;
    case 'm': mult = 60; end++; break;
    case 'h': mult = 3600; end++; break;
    case 'd': mult = 86400; end++; break;
    default: return -1;
    }
    if (*end != '\0' || v > INT64_MAX / mult)
        return -1;
    *out = (int64_t)v * mult;
    return 0;
}

int srv_flag_int(const char *flag, const char *value, int64_t min, int64_t max, int64_t *out,
                 char *err, size_t errsz)
{
    char *end = NULL;
    errno = 0;
    long long v = strtoll(value, &end, 10);
    if (value[0] == '\0' || *end != '\0' || errno != 0 || v < min || v > max) {
        snprintf(err, errsz, "--%s '%s': expected an integer from %lld to %lld", flag, value,
                 (long long)min, (long long)max);
        return -1;
    }
    *out = (int64_t)v;
    return 0;
}

/* srv_flag_size and srv_flag_count: the same parser, and a message for bytes or for a count. */
static int flag_scaled(const char *flag, const char *value, uint64_t min, uint64_t max,
                       int bytes, uint64_t *out, char *err, size_t errsz)
{
    uint64_t v = 0;
    if (srv_parse_size(value, &v) != 0 || v < min || v > max) {
        snprintf(err, errsz, "--%s '%s': expected %s from %llu to %llu%s (suffixes K, M, G, T, "
                 "e.g. %s)", flag, value, bytes ? "a size" : "a count", (unsigned long long)min,
                 (unsigned long long)max, bytes ? " bytes" : "", bytes ? "16MiB" : "2M");
        return -1;
    }
    *out = v;
    return 0;
}

int srv_flag_size(const char *flag, const char *value, uint64_t min, uint64_t max,
                  uint64_t *out, char *err, size_t errsz)
{
    return flag_scaled(flag, value, min, max, 1, out, err, errsz);
}

int srv_flag_count(const char *flag, const char *value, uint64_t min, uint64_t max,
                   uint64_t *out, char *err, size_t errsz)
{
    return flag_scaled(flag, value, min, max, 0, out, err, errsz);
}

int srv_flag_duration(const char *flag, const char *value, int64_t min, int64_t max,
                      int64_t *out, char *err, size_t errsz)
{
    int64_t v = 0;
    if (srv_parse_duration(value, &v) != 0 || v < min || v > max) {
        snprintf(err, errsz, "--%s '%s': expected seconds from %lld to %lld "
                 "(suffixes s, m, h, d)", flag, value, (long long)min, (long long)max);
        return -1;
    }
    *out = v;
    return 0;
}
