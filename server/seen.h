/* A forgetful record of the cache keys whose results were recently dropped (neither queued
 * for SQLite nor kept in memory, see the memory cache's admission in docs/ltid.md): when such
 * a key is computed again, its result is kept. A direct-mapped table of 64-bit key
 * fingerprints (srv_key_fingerprint): marking a key overwrites whatever its slot held, so
 * the table forgets the oldest marks under a flood and never grows. A collision of two
 * fingerprints only keeps a result that could have been dropped. Lock-free and thread-safe
 * (relaxed atomics: a mark that another thread misses costs one more computation). */
#ifndef LTI_SERVER_SEEN_H
#define LTI_SERVER_SEEN_H

typedef struct srv_seen srv_seen;

/* A table of 2^log2_slots slots (1 <= log2_slots <= 30), or NULL when out of memory. */
srv_seen *srv_seen_new(unsigned log2_slots);
/* Frees the table. NULL is fine. */
void srv_seen_free(srv_seen *ss);
/* Marks key (at least 16 hex digits). */
void srv_seen_mark(srv_seen *ss, const char *key);
/* 1 when key was marked and its slot has not been marked for another key since, else 0. */
int srv_seen_check(srv_seen *ss, const char *key);

#endif
