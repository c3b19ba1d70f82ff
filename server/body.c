#include "server/body.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

srv_body *srv_body_copy(const void *bytes, size_t len)
{
    srv_body *b = malloc(sizeof *b + len + 1);
    if (b == NULL)
        return NULL;
    atomic_init(&b->refs, 1);
    b->len = len;
    b->owned = NULL;
    if (len > 0)
        memcpy(b->inline_bytes, bytes, len);
    b->inline_bytes[len] = '\0';
    b->bytes = b->inline_bytes;
    return b;
}

srv_body *srv_body_adopt(char *bytes, size_t len)
{
    assert(bytes != NULL && bytes[len] == '\0');
    srv_body *b = malloc(sizeof *b);
    if (b == NULL)
        return NULL;
    atomic_init(&b->refs, 1);
    b->len = len;
    b->owned = bytes;
    b->bytes = bytes;
    return b;
}

srv_body *srv_body_ref(srv_body *b)
{
    /* relaxed: a new reference is made from one already held, which keeps b alive */
    size_t was = atomic_fetch_add_explicit(&b->refs, 1, memory_order_relaxed);
    assert(was >= 1);
    (void)was;
    return b;
}

void srv_body_release(srv_body *b)
{
    if (b == NULL)
        return;
    /* acq_rel: every holder's reads of the bytes happen before the last release frees them
     * (an acquire fence would do on the last one, but ThreadSanitizer does not model fences;
     * on x86 the locked instruction is the same either way) */
    size_t was = atomic_fetch_sub_explicit(&b->refs, 1, memory_order_acq_rel);
    assert(was >= 1);
    if (was != 1)
        return;
    free(b->owned);
    free(b);
}
