/* A growable byte buffer with a hard cap (after curl's dynbuf). On any failure (allocation,
 * or growing past the cap) the buffer frees its memory and stays failed: later appends fail
 * too, so a writer can append freely and check once at the end. api_buf_take hands the bytes
 * out. */
#ifndef LTI_API_TEXT_BUF_H
#define LTI_API_TEXT_BUF_H

#include <stdarg.h>
#include <stddef.h>

typedef struct api_buf {
    char *data;   /* NUL-terminated when non-NULL */
    size_t len;
    size_t cap;
    size_t max;   /* hard cap on len */
    int failed;
} api_buf;

/* An empty buffer that may grow to max bytes (0: SIZE_MAX/2). Allocates nothing yet; cannot
 * fail. The buffer owns the memory it allocates later, until api_buf_take or api_buf_free. */
void api_buf_init(api_buf *b, size_t max);
/* Frees the memory and resets to empty (the cap is kept, failed cleared). Cannot fail. */
void api_buf_free(api_buf *b);
/* Makes room for extra more bytes at once, so that appending them later does not move the
 * buffer (a writer that knows the size of what follows calls this first). Does nothing when
 * extra would pass the cap. Returns 0, or -1 (out of memory: the buffer failed, freed). */
int api_buf_reserve(api_buf *b, size_t extra);
/* Append bytes / a C string / a formatted string. Return 0, or -1 (buffer failed, freed).
 * Every appender below fails the same way, so a writer may append freely and check once. */
int api_buf_append(api_buf *b, const void *data, size_t len);
int api_buf_puts(api_buf *b, const char *s);
int api_buf_printf(api_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Appends x as the shortest decimal that round-trips (api_fmt_double); non-finite as null.
 * Returns 0 or -1. */
int api_buf_double(api_buf *b, double x);
/* Appends a JSON array of n doubles x[0], x[stride], ... (stride >= 1); non-finite as null.
 * Returns 0 or -1. */
int api_buf_doubles(api_buf *b, const double *x, size_t n, size_t stride);
/* Appends s (NUL-terminated) as a JSON string literal (RFC 8259 section 7): '"', '\' and
 * control characters escaped, each maximal invalid UTF-8 subpart as U+FFFD. Returns 0 or -1. */
int api_buf_json_string(api_buf *b, const char *s);
/* Appends s (NUL-terminated) as one CSV field (RFC 4180 section 2): as it is, or, when it
 * holds a comma, a double quote, CR or LF, between double quotes with each quote doubled.
 * Returns 0 or -1. */
int api_buf_csv_field(api_buf *b, const char *s);
/* Hands out the bytes (NUL-terminated, malloc'd; an empty buffer gives ""), stores the length
 * in *len (may be NULL) and resets the buffer. NULL if the buffer failed (or, empty, when no
 * memory is left for the ""). The caller owns the bytes and frees them. */
char *api_buf_take(api_buf *b, size_t *len);

#endif
