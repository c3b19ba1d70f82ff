/* The reference-counted reply bodies shared by the memory tier, the replies and the cache
 * writer, and the per-worker homes they return to (server/body.h). */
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
    b->home = NULL;
    b->next = NULL;
    if (len > 0)
        memcpy(b->inline_bytes, bytes, len);
    b->inline_bytes[len] = '\0';
    b->bytes = b->inline_bytes;
    return b;
}

srv_body *srv_body_adopt_at(char *bytes, size_t len, srv_body_home *home)
{
    assert(bytes != NULL && bytes[len] == '\0');
    srv_body *b = malloc(sizeof *b);
    if (b == NULL)
        return NULL;
    atomic_init(&b->refs, 1);
    b->len = len;
    b->owned = bytes;
    b->bytes = bytes;
    b->home = home;
    b->next = NULL;
    return b;
}

srv_body *srv_body_adopt(char *bytes, size_t len)
{
    return srv_body_adopt_at(bytes, len, NULL);
}

void srv_body_home_init(srv_body_home *h, size_t max_bytes)
{
    atomic_init(&h->head, NULL);
    atomic_init(&h->bytes, 0);
    h->max_bytes = max_bytes;
}

static void body_free(srv_body *b)
{
    free(b->owned);
    free(b);
}

/* Pushes b on its home's list, or returns 0 when the home is full. Release order: the
 * owner's acquiring exchange in srv_body_home_drain sees b whole. */
static int send_home(srv_body *b)
{
    srv_body_home *h = b->home;
    size_t cost = b->len + 1;
    if (atomic_load_explicit(&h->bytes, memory_order_relaxed) + cost > h->max_bytes)
        return 0;
    atomic_fetch_add_explicit(&h->bytes, cost, memory_order_relaxed);
    srv_body *head = atomic_load_explicit(&h->head, memory_order_relaxed);
    do {
        b->next = head;
    } while (!atomic_compare_exchange_weak_explicit(&h->head, &head, b, memory_order_release,
                                                    memory_order_relaxed));
    return 1;
}

void srv_body_home_drain(srv_body_home *h)
{
    /* the common case, nothing came back, without a locked instruction */
    if (atomic_load_explicit(&h->head, memory_order_relaxed) == NULL)
        return;
    srv_body *b = atomic_exchange_explicit(&h->head, NULL, memory_order_acquire);
    while (b != NULL) {
        srv_body *next = b->next;
        atomic_fetch_sub_explicit(&h->bytes, b->len + 1, memory_order_relaxed);
        body_free(b);
        b = next;
    }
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
    if (b->home != NULL && send_home(b))
        return;
    body_free(b);
}
