/* The in-memory set of the cache keys held in SQLite (server/keyset.h): an open-addressing
 * table of key fingerprints. */
#include "server/keyset.h"

#include <assert.h>
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "server/util.h"

/* Open addressing with linear probing, per shard; 0 marks an empty slot (a fingerprint of 0
 * is stored as 1). Deletion shifts the following run back, so there are no tombstones. The
 * load stays at most 1/2. */
#define SHARDS 16
#define MIN_CAP 64

typedef struct shard {
    pthread_mutex_t lock;
    uint64_t *slot;
    size_t cap;      /* a power of two */
    size_t count;
} shard;

struct srv_keyset {
    shard shard[SHARDS];
    uint64_t seed;   /* mixes the slot index so that chosen requests cannot cluster them */
    atomic_int disabled;
};

static int hexval(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return 0;
}

uint64_t srv_key_fingerprint(const char *key)
{
    uint64_t fp = 0;
    for (int i = 0; i < 16 && key[i] != '\0'; i++)
        fp = fp << 4 | (uint64_t)hexval(key[i]);
    return fp != 0 ? fp : 1;
}

static size_t home(const srv_keyset *ks, const shard *sh, uint64_t fp)
{
    uint64_t h = (fp ^ ks->seed) * UINT64_C(0x9e3779b97f4a7c15);
    return (size_t)(h >> 32) & (sh->cap - 1);
}

static shard *shard_of(srv_keyset *ks, uint64_t fp)
{
    return &ks->shard[fp >> 60];
}

srv_keyset *srv_keyset_new(void)
{
    srv_keyset *ks = calloc(1, sizeof *ks);
    if (ks == NULL)
        return NULL;
    for (int i = 0; i < SHARDS; i++)
        pthread_mutex_init(&ks->shard[i].lock, NULL);
    ks->seed = (uint64_t)srv_realtime_us() * UINT64_C(0xbf58476d1ce4e5b9) ^ (uint64_t)(uintptr_t)ks;
    return ks;
}

void srv_keyset_free(srv_keyset *ks)
{
    if (ks == NULL)
        return;
    for (int i = 0; i < SHARDS; i++) {
        pthread_mutex_destroy(&ks->shard[i].lock);
        free(ks->shard[i].slot);
    }
    free(ks);
}

/* Position of fp in sh, or of the empty slot where it would go. */
static size_t probe(const srv_keyset *ks, const shard *sh, uint64_t fp)
{
    size_t i = home(ks, sh, fp);
    while (sh->slot[i] != 0 && sh->slot[i] != fp)
        i = (i + 1) & (sh->cap - 1);
    return i;
}

static int grow(const srv_keyset *ks, shard *sh)
{
    size_t cap = sh->cap != 0 ? sh->cap * 2 : MIN_CAP;
    uint64_t *slot = calloc(cap, sizeof *slot);
    if (slot == NULL)
        return -ENOMEM;
    shard old = *sh;
    sh->slot = slot;
    sh->cap = cap;
    for (size_t i = 0; i < old.cap; i++) {
        if (old.slot[i] != 0)
            sh->slot[probe(ks, sh, old.slot[i])] = old.slot[i];
    }
    free(old.slot);
    return 0;
}

int srv_keyset_add(srv_keyset *ks, const char *key)
{
    uint64_t fp = srv_key_fingerprint(key);
    shard *sh = shard_of(ks, fp);
    int rc = 0;
    pthread_mutex_lock(&sh->lock);
    if ((sh->count + 1) * 2 > sh->cap) {
        rc = grow(ks, sh);
        if (rc != 0)
            goto unlock;
    }
    size_t i = probe(ks, sh, fp);
    if (sh->slot[i] == 0) {
        sh->slot[i] = fp;
        sh->count++;
    }
unlock:
    pthread_mutex_unlock(&sh->lock);
    return rc;
}

void srv_keyset_remove(srv_keyset *ks, const char *key)
{
    uint64_t fp = srv_key_fingerprint(key);
    shard *sh = shard_of(ks, fp);
    pthread_mutex_lock(&sh->lock);
    if (sh->cap == 0)
        goto unlock;
    size_t i = probe(ks, sh, fp);
    if (sh->slot[i] == 0)
        goto unlock;
    /* Backward-shift deletion: move later members of the run into the hole when their home
     * does not lie cyclically within (hole, j]. */
    size_t mask = sh->cap - 1;
    size_t hole = i;
    for (size_t j = (i + 1) & mask; sh->slot[j] != 0; j = (j + 1) & mask) {
        size_t h = home(ks, sh, sh->slot[j]);
        int in_range = hole <= j ? (h > hole && h <= j) : (h > hole || h <= j);
        if (!in_range) {
            sh->slot[hole] = sh->slot[j];
            hole = j;
        }
    }
    sh->slot[hole] = 0;
    sh->count--;
unlock:
    pthread_mutex_unlock(&sh->lock);
}

int srv_keyset_maybe(srv_keyset *ks, const char *key)
{
    if (atomic_load(&ks->disabled))
        return 1;
    uint64_t fp = srv_key_fingerprint(key);
    shard *sh = shard_of(ks, fp);
    pthread_mutex_lock(&sh->lock);
    int found = sh->cap != 0 && sh->slot[probe(ks, sh, fp)] != 0;
    pthread_mutex_unlock(&sh->lock);
    return found;
}

void srv_keyset_disable(srv_keyset *ks)
{
    atomic_store(&ks->disabled, 1);
}

size_t srv_keyset_count(srv_keyset *ks)
{
    size_t n = 0;
    for (int i = 0; i < SHARDS; i++) {
        pthread_mutex_lock(&ks->shard[i].lock);
        n += ks->shard[i].count;
        pthread_mutex_unlock(&ks->shard[i].lock);
    }
    return n;
}
