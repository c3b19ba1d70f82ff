/* The forgetful table of recently dropped cache keys (server/seen.h). */
#include "server/seen.h"

#include <assert.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>

#include "server/keyset.h"
#include "server/util.h"

struct srv_seen {
    uint64_t seed;    /* mixes the slot index, so that chosen requests cannot aim at a slot */
    unsigned shift;   /* 64 - log2 of the slots */
    _Atomic uint64_t slot[];   /* 0: empty (fingerprints are never 0) */
};

srv_seen *srv_seen_new(unsigned log2_slots)
{
    assert(log2_slots >= 1 && log2_slots <= 30);
    size_t n = (size_t)1 << log2_slots;
    srv_seen *ss = malloc(sizeof *ss + n * sizeof ss->slot[0]);
    if (ss == NULL)
        return NULL;
    ss->seed = srv_random_seed((uintptr_t)ss);
    ss->shift = 64 - log2_slots;
    for (size_t i = 0; i < n; i++)
        atomic_init(&ss->slot[i], 0);
    return ss;
}

void srv_seen_free(srv_seen *ss)
{
    free(ss);
}

static _Atomic uint64_t *slot_of(srv_seen *ss, uint64_t fp)
{
    uint64_t h = (fp ^ ss->seed) * UINT64_C(0x9e3779b97f4a7c15);
    return &ss->slot[h >> ss->shift];
}

void srv_seen_mark(srv_seen *ss, const char *key)
{
    uint64_t fp = srv_key_fingerprint(key);
    atomic_store_explicit(slot_of(ss, fp), fp, memory_order_relaxed);
}

int srv_seen_check(srv_seen *ss, const char *key)
{
    uint64_t fp = srv_key_fingerprint(key);
    return atomic_load_explicit(slot_of(ss, fp), memory_order_relaxed) == fp;
}
