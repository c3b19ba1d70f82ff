/* The set of cache keys held in SQLite, kept in memory so that a request whose key is not
 * there skips the database read (most misses of a busy service are requests never seen).
 *
 * A key is the 64 hex digits of api_call_key; the set holds its first 64 bits. A key the set
 * says is absent is absent from this process's view of the cache (entries written by another
 * process on the same file are found once this one restarts); "maybe present" is confirmed by
 * the read, so a collision costs one read, never a wrong answer. Thread-safe (one mutex per
 * shard). */
#ifndef LTI_SERVER_KEYSET_H
#define LTI_SERVER_KEYSET_H

#include <stddef.h>
#include <stdint.h>

typedef struct srv_keyset srv_keyset;

/* An empty set, or NULL when out of memory. */
srv_keyset *srv_keyset_new(void);
/* Frees the set. NULL is fine. */
void srv_keyset_free(srv_keyset *ks);
/* Adds key (at least 16 hex digits). 0, or -ENOMEM (the set is unchanged: the caller treats
 * the set as unusable, see srv_keyset_disable). */
int srv_keyset_add(srv_keyset *ks, const char *key);
/* Removes key; absent keys are fine. */
void srv_keyset_remove(srv_keyset *ks, const char *key);
/* 1 when key may be in the cache, 0 when it is surely not. A disabled set answers 1. */
int srv_keyset_maybe(srv_keyset *ks, const char *key);
/* From now on every key may be present (after a failed add, the set no longer knows). */
void srv_keyset_disable(srv_keyset *ks);
/* Keys in the set. */
size_t srv_keyset_count(srv_keyset *ks);

/* The 64 bits of key the set keeps: its first 16 hex digits (fewer when it is shorter), never
 * 0 (0 becomes 1). Also the fingerprint of server/seen.h. */
uint64_t srv_key_fingerprint(const char *key);

#endif
