/* An in-memory cache of response bodies in front of SQLite, shared by every thread.
 *
 * Keys are strings of at most 64 characters (the server's are SHA-256 hex digests: api_call_key
 * and the exact-request digest); values are a content type and the exact body bytes, held as
 * a shared srv_body (server/body.h) so that a hit can hand the bytes out without a copy and a
 * put can keep a body the caller already has. Sharded by key: each shard has its own mutex,
 * hash table and LRU list and holds at most max_bytes / nshards bytes, where an entry is
 * charged its body, its content type and SRV_MEMCACHE_OVERHEAD bytes of bookkeeping. A put evicts the shard's least recently used
 * entries until the new one fits.
 *
 * Recency for SQLite: a get given a nonzero tick stores it in the entry and marks the entry
 * touched; srv_memcache_take_touches hands those (key, tick) pairs out, including those of
 * touched entries evicted since, so that the caller can write last-use times to SQLite in one
 * batch instead of one write per hit. */
#ifndef LTI_SERVER_MEMCACHE_H
#define LTI_SERVER_MEMCACHE_H

#include <stddef.h>
#include <stdint.h>

#include "server/body.h"
#include "server/store.h"

#define SRV_MEMCACHE_OVERHEAD 128
/* Touches of evicted entries kept per shard until taken; beyond that they are forgotten. */
#define SRV_MEMCACHE_PENDING 256

typedef struct srv_memcache srv_memcache;

/* A cache of at most max_bytes (>= 1) in nshards (1 .. 64) shards. NULL when out of memory. */
srv_memcache *srv_memcache_new(size_t max_bytes, int nshards);
/* Frees the cache and every entry. NULL is fine. */
void srv_memcache_free(srv_memcache *mc);

/* Looks key up. 1 on a hit: *body is a malloc'd copy (NUL-terminated after *len bytes; the
 * caller frees it) and the content type is copied into ctype (ctypesz >= 1, truncated to
 * fit); the entry becomes the most recently used and, when tick != 0, touched with tick.
 * 0 on a miss (outputs untouched), -ENOMEM when the copy could not be made. */
int srv_memcache_get(srv_memcache *mc, const char *key, char **body, size_t *len, char *ctype,
                     size_t ctypesz, int64_t tick);
/* Stores a copy of (content_type, body) under key, replacing an entry of the same key (which
 * keeps its pending touch), then evicts least recently used entries of the shard until it
 * fits. 0 stored; 1 when the entry alone is larger than a shard (not stored, and an old entry
 * of that key is removed); -ENOMEM (nothing changed). */
int srv_memcache_put(srv_memcache *mc, const char *key, const char *content_type,
                     const void *body, size_t len);
/* srv_memcache_get without the copy: 1 on a hit with *body a new reference to the stored
 * bytes (the caller releases it with srv_body_release; they stay valid until then even when
 * the entry is evicted or replaced meanwhile), the content type and recency as for
 * srv_memcache_get. 0 on a miss (outputs untouched). Cannot fail otherwise. */
int srv_memcache_get_ref(srv_memcache *mc, const char *key, srv_body **body, char *ctype,
                         size_t ctypesz, int64_t tick);
/* srv_memcache_put of body's bytes without a copy: the cache takes its own reference to body
 * when it stores it (the caller keeps its own). Return values and replacement as for
 * srv_memcache_put. */
int srv_memcache_put_ref(srv_memcache *mc, const char *key, const char *content_type,
                         srv_body *body);
/* The touches since the last call, in the order they happened per key (a key may come twice,
 * the later with the later tick): a malloc'd array
 * (caller frees) and its length in *n; NULL with *n = 0 when there are none. Clears them.
 * Out of memory loses them (only recency is lost) and returns NULL. */
srv_cache_touch *srv_memcache_take_touches(srv_memcache *mc, size_t *n);
/* Charged bytes and entries now (a consistent sum per shard, not across shards). */
void srv_memcache_stats(srv_memcache *mc, size_t *bytes, size_t *entries);

#endif
