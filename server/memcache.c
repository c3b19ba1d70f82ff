/* The sharded in-memory LRU cache of response bodies (server/memcache.h). */
#include "server/memcache.h"

#include <assert.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/util.h"

#define KEY_MAX 64

typedef struct entry entry;
struct entry {
    /* hnext and hash first: a chain walk reads one 16-byte block per entry, never two cache
     * lines (malloc aligns to 16) */
    entry *hnext;            /* hash chain */
    uint64_t hash;           /* hash_key of key: compared before the key, reused on growth */
    entry **hpprev;          /* the link pointing at this entry: unlinking walks no chain */
    entry *prev, *next;      /* LRU list: head is the most recently used */
    srv_body *body;          /* the cache's reference */
    char *ctype;             /* in the entry's allocation, after it */
    size_t charge;
    int64_t tick;
    int touched;
    unsigned klen;
    char key[KEY_MAX + 1];
};

typedef struct shard {
    pthread_mutex_t lock;
    entry **buckets;
    size_t nbuckets;         /* power of two */
    entry *head, *tail;
    size_t bytes, entries, max_bytes;
    srv_cache_touch pending[SRV_MEMCACHE_PENDING];
    size_t npending;
} shard;

struct srv_memcache {
    uint64_t seed;           /* per cache, random: where a key lands cannot be predicted */
    int nshards;
    shard shards[];
};

/* The murmur3 finalizer: a bijection of 64 bits in which every input bit reaches every output
 * bit. */
static uint64_t mix64(uint64_t x)
{
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdull;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ull;
    x ^= x >> 33;
    return x;
}

/* A seeded hash of the key's len bytes, read as 8-byte words in two independent lanes (a
 * 64-character key is 8 multiplies, 4 deep, instead of FNV-1a's 64 in a row). The server's
 * keys are SHA-256 digests of the request, so an attacker chooses them only by grinding
 * requests; with the seed drawn at random for each cache, nobody outside can tell which
 * bucket or shard a key falls in, so grinding cannot build a long chain. */
static uint64_t hash_key(uint64_t seed, const char *key, size_t len)
{
    const uint64_t k = 0x9e3779b97f4a7c15ull;
    uint64_t a = seed, b = seed ^ k;
    size_t i = 0;
    for (; i + 16 <= len; i += 16) {
        uint64_t w0, w1;
        memcpy(&w0, key + i, 8);
        memcpy(&w1, key + i + 8, 8);
        a = (a ^ w0) * k;
        b = (b ^ w1) * k;
        a ^= a >> 29;
        b ^= b >> 29;
    }
    for (; i + 8 <= len; i += 8) {
        uint64_t w;
        memcpy(&w, key + i, 8);
        a = (a ^ w) * k;
        a ^= a >> 29;
    }
    uint64_t tail = 0;
    if (i < len)
        memcpy(&tail, key + i, len - i);
    b = (b ^ tail) * k;
    return mix64(a ^ (b << 32 | b >> 32) ^ (uint64_t)len);
}

srv_memcache *srv_memcache_new(size_t max_bytes, int nshards)
{
    assert(max_bytes >= 1 && nshards >= 1 && nshards <= 64);
    srv_memcache *mc = calloc(1, sizeof *mc + (size_t)nshards * sizeof(shard));
    if (mc == NULL)
        return NULL;
    mc->seed = srv_random_seed((uintptr_t)mc);
    mc->nshards = nshards;
    for (int i = 0; i < nshards; i++) {
        shard *sh = &mc->shards[i];
        sh->nbuckets = 64;
        sh->buckets = calloc(sh->nbuckets, sizeof *sh->buckets);
        sh->max_bytes = max_bytes / (size_t)nshards;
        pthread_mutex_init(&sh->lock, NULL);
        if (sh->buckets == NULL) {
            mc->nshards = i + 1;
            srv_memcache_free(mc);
            return NULL;
        }
    }
    return mc;
}

static void entry_free(entry *e)
{
    srv_body_release(e->body);
    free(e);
}

void srv_memcache_free(srv_memcache *mc)
{
    if (mc == NULL)
        return;
    for (int i = 0; i < mc->nshards; i++) {
        shard *sh = &mc->shards[i];
        entry *e = sh->head;
        while (e != NULL) {
            entry *next = e->next;
            entry_free(e);
            e = next;
        }
        free(sh->buckets);
        pthread_mutex_destroy(&sh->lock);
    }
    free(mc);
}

static shard *shard_of(srv_memcache *mc, uint64_t h)
{
    return &mc->shards[(h >> 56) % (uint64_t)mc->nshards];
}

/* The link that points at key's entry, or at the NULL ending its chain. */
static entry **slot_of(shard *sh, const char *key, size_t klen, uint64_t h)
{
    entry **p = &sh->buckets[h & (sh->nbuckets - 1)];
    while (*p != NULL &&
           ((*p)->hash != h || (*p)->klen != klen || memcmp((*p)->key, key, klen) != 0))
        p = &(*p)->hnext;
    return p;
}

/* Puts e first in the chain that starts at *head. */
static void chain_push(entry **head, entry *e)
{
    e->hnext = *head;
    e->hpprev = head;
    if (*head != NULL)
        (*head)->hpprev = &e->hnext;
    *head = e;
}

static void chain_unlink(entry *e)
{
    assert(*e->hpprev == e);
    *e->hpprev = e->hnext;
    if (e->hnext != NULL)
        e->hnext->hpprev = e->hpprev;
    e->hnext = NULL;
    e->hpprev = NULL;
}

static void lru_unlink(shard *sh, entry *e)
{
    if (e->prev != NULL)
        e->prev->next = e->next;
    else
        sh->head = e->next;
    if (e->next != NULL)
        e->next->prev = e->prev;
    else
        sh->tail = e->prev;
    e->prev = e->next = NULL;
}

static void lru_push_front(shard *sh, entry *e)
{
    e->prev = NULL;
    e->next = sh->head;
    if (sh->head != NULL)
        sh->head->prev = e;
    sh->head = e;
    if (sh->tail == NULL)
        sh->tail = e;
}

/* Keeps the touch of an entry that leaves the cache, if there is room. */
static void keep_touch(shard *sh, const entry *e)
{
    if (!e->touched || sh->npending >= SRV_MEMCACHE_PENDING)
        return;
    srv_cache_touch *t = &sh->pending[sh->npending++];
    memcpy(t->key, e->key, sizeof t->key);
    t->tick = e->tick;
}

/* Unlinks e from its chain and the LRU list and frees it. */
static void remove_entry(shard *sh, entry *e)
{
    chain_unlink(e);
    lru_unlink(sh, e);
    sh->bytes -= e->charge;
    sh->entries--;
    entry_free(e);
}

/* Doubles the table when the chains grow past one entry on average (best effort): a lookup
 * that misses (every new request, in both caches) walks a whole chain of cold entries. */
static void maybe_grow(shard *sh)
{
    if (sh->entries <= sh->nbuckets)
        return;
    size_t n = sh->nbuckets * 2;
    entry **b = calloc(n, sizeof *b);
    if (b == NULL)
        return;
    for (size_t i = 0; i < sh->nbuckets; i++) {
        entry *e = sh->buckets[i];
        while (e != NULL) {
            entry *next = e->hnext;
            chain_push(&b[e->hash & (n - 1)], e);
            e = next;
        }
    }
    free(sh->buckets);
    sh->buckets = b;
    sh->nbuckets = n;
}

/* Under the shard's lock, for a hit on e: copies its content type into ctype, makes it the
 * most recently used and touches it with tick (when nonzero). */
static void hit(shard *sh, entry *e, char *ctype, size_t ctypesz, int64_t tick)
{
    size_t cl = strlen(e->ctype);
    if (cl >= ctypesz)
        cl = ctypesz - 1;
    memcpy(ctype, e->ctype, cl);
    ctype[cl] = '\0';
    if (sh->head != e) {
        lru_unlink(sh, e);
        lru_push_front(sh, e);
    }
    if (tick != 0) {
        e->tick = tick;
        e->touched = 1;
    }
}

int srv_memcache_get(srv_memcache *mc, const char *key, char **body, size_t *len, char *ctype,
                     size_t ctypesz, int64_t tick)
{
    assert(ctypesz >= 1);
    size_t klen = strlen(key);
    if (klen > KEY_MAX)
        return 0;   /* never stored */
    uint64_t h = hash_key(mc->seed, key, klen);
    shard *sh = shard_of(mc, h);
    int rc = 0;
    pthread_mutex_lock(&sh->lock);
    entry *e = *slot_of(sh, key, klen, h);
    if (e == NULL)
        goto unlock;
    /* the copy first, so that running out of memory changes nothing */
    size_t n = e->body->len;
    char *b = malloc(n + 1);
    if (b == NULL) {
        rc = -ENOMEM;
        goto unlock;
    }
    memcpy(b, e->body->bytes, n + 1);
    hit(sh, e, ctype, ctypesz, tick);
    *body = b;
    *len = n;
    rc = 1;
unlock:
    pthread_mutex_unlock(&sh->lock);
    return rc;
}

int srv_memcache_get_ref(srv_memcache *mc, const char *key, srv_body **body, char *ctype,
                         size_t ctypesz, int64_t tick)
{
    assert(ctypesz >= 1);
    size_t klen = strlen(key);
    if (klen > KEY_MAX)
        return 0;
    uint64_t h = hash_key(mc->seed, key, klen);
    shard *sh = shard_of(mc, h);
    pthread_mutex_lock(&sh->lock);
    entry *e = *slot_of(sh, key, klen, h);
    if (e != NULL) {
        hit(sh, e, ctype, ctypesz, tick);
        *body = srv_body_ref(e->body);
    }
    pthread_mutex_unlock(&sh->lock);
    return e != NULL;
}

/* Stores the entry n (made for key, hash h, in shard sh, holding its reference to the body)
 * or, when n is NULL (too large for the shard), only removes the old entry of key. As
 * srv_memcache_put from there on. */
static int put_entry(shard *sh, const char *key, size_t klen, uint64_t h, entry *n)
{
    int rc = 0;
    pthread_mutex_lock(&sh->lock);
    entry *old = *slot_of(sh, key, klen, h);
    if (old != NULL) {
        if (n != NULL) {
            n->touched = old->touched;
            n->tick = old->tick;
        } else {
            keep_touch(sh, old);
        }
        remove_entry(sh, old);
    }
    if (n == NULL) {
        rc = 1;
        goto unlock;
    }
    while (sh->bytes + n->charge > sh->max_bytes && sh->tail != NULL) {
        old = sh->tail;
        keep_touch(sh, old);
        remove_entry(sh, old);
    }
    /* key is in the table no more: the new entry goes first in its chain */
    chain_push(&sh->buckets[h & (sh->nbuckets - 1)], n);
    lru_push_front(sh, n);
    sh->bytes += n->charge;
    sh->entries++;
    maybe_grow(sh);
unlock:
    pthread_mutex_unlock(&sh->lock);
    return rc;
}

/* A new entry for key with content type ctype (cl bytes) charged charge; no body yet. */
static entry *entry_new(const char *key, size_t klen, uint64_t h, const char *ctype, size_t cl,
                        size_t charge)
{
    entry *n = malloc(sizeof *n + cl + 1);
    if (n == NULL)
        return NULL;
    memset(n, 0, sizeof *n);
    memcpy(n->key, key, klen);
    n->key[klen] = '\0';
    n->klen = (unsigned)klen;
    n->hash = h;
    n->charge = charge;
    n->ctype = (char *)(n + 1);
    memcpy(n->ctype, ctype, cl + 1);
    return n;
}

int srv_memcache_put(srv_memcache *mc, const char *key, const char *content_type,
                     const void *body, size_t len)
{
    size_t klen = strlen(key);
    assert(klen <= KEY_MAX);
    uint64_t h = hash_key(mc->seed, key, klen);
    shard *sh = shard_of(mc, h);
    size_t cl = strlen(content_type);
    size_t charge = len + cl + SRV_MEMCACHE_OVERHEAD;
    entry *n = NULL;
    if (charge <= sh->max_bytes) {
        n = entry_new(key, klen, h, content_type, cl, charge);
        if (n == NULL)
            return -ENOMEM;
        n->body = srv_body_copy(body, len);
        if (n->body == NULL) {
            free(n);
            return -ENOMEM;
        }
    }
    return put_entry(sh, key, klen, h, n);
}

int srv_memcache_put_ref(srv_memcache *mc, const char *key, const char *content_type,
                         srv_body *body)
{
    size_t klen = strlen(key);
    assert(klen <= KEY_MAX);
    uint64_t h = hash_key(mc->seed, key, klen);
    shard *sh = shard_of(mc, h);
    size_t cl = strlen(content_type);
    size_t charge = body->len + cl + SRV_MEMCACHE_OVERHEAD;
    entry *n = NULL;
    if (charge <= sh->max_bytes) {
        n = entry_new(key, klen, h, content_type, cl, charge);
        if (n == NULL)
            return -ENOMEM;
        n->body = srv_body_ref(body);
    }
    return put_entry(sh, key, klen, h, n);
}
srv_cache_touch *srv_memcache_take_touches(srv_memcache *mc, size_t *n)
{
    size_t cap = 0, count = 0;
    srv_cache_touch *out = NULL;
    *n = 0;
    for (int i = 0; i < mc->nshards; i++) {
        shard *sh = &mc->shards[i];
        pthread_mutex_lock(&sh->lock);
        size_t want = count + sh->npending;
        for (entry *e = sh->head; e != NULL; e = e->next)
            want += e->touched != 0;
        if (want > cap) {
            size_t ncap = want * 2 + 16;
            srv_cache_touch *grown = realloc(out, ncap * sizeof *out);
            if (grown == NULL) {
                pthread_mutex_unlock(&sh->lock);
                free(out);
                return NULL;
            }
            out = grown;
            cap = ncap;
        }
        if (sh->npending > 0)
            memcpy(out + count, sh->pending, sh->npending * sizeof *out);
        count += sh->npending;
        sh->npending = 0;
        for (entry *e = sh->head; e != NULL; e = e->next) {
            if (!e->touched)
                continue;
            memcpy(out[count].key, e->key, sizeof e->key);
            out[count].tick = e->tick;
            count++;
            e->touched = 0;
        }
        pthread_mutex_unlock(&sh->lock);
    }
    if (count == 0) {
        free(out);
        return NULL;
    }
    *n = count;
    return out;
}

void srv_memcache_stats(srv_memcache *mc, size_t *bytes, size_t *entries)
{
    *bytes = 0;
    *entries = 0;
    for (int i = 0; i < mc->nshards; i++) {
        shard *sh = &mc->shards[i];
        pthread_mutex_lock(&sh->lock);
        *bytes += sh->bytes;
        *entries += sh->entries;
        pthread_mutex_unlock(&sh->lock);
    }
}
