/* The growable, capped byte buffer of api/text/buf.h. Invariant: either data is NULL and len
 * and cap are 0, or len < cap, data[len] is NUL and len <= max. */
#include "api/text/buf.h"

#include <assert.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/text/numfmt.h"

#ifdef __linux__
#include <sys/mman.h>
#endif

#define MIN_ALLOC 64
#define HUGE_PAGE ((size_t)2 << 20)

/* An empty buffer allowed to grow to max bytes (0: SIZE_MAX/2). Allocates nothing. */
void api_buf_init(api_buf *b, size_t max)
{
    b->data = NULL;
    b->len = 0;
    b->cap = 0;
    b->max = max == 0 ? SIZE_MAX / 2 : max;
    b->failed = 0;
}

/* Frees the bytes and empties the buffer; the cap stays, the failure is forgotten. */
void api_buf_free(api_buf *b)
{
    free(b->data);
    b->data = NULL;
    b->len = 0;
    b->cap = 0;
    b->failed = 0;
}

/* Frees everything and marks the buffer failed. Always returns -1. */
static int fail(api_buf *b)
{
    free(b->data);
    b->data = NULL;
    b->len = 0;
    b->cap = 0;
    b->failed = 1;
    return -1;
}

/* Asks for transparent huge pages under a large buffer: a 48 MB lsim reply takes 12000
 * page faults of 4 KiB, ~1 us each. Only advice: where it fails nothing changes. (A buffer
 * that realloc moves loses them, as the kernel maps huge pages only at 2 MiB-aligned
 * offsets, hence api_buf_reserve.) */
static void advise_huge(char *p, size_t cap)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (cap < 4 * HUGE_PAGE)
        return;
    uintptr_t start = ((uintptr_t)p + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1);
    uintptr_t end = ((uintptr_t)p + cap) & ~(uintptr_t)(HUGE_PAGE - 1);
    if (end > start)
        (void)madvise((void *)start, end - start, MADV_HUGEPAGE);
#else
    (void)p;
    (void)cap;
#endif
}

/* Makes room for extra more bytes and the NUL. Returns 0, or -1 (failed) past the cap or
 * out of memory. */
static int reserve(api_buf *b, size_t extra)
{
    if (b->failed)
        return -1;
    if (extra > b->max - b->len)
        return fail(b);
    size_t need = b->len + extra + 1;
    if (need <= b->cap)
        return 0;
    size_t cap = b->cap == 0 ? MIN_ALLOC : b->cap;
    while (cap < need)
        cap = cap > SIZE_MAX / 4 ? need : cap * 2;
    if (cap > b->max + 1)
        cap = b->max + 1;
    assert(cap >= need);
    char *p = realloc(b->data, cap);
    if (p == NULL)
        return fail(b);
    b->data = p;
    b->data[b->len] = '\0'; /* a first allocation must be a string already */
    b->cap = cap;
    advise_huge(p, cap);
    return 0;
}

/* Room for extra more bytes now, unless that passes the cap. Returns 0 or -1 (failed). */
int api_buf_reserve(api_buf *b, size_t extra)
{
    if (b->failed)
        return -1;
    if (extra > b->max - b->len)
        return 0;
    return reserve(b, extra);
}

/* Appends len bytes of data. Returns 0, or -1 (failed, freed). */
int api_buf_append(api_buf *b, const void *data, size_t len)
{
    if (reserve(b, len) != 0)
        return -1;
    if (len == 0)
        return 0;
    memcpy(b->data + b->len, data, len);
    b->len += len;
    b->data[b->len] = '\0';
    return 0;
}

/* Appends the C string s. Returns 0, or -1 (failed, freed). */
int api_buf_puts(api_buf *b, const char *s)
{
    return api_buf_append(b, s, strlen(s));
}

/* Appends printf-formatted text. Returns 0, or -1 (failed, freed; also for a format
 * error). */
int api_buf_printf(api_buf *b, const char *fmt, ...)
{
    char small[256];
    va_list ap;
    int rc = -1;
    if (b->failed)
        return -1;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        rc = fail(b);
        goto out;
    }
    if ((size_t)n < sizeof small) {
        rc = api_buf_append(b, small, (size_t)n);
        goto out;
    }
    if (reserve(b, (size_t)n) != 0)
        goto out;
    va_start(ap, fmt);
    int m = vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    if (m != n) {
        rc = fail(b);
        goto out;
    }
    b->len += (size_t)n;
    rc = 0;
out:
    return rc;
}

/* Appends x as api_fmt_double writes it ("null" when not finite). Returns 0 or -1. */
int api_buf_double(api_buf *b, double x)
{
    char tmp[API_FMT_DOUBLE_MAX];
    if (b->failed)
        return -1;
    /* Format in place when there is room (the common case in long arrays). */
    if (b->cap - b->len > API_FMT_DOUBLE_MAX) {
        size_t n = api_fmt_double(x, b->data + b->len);
        if (n > b->max - b->len)
            return fail(b);
        b->len += n;
        return 0;
    }
    size_t n = api_fmt_double(x, tmp);
    return api_buf_append(b, tmp, n);
}

/* Appends [x[0],x[stride],...] (n values). Returns 0 or -1. */
int api_buf_doubles(api_buf *b, const double *x, size_t n, size_t stride)
{
    assert(stride >= 1);
    if (b->failed)
        return -1;
    /* the brackets and the worst case of every number: when that fits under the cap, one
     * reservation and the numbers written straight into the buffer */
    if (n < SIZE_MAX / 64 && API_FMT_DOUBLES_MAX(n) + 2 <= b->max - b->len) {
        if (reserve(b, API_FMT_DOUBLES_MAX(n) + 2) != 0)
            return -1;
        char *p = b->data + b->len;
        *p++ = '[';
        p += api_fmt_doubles(x, n, stride, p);
        *p++ = ']';
        *p = '\0';
        b->len = (size_t)(p - b->data);
        assert(b->len <= b->max && b->len < b->cap);
        return 0;
    }
    /* near the cap: number by number, each checked */
    if (api_buf_append(b, "[", 1) != 0)
        return -1;
    for (size_t i = 0; i < n; i++) {
        if (i > 0 && api_buf_append(b, ",", 1) != 0)
            return -1;
        if (api_buf_double(b, x[i * stride]) != 0)
            return -1;
    }
    return api_buf_append(b, "]", 1);
}

/* Length of the valid UTF-8 sequence at s (1..4), or 0 when it is not valid; *bad gets the
 * length of the maximal invalid subpart to replace (Unicode 15, section 3.9, "U+FFFD
 * substitution of maximal subparts"). s[0] >= 0x80. */
static size_t utf8_sequence(const unsigned char *s, size_t *bad)
{
    unsigned char c = s[0];
    size_t need;
    unsigned char lo = 0x80, hi = 0xbf; /* range of the second byte */
    if (c >= 0xc2 && c <= 0xdf) {
        need = 2;
    } else if (c >= 0xe0 && c <= 0xef) {
        need = 3;
        if (c == 0xe0)
            lo = 0xa0; /* no overlong forms */
        else if (c == 0xed)
            hi = 0x9f; /* no surrogates */
    } else if (c >= 0xf0 && c <= 0xf4) {
        need = 4;
        if (c == 0xf0)
            lo = 0x90;
        else if (c == 0xf4)
            hi = 0x8f; /* nothing above U+10FFFF */
    } else {
        *bad = 1;
        return 0;
    }
    size_t i = 1;
    if (s[1] < lo || s[1] > hi) {
        *bad = 1;
        return 0;
    }
    for (i = 2; i < need; i++) {
        if (s[i] < 0x80 || s[i] > 0xbf) {
            *bad = i;
            return 0;
        }
    }
    return need;
}

/* Appends s as a JSON string literal (RFC 8259 section 7): quote, backslash and control
 * characters escaped, valid UTF-8 as is, each maximal invalid subpart as U+FFFD. Returns 0,
 * or -1 (failed, freed). */
int api_buf_json_string(api_buf *b, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    const unsigned char *p = (const unsigned char *)s;
    const unsigned char *run = p; /* start of bytes not yet copied */
    assert(s != NULL);
    if (api_buf_append(b, "\"", 1) != 0)
        return -1;
    while (*p != '\0') {
        char esc[8];
        size_t esc_len = 0;
        size_t skip = 1;
        if (*p >= 0x80) {
            size_t bad = 0;
            size_t n = utf8_sequence(p, &bad);
            if (n > 0) {
                p += n;
                continue;
            }
            memcpy(esc, "\xef\xbf\xbd", 3);
            esc_len = 3;
            skip = bad;
        } else if (*p == '"' || *p == '\\') {
            esc[0] = '\\';
            esc[1] = (char)*p;
            esc_len = 2;
        } else if (*p < 0x20) {
            const char *shorts = "\b\f\n\r\t";
            const char *letters = "bfnrt";
            const char *hit = strchr(shorts, *p);
            esc[0] = '\\';
            if (hit != NULL) {
                esc[1] = letters[hit - shorts];
                esc_len = 2;
            } else {
                memcpy(esc + 1, "u00", 3);
                esc[4] = hex[*p >> 4];
                esc[5] = hex[*p & 15];
                esc_len = 6;
            }
        } else {
            p++;
            continue;
        }
        if (api_buf_append(b, run, (size_t)(p - run)) != 0 ||
            api_buf_append(b, esc, esc_len) != 0)
            return -1;
        p += skip;
        run = p;
    }
    if (api_buf_append(b, run, (size_t)(p - run)) != 0)
        return -1;
    return api_buf_append(b, "\"", 1);
}

/* Appends s as one CSV field (RFC 4180 section 2, rules 6 and 7): quoted only when it holds
 * a comma, a quote or a line break, each quote inside doubled. Returns 0, or -1 (failed,
 * freed). */
int api_buf_csv_field(api_buf *b, const char *s)
{
    const char *p = s;

    assert(s != NULL);
    if (strpbrk(s, ",\"\r\n") == NULL)
        return api_buf_puts(b, s);
    api_buf_append(b, "\"", 1);
    for (;;) {
        const char *quote = strchr(p, '"');
        if (quote == NULL)
            break;
        /* up to and with the quote, then the quote again */
        api_buf_append(b, p, (size_t)(quote + 1 - p));
        api_buf_append(b, "\"", 1);
        p = quote + 1;
    }
    api_buf_puts(b, p);
    return api_buf_append(b, "\"", 1);
}

/* Hands out the bytes (malloc'd, NUL-terminated; "" when empty) with their length in *len
 * (len may be NULL) and empties the buffer. NULL (and *len 0) when the buffer had failed or
 * no memory is left for the empty string. The caller frees. */
char *api_buf_take(api_buf *b, size_t *len)
{
    char *out = NULL;
    size_t n = 0;
    if (b->failed)
        goto reset;
    if (b->data == NULL) {
        out = malloc(1);
        if (out != NULL)
            out[0] = '\0';
        goto reset;
    }
    out = b->data;
    n = b->len;
    b->data = NULL;
reset:
    api_buf_free(b);
    if (len != NULL)
        *len = n;
    return out;
}
