#include "server/server.h"

#include <assert.h>
#include <errno.h>
#include <jansson.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sched.h>
#if defined(__linux__) && !defined(SCHED_BATCH)
#define SCHED_BATCH 3   /* <linux/sched.h>; glibc declares it only with _GNU_SOURCE */
#endif
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>
#include <zlib.h>

#include "api/api.h"
#include "api/sha256.h"
#include "server/assets.h"
#include "server/body.h"
#include "server/headers.h"
#include "server/keyset.h"
#include "server/listen.h"
#include "server/log.h"
#include "server/memcache.h"
#include "server/metrics.h"
#include "server/pool.h"
#include "server/seen.h"
#include "server/store.h"
#include "server/util.h"

#define CT_JSON "application/json; charset=utf-8"
#define CT_PROBLEM "application/problem+json"
#define CT_HTML "text/html; charset=utf-8"
#define CT_METRICS "text/plain; version=0.0.4; charset=utf-8"

/* Progress of a running job is written to its row at most this often. */
#define PROGRESS_INTERVAL_US 250000
/* A database that could not be opened is tried again this often (by each connection's owner). */
#define DB_RETRY_US 2000000
/* After the grace period, responses still owed get this long to go out. */
#define FINAL_DRAIN_US 3000000
/* Last-use times of hits served from memory are written to SQLite this often. */
#define TOUCH_FLUSH_S 1
/* Bound of the exact-bytes map (request bytes -> canonical key), a fraction of the memory
 * cache's: its entries are small. */
#define ALIAS_SHARE 16
#define MEM_SHARDS 16
/* Results waiting for the cache writer are bounded by --cache-write-queue (bytes); beyond,
 * a result is not stored in SQLite (counted as persist_skipped): answers never wait for it.
 * Such a result is kept in the memory cache when computing it took at least KEEP_COST_US of
 * the worker's CPU time (not the wall clock: a preempted quick analysis stays quick), or
 * when its key was dropped recently (s->dropped); otherwise it is dropped (a repeat computes
 * it again, then keeps it). A result the writer took is kept in memory as well. */
#define KEEP_COST_US 5000
/* At most about this many bytes of released replies wait for their worker to free them
 * (server/body.h); beyond, the releasing thread frees them itself. */
#define HOME_MAX_BYTES ((size_t)8 << 20)
/* 2^DROPPED_LOG2 fingerprints of recently dropped keys (8 bytes each). */
#define DROPPED_LOG2 16
/* The cache writer checkpoints the WAL (outside the write mutex) past this many pages. */
#define WRITER_CHECKPOINT_PAGES 1000
/* At most this many results per write transaction: short, since the writer holds the write
 * lock that job submissions also take, and it rests between transactions to keep within
 * --cache-write-share of one core (so that under a load of distinct requests persisting
 * never takes the CPU the analyses need: the queue fills and results stay in memory). */
#define WRITE_BATCH 16
/* libmicrohttpd's memory per connection: the request line and headers (it grows its read
 * buffer into nearly all of it for them: ~15 KB are served) and the reply headers. Bodies
 * never go there (read incrementally; a 4 MB body takes no longer than with 32 KiB). MHD
 * starts the read buffer at half of it and clears the used part between requests: half its
 * default of 32 KiB gave ~4 % more distinct small requests a second (4 alternating pairs,
 * 43.7k -> 45.6k req/s) for less memset and cache. */
#define CONN_MEMORY (16 * 1024)
/* GET /metrics waits at most this long for the writes already answered to land. */
#define METRICS_WAIT_US 500000


/* One worker's own state. job_id and cancel are read by DELETE on an HTTP thread: job_id under
 * srv->running_lock, cancel atomically. store is used by that worker only. */
typedef struct worker_state {
    srv_store *store;    /* NULL while the database cannot be opened */
    int64_t next_open_us; /* when to try opening store again */
    char job_id[33];     /* "" when the worker runs no job */
    atomic_int cancel;   /* set by DELETE for the job in job_id */
    int64_t cpu_mark_us; /* this thread's CPU clock at the end of its last analysis; 0: none */
} worker_state;

/* A result answered as a miss, waiting for the cache writer: a reference to the bytes the
 * reply and the memory cache share. */
typedef struct pending_put {
    struct pending_put *next;
    char key[65];
    char ctype[64];
    size_t len;
    srv_body *body;
} pending_put;

struct srv_server {
    const srv_config *cfg;
    api_limits limits;
    struct MHD_Daemon *mhd;
    srv_listener *listener;  /* accepts, and hands connections to mhd (server/listen.h) */
    int port;
    srv_pool *pool;          /* synchronous analyses and job submissions */
    srv_pool *job_pool;      /* job runs: apart, so long jobs never starve the others */
    srv_metrics *metrics;
    /* In front of SQLite (both NULL when --cache-mem-bytes is 0): mem maps canonical keys to
     * the stored bytes, alias maps a digest of the exact request (analysis, format, body
     * bytes) to the canonical key, so that a repeated identical body is answered from
     * memory on the HTTP thread without being parsed. The canonical key stays the truth. */
    srv_memcache *mem;
    srv_memcache *alias;
    /* The keys stored in SQLite as far as this process knows (srv_keyset.h). */
    srv_keyset *keys;
    /* Keys whose results were recently dropped (srv_seen.h): computed again, they are kept. */
    srv_seen *dropped;
    worker_state *workers;   /* nworkers for pool, then njob_workers for job_pool */
    srv_body_home *homes;    /* per worker of pool: its replies come back to it to be freed */
    int nworkers, njob_workers;   /* workers[] also holds the cache writer's state, last */
    pthread_mutex_t running_lock;   /* guards workers[i].job_id */

    /* The HTTP threads' shared connection (job reads, DELETE, metrics, readiness). */
    pthread_mutex_t front_lock;     /* guards front and front_next_open_us */
    srv_store *front;
    int64_t front_next_open_us;
    char started_at[32];            /* RFC 3339, when this process started */

    /* Database health: db_failed when it could not be opened at all; the two clocks tell
     * whether the last write succeeded. reason under reason_lock. */
    atomic_int db_failed;
    atomic_llong last_db_ok_us, last_db_fail_us;
    pthread_mutex_t reason_lock;
    char reason[256];

    atomic_int draining;     /* SIGTERM: new requests get 503 */
    atomic_int hard_stop;    /* grace is over: computations are cancelled */
    atomic_int inflight;     /* requests between first call and completion */
    int stopped;

    /* The cache writer: results of misses are in memory at once and written to SQLite in
     * batches (one transaction each) by this thread, off the workers' path. */
    pthread_t writer;
    int writer_started;
    pthread_mutex_t wq_lock;        /* guards the fields below */
    pthread_cond_t wq_work, wq_idle, wq_stopped;   /* wq_stopped: stop or flush wanted */
    pending_put *wq_head, *wq_tail;
    size_t wq_bytes;
    int wq_busy, wq_stop;
    int wq_flush;                   /* callers of wait_writes waiting: the writer does not rest */

    /* Housekeeping (job expiry). */
    pthread_t housekeeper;
    int housekeeper_started;
    pthread_mutex_t hk_lock;
    pthread_cond_t hk_cond;
    int hk_stop;             /* under hk_lock */
};

/* One HTTP request, from the first call of the access handler to the completion callback.
 * Owned by the HTTP thread, except between srv_pool_submit and the release store of `ready`,
 * when the worker owns the reply fields (the connection is suspended meanwhile). */
typedef struct request {
    srv_task task;
    srv_server *srv;
    struct MHD_Connection *mc;
    srv_route route;
    const char *analysis;    /* static name, for analysis routes */
    int64_t start_us;
    char method[16];
    char path[256];

    /* the body, read incrementally */
    char *body;
    size_t len, cap;
    int too_big;

    /* request headers, decoded at the first call */
    api_format fmt;
    int gzip_ok;
    srv_cache_mode cache;
    char *if_none_match;
    const char *cors_origin;  /* the Origin to echo, or NULL */

    char exact[65];           /* digest of analysis, format and body bytes; "" if none */
    int checked;              /* first_call ran */
    int responded;
    atomic_int ready;         /* the worker filled the reply (release) */

    /* the reply */
    int status;
    const char *ctype;
    char ctype_buf[64];       /* a content type read back from the cache */
    char *rbody;              /* malloc'd and handed to MHD, or the bytes of rshared */
    srv_body *rshared;        /* a reference to shared bytes (the memory cache's), or NULL */
    size_t rlen;
    int gzipped;
    int vary;                 /* Vary: Accept, Accept-Encoding */
    int close;                /* Connection: close */
    char etag[68];
    const char *xcache;
    char location[64];
    int retry_after;
    const char *allow;
    const char *csp;          /* Content-Security-Policy: set for the web page's files */
    int www_auth;
    int preflight;
} request;

typedef struct job_task {
    srv_task task;
    srv_server *srv;
    char id[33];
} job_task;

/* Number of worker_state: the workers, the job workers and the cache writer. */
static int nstates(const srv_server *s)
{
    return s->nworkers + s->njob_workers + 1;
}

/* ---- database health ---- */

static void db_note(srv_server *s, int ok, const char *what, const char *msg)
{
    if (ok) {
        atomic_store(&s->last_db_ok_us, srv_monotonic_us());
        return;
    }
    atomic_store(&s->last_db_fail_us, srv_monotonic_us());
    srv_metrics_db_error(s->metrics);
    pthread_mutex_lock(&s->reason_lock);
    snprintf(s->reason, sizeof s->reason, "%s: %s", what, msg ? msg : "database error");
    pthread_mutex_unlock(&s->reason_lock);
    srv_log(SRV_LOG_WARN, "database %s failed: %s", what, msg ? msg : "?");
}

/* 1 if the database is unusable now; reason copied into buf. */
static int db_degraded(srv_server *s, char *buf, size_t bufsz)
{
    int bad = atomic_load(&s->db_failed) || atomic_load(&s->last_db_fail_us) > atomic_load(&s->last_db_ok_us);
    if (bad && buf != NULL) {
        pthread_mutex_lock(&s->reason_lock);
        snprintf(buf, bufsz, "%s", s->reason);
        pthread_mutex_unlock(&s->reason_lock);
    }
    return bad;
}

/* ---- small helpers ---- */

static char *dup_str(const char *s)
{
    size_t n = strlen(s);
    char *d = malloc(n + 1);
    if (d != NULL)
        memcpy(d, s, n + 1);
    return d;
}

/* Compresses in as a gzip member. 0, or -1 (out of memory / zlib failure). */
static int gzip_bytes(const char *in, size_t len, char **out, size_t *outlen)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return -1;
    uLong bound = deflateBound(&z, (uLong)len);
    char *buf = malloc(bound + 1);
    int rc = -1;
    if (buf == NULL)
        goto end;
    z.next_in = (Bytef *)(uintptr_t)in;
    z.avail_in = (uInt)len;
    z.next_out = (Bytef *)buf;
    z.avail_out = (uInt)bound;
    if (deflate(&z, Z_FINISH) != Z_STREAM_END) {
        free(buf);
        goto end;
    }
    *out = buf;
    *outlen = z.total_out;
    rc = 0;
end:
    deflateEnd(&z);
    return rc;
}

/* The Origin to echo if --cors-origin allows it, else NULL. */
static const char *cors_match(const srv_config *cfg, const char *origin)
{
    if (cfg->cors_origin == NULL)
        return NULL;
    if (strcmp(cfg->cors_origin, "*") == 0)
        return "*";
    if (origin == NULL || !srv_list_has(cfg->cors_origin, origin, 1))
        return NULL;
    return origin;
}

/* ---- replies ---- */

/* Drops rq's reply body, whether its own or a shared reference. */
static void reply_drop(request *rq)
{
    if (rq->rshared != NULL)
        srv_body_release(rq->rshared);
    else
        free(rq->rbody);
    rq->rshared = NULL;
    rq->rbody = NULL;
}

/* Sets the reply; rq takes body over (malloc'd, or NULL for none). */
static void reply_set(request *rq, int status, const char *ctype, char *body, size_t len)
{
    reply_drop(rq);
    rq->status = status;
    rq->ctype = ctype;
    rq->rbody = body;
    rq->rlen = len;
}

/* Sets the reply to shared bytes; rq takes the reference b over. */
static void reply_set_shared(request *rq, int status, const char *ctype, srv_body *b)
{
    reply_set(rq, status, ctype, NULL, 0);
    rq->rshared = b;
    rq->rbody = (char *)(uintptr_t)b->bytes;   /* never written through: MHD only reads it */
    rq->rlen = b->len;
}

/* Turns rq's own body into a shared one (in place, no copy) and returns it (still rq's
 * reference), or NULL when rq has no body or memory ran out (the body stays rq's own). The
 * last release hands it to home, the calling worker's, to be freed there. */
static srv_body *reply_share(request *rq, srv_body_home *home)
{
    if (rq->rshared == NULL && rq->rbody != NULL)
        rq->rshared = srv_body_adopt_at(rq->rbody, rq->rlen, home);
    return rq->rshared;
}

static void reply_take(request *rq, api_reply *r)
{
    reply_set(rq, r->status, r->content_type, r->body, r->len);
    r->body = NULL;
    r->len = 0;
}

/* A problem+json reply; falls back to a fixed body when out of memory. */
static void reply_problem(request *rq, int status, const char *title, const char *detail)
{
    api_reply r = {0};
    if (api_problem_reply(status, title, detail, NULL, NULL, &r) == 0) {
        reply_take(rq, &r);
        rq->status = status;
        return;
    }
    reply_set(rq, status, CT_PROBLEM, NULL, 0);
}

static void add_header(struct MHD_Response *resp, const char *name, const char *value)
{
    MHD_add_response_header(resp, name, value);
}

/* MHD's free callback of a response made from shared bytes: drops its reference. */
static void release_shared(void *cls)
{
    srv_body_release(cls);
}

/* Sends rq's reply with every header it asks for. */
static enum MHD_Result send_reply(request *rq)
{
    srv_server *s = rq->srv;
    char *body = rq->rbody;
    srv_body *shared = rq->rshared;
    size_t len = rq->rlen;
    rq->rbody = NULL;
    rq->rshared = NULL;
    struct MHD_Response *resp;
    if (shared != NULL)
        resp = MHD_create_response_from_buffer_with_free_callback_cls(len, body, release_shared,
                                                                      shared);
    else if (body != NULL)
        resp = MHD_create_response_from_buffer(len, body, MHD_RESPMEM_MUST_FREE);
    else
        resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    if (resp == NULL) {
        /* (MHD calls no free callback for a response it could not make) */
        if (shared != NULL)
            srv_body_release(shared);
        else
            free(body);
        return MHD_NO;
    }
    if (rq->ctype != NULL && rq->status != 304 && rq->status != 204)
        add_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, rq->ctype);
    if (rq->gzipped)
        add_header(resp, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
    if (rq->vary)
        add_header(resp, MHD_HTTP_HEADER_VARY, "Accept, Accept-Encoding");
    if (rq->etag[0] != '\0')
        add_header(resp, MHD_HTTP_HEADER_ETAG, rq->etag);
    if (rq->xcache != NULL)
        add_header(resp, "X-Cache", rq->xcache);
    if (rq->location[0] != '\0')
        add_header(resp, MHD_HTTP_HEADER_LOCATION, rq->location);
    if (rq->retry_after > 0) {
        char ra[16];
        snprintf(ra, sizeof ra, "%d", rq->retry_after);
        add_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, ra);
    }
    if (rq->allow != NULL)
        add_header(resp, MHD_HTTP_HEADER_ALLOW, rq->allow);
    if (rq->www_auth)
        add_header(resp, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"ltid\"");
    if (rq->csp != NULL) {
        add_header(resp, "Content-Security-Policy", rq->csp);
        add_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    }
    if (rq->close)
        add_header(resp, MHD_HTTP_HEADER_CONNECTION, "close");
    if (rq->status >= 400)
        add_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    /* no content sniffing of any answer; a page is never framed and sends no referrer on */
    add_header(resp, "X-Content-Type-Options", "nosniff");
    if (rq->ctype != NULL && strncmp(rq->ctype, "text/html", 9) == 0) {
        if (rq->csp == NULL)   /* the API list served when the page is not built in */
            add_header(resp, "Content-Security-Policy", SRV_ASSET_CSP);
        add_header(resp, "X-Frame-Options", "DENY");
        add_header(resp, "Referrer-Policy", "no-referrer");
    }
    if (rq->cors_origin != NULL) {
        add_header(resp, "Access-Control-Allow-Origin", rq->cors_origin);
        if (strcmp(rq->cors_origin, "*") != 0)
            add_header(resp, MHD_HTTP_HEADER_VARY, "Origin");
        add_header(resp, "Access-Control-Expose-Headers",
                   "ETag, X-Cache, Location, Retry-After, Content-Encoding");
        if (rq->preflight) {
            add_header(resp, "Access-Control-Allow-Methods", rq->allow ? rq->allow : "GET");
            add_header(resp, "Access-Control-Allow-Headers",
                       "Content-Type, Authorization, Accept, If-None-Match, Cache-Control");
            add_header(resp, "Access-Control-Max-Age", "600");
        }
    }
    (void)s;
    rq->rlen = len;   /* kept for the access log */
    enum MHD_Result ret = MHD_queue_response(rq->mc, (unsigned)rq->status, resp);
    MHD_destroy_response(resp);
    rq->responded = 1;
    return ret;
}

static enum MHD_Result respond_problem(request *rq, int status, const char *title,
                                       const char *detail)
{
    reply_problem(rq, status, title, detail);
    return send_reply(rq);
}

static enum MHD_Result respond_json_static(request *rq, int status, const char *json)
{
    char *b = dup_str(json);
    if (b == NULL)
        return MHD_NO;
    reply_set(rq, status, CT_JSON, b, strlen(b));
    return send_reply(rq);
}

/* ---- connections ---- */

static void key_evicted(const char *key, void *user)
{
    srv_server *s = user;
    srv_keyset_remove(s->keys, key);
}

/* Notes keys just committed to SQLite in the key set. */
static void keys_stored(srv_server *s, const char *key)
{
    if (srv_keyset_add(s->keys, key) != 0)
        srv_keyset_disable(s->keys);   /* the set no longer knows: every key is looked up */
}

/* srv_store_open, with evictions reported to the key set. */
static int open_store(srv_server *s, srv_store **st, char *err, size_t errsz)
{
    int rc = srv_store_open(s->cfg->db, st, err, errsz);
    if (rc == 0)
        srv_store_on_evict(*st, key_evicted, s);
    return rc;
}

static int load_key(const char *key, void *user)
{
    return srv_keyset_add(user, key);
}

/* The worker's own connection, opened again when the database was unavailable and the retry
 * time has come. Called only on the worker that owns ws. */
static srv_store *worker_store(srv_server *s, worker_state *ws)
{
    if (ws->store != NULL)
        return ws->store;
    int64_t now = srv_monotonic_us();
    if (now < ws->next_open_us)
        return NULL;
    ws->next_open_us = now + DB_RETRY_US;
    char err[256];
    if (open_store(s, &ws->store, err, sizeof err) != 0)
        ws->store = NULL;
    return ws->store;
}

static void requeue_one(const char *id, void *user);

/* Locks front_lock and returns the shared connection (NULL when the database is unavailable),
 * trying to open it again when it was not available and the retry time has come. On
 * recovery, queues the jobs waiting in the database. The caller unlocks front_lock. */
static srv_store *front_acquire(srv_server *s)
{
    pthread_mutex_lock(&s->front_lock);
    if (s->front != NULL)
        return s->front;
    int64_t now = srv_monotonic_us();
    if (now < s->front_next_open_us || atomic_load(&s->hard_stop))
        return NULL;
    s->front_next_open_us = now + DB_RETRY_US;
    char err[256];
    if (open_store(s, &s->front, err, sizeof err) != 0) {
        s->front = NULL;
        pthread_mutex_lock(&s->reason_lock);
        snprintf(s->reason, sizeof s->reason, "%.200s", err);
        pthread_mutex_unlock(&s->reason_lock);
        return NULL;
    }
    /* Running rows claimed before this process started belong to a dead one; those claimed
     * since are running here and stay as they are. */
    int count = 0;
    srv_job_requeue(s->front, s->started_at, requeue_one, s, &count);
    atomic_store(&s->db_failed, 0);
    db_note(s, 1, NULL, NULL);
    srv_log(SRV_LOG_INFO, "database available again (%d jobs queued)", count);
    return s->front;
}

/* ---- the worker side of an analysis ---- */

typedef struct run_ctl {
    srv_server *srv;
    int64_t deadline_us;
    int timed_out, stopped, cancelled;
    /* jobs only */
    worker_state *ws;
    const char *job_id;
    int64_t last_write_us;
} run_ctl;

static int poll_run(void *user, double progress)
{
    run_ctl *c = user;
    if (atomic_load(&c->srv->hard_stop)) {
        c->stopped = 1;
        return 1;
    }
    if (c->ws != NULL && atomic_load(&c->ws->cancel)) {
        c->cancelled = 1;
        return 1;
    }
    int64_t now = srv_monotonic_us();
    if (now > c->deadline_us) {
        c->timed_out = 1;
        return 1;
    }
    if (c->job_id != NULL && c->ws->store != NULL &&
        now - c->last_write_us >= PROGRESS_INTERVAL_US) {
        c->last_write_us = now;
        srv_job_progress(c->ws->store, c->job_id, progress);
    }
    return 0;
}

/* ---- the memory cache ---- */

/* Bodies up to this size are looked up by their exact bytes on the HTTP thread. */
#define EXACT_MAX_BODY 65536

/* Fills rq->exact: SHA-256 over the analysis name, the format and the body bytes, each part
 * ended by a NUL so that no two different requests share the text hashed. */
static void exact_digest(request *rq)
{
    api_sha256 h;
    uint8_t d[32];
    static const char hex[] = "0123456789abcdef";
    char fmt = (char)('0' + (int)rq->fmt);
    api_sha256_init(&h);
    api_sha256_update(&h, rq->analysis, strlen(rq->analysis) + 1);
    api_sha256_update(&h, &fmt, 1);
    api_sha256_update(&h, "", 1);
    api_sha256_update(&h, rq->body, rq->len);
    api_sha256_final(&h, d);
    for (int i = 0; i < 32; i++) {
        rq->exact[2 * i] = hex[d[i] >> 4];
        rq->exact[2 * i + 1] = hex[d[i] & 15];
    }
    rq->exact[64] = '\0';
}

/* Remembers that rq's exact bytes have the canonical key `key` (best effort). */
static void remember_exact(srv_server *s, request *rq, const char *key)
{
    if (s->alias != NULL && rq->exact[0] != '\0')
        srv_memcache_put(s->alias, rq->exact, "", key, 64);
}

/* Puts a stored reply into the memory cache (a reference to body, which may be NULL when
 * it could not be shared: then nothing), with rq's exact bytes pointing at it. */
static void remember_reply(srv_server *s, request *rq, const char *key, const char *ctype,
                           srv_body *body)
{
    if (s->mem == NULL || body == NULL)
        return;
    if (srv_memcache_put_ref(s->mem, key, ctype, body) == 0)
        remember_exact(s, rq, key);
}

/* On the HTTP thread, before any worker: a request whose exact bytes were seen before and
 * whose reply is in memory is answered from there (a lookup, never an analysis): 304 when
 * If-None-Match names its ETag, else the stored bytes with X-Cache: hit, exactly as the
 * worker would answer. Returns 1 with the reply in rq, or 0 (rq unchanged but for exact)
 * to go through a worker. Replies to be compressed go through a worker too. */
static int answer_from_memory(srv_server *s, request *rq)
{
    if (s->alias == NULL || rq->route == SRV_ROUTE_JOBS || rq->cache == SRV_CACHE_NONE ||
        rq->len > EXACT_MAX_BODY || atomic_load(&s->db_failed))
        return 0;
    exact_digest(rq);
    if (rq->cache != SRV_CACHE_USE)
        return 0;
    char key[65], ct[8];
    char *kb = NULL;
    size_t kl = 0;
    if (srv_memcache_get(s->alias, rq->exact, &kb, &kl, ct, sizeof ct, 0) != 1)
        return 0;
    int ok = kl == 64;
    if (ok)
        memcpy(key, kb, 65);
    free(kb);
    if (!ok)
        return 0;
    char etag[68];
    snprintf(etag, sizeof etag, "\"%s\"", key);
    if (rq->if_none_match != NULL && srv_etag_matches(rq->if_none_match, etag)) {
        memcpy(rq->etag, etag, sizeof etag);
        rq->vary = 1;
        reply_set(rq, 304, NULL, NULL, 0);
        return 1;
    }
    if (rq->gzip_ok)
        return 0;
    srv_body *body = NULL;
    if (srv_memcache_get_ref(s->mem, key, &body, rq->ctype_buf, sizeof rq->ctype_buf,
                             srv_cache_tick()) != 1)
        return 0;
    memcpy(rq->etag, etag, sizeof etag);
    rq->vary = 1;
    reply_set_shared(rq, 200, rq->ctype_buf, body);
    rq->xcache = "hit";
    srv_metrics_cache(s->metrics, SRV_CACHE_HIT, 1);
    return 1;
}

/* Writes the last-use times of the hits served from memory to SQLite, in one transaction.
 * A failure loses only recency, as a failed touch of srv_cache_get does. */
static void flush_touches(srv_server *s)
{
    if (s->mem == NULL)
        return;
    size_t n = 0;
    srv_cache_touch *t = srv_memcache_take_touches(s->mem, &n);
    if (t == NULL)
        return;
    srv_store *st = front_acquire(s);
    if (st != NULL && srv_cache_touch_many(st, t, n) != 0)
        srv_log(SRV_LOG_DEBUG, "cache last-use write failed: %s", srv_store_errmsg(st));
    pthread_mutex_unlock(&s->front_lock);
    free(t);
}

/* Queues a reference to a result (body; NULL when it could not be shared) for the cache
 * writer. The queue's bound counts the bytes of every result not yet in SQLite, shared or
 * not. 0, or -1 when the queue is full, stopping or out of memory, or body is NULL (the
 * result then goes unpersisted). */
static int queue_put(srv_server *s, const char *key, const char *ctype, srv_body *body)
{
    if (body == NULL)
        return -1;
    size_t len = body->len;
    pthread_mutex_lock(&s->wq_lock);
    int room = !s->wq_stop && s->wq_bytes + len <= s->cfg->cache_write_queue;
    pthread_mutex_unlock(&s->wq_lock);
    if (!room)
        return -1;   /* checked again below: only to spare the allocation */
    pending_put *p = malloc(sizeof *p);
    if (p == NULL)
        return -1;
    p->next = NULL;
    snprintf(p->key, sizeof p->key, "%s", key);
    snprintf(p->ctype, sizeof p->ctype, "%s", ctype);
    p->len = len;
    p->body = srv_body_ref(body);
    pthread_mutex_lock(&s->wq_lock);
    int ok = !s->wq_stop && s->wq_bytes + len <= s->cfg->cache_write_queue;
    if (ok) {
        if (s->wq_tail != NULL)
            s->wq_tail->next = p;
        else
            s->wq_head = p;
        s->wq_tail = p;
        s->wq_bytes += len;
        pthread_cond_signal(&s->wq_work);
    }
    pthread_mutex_unlock(&s->wq_lock);
    if (!ok) {
        srv_body_release(p->body);
        free(p);
    }
    return ok ? 0 : -1;
}

static srv_store *worker_store(srv_server *s, worker_state *ws);

/* Writes a list of results in transactions of at most WRITE_BATCH, frees the list. */
static void write_pending(srv_server *s, pending_put *list)
{
    worker_state *ws = &s->workers[nstates(s) - 1];
    srv_cache_item items[WRITE_BATCH];
    while (list != NULL) {
        pending_put *first = list;
        size_t n = 0;
        for (; list != NULL && n < WRITE_BATCH; list = list->next)
            items[n++] = (srv_cache_item){.key = list->key, .content_type = list->ctype,
                                          .body = list->body->bytes, .len = list->len};
        srv_store *st = worker_store(s, ws);
        int evicted = 0;
        int rc = st != NULL ? srv_cache_put_many(st, items, n, s->cfg->cache_max_bytes,
                                                 &evicted) : SRV_STORE_EIO;
        if (rc != 0) {
            if (st != NULL)
                db_note(s, 0, "cache write", srv_store_errmsg(st));
            srv_metrics_cache(s->metrics, SRV_CACHE_STORE_ERROR, (int64_t)n);
        } else {
            db_note(s, 1, NULL, NULL);
            srv_metrics_cache(s->metrics, SRV_CACHE_PERSISTED, (int64_t)n);
            for (size_t i = 0; i < n; i++)
                keys_stored(s, items[i].key);
            if (evicted > 0)
                srv_metrics_cache(s->metrics, SRV_CACHE_EVICTION, evicted);
            srv_store_checkpoint(st, WRITER_CHECKPOINT_PAGES);
        }
        while (first != list) {
            pending_put *next = first->next;
            srv_body_release(first->body);
            free(first);
            first = next;
        }
    }
}

/* The CLOCK_REALTIME time us microseconds from now, for pthread_cond_timedwait. */
static struct timespec realtime_after(int64_t us)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    int64_t ns = t.tv_nsec + (us % 1000000) * 1000;
    t.tv_sec += (time_t)(us / 1000000 + ns / 1000000000);
    t.tv_nsec = (long)(ns % 1000000000);
    return t;
}

static int64_t thread_cpu_us(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0)
        return 0;
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* After a batch that took used_us of CPU, rests so that the writer's share of one core stays
 * at most cache_write_share percent while analyses run or wait; when none does, the CPU is
 * free and it goes on at once (so at a light load everything is written without delay).
 * Returns at once when stopping. Called under wq_lock. */
static void writer_rest(srv_server *s, int64_t used_us)
{
    int share = s->cfg->cache_write_share;
    if (share >= 100 || used_us <= 0)
        return;
    if (s->wq_flush > 0 || (srv_pool_busy(s->pool) == 0 && srv_pool_depth(s->pool) == 0))
        return;
    int64_t rest_us = used_us * (100 - share) / share;
    struct timespec until = realtime_after(rest_us);
    while (!s->wq_stop && s->wq_flush == 0 &&
           pthread_cond_timedwait(&s->wq_stopped, &s->wq_lock, &until) == 0) {
    }
}

static void *writer_main(void *arg)
{
    srv_server *s = arg;
    pthread_mutex_lock(&s->wq_lock);
    for (;;) {
        while (s->wq_head == NULL && !s->wq_stop)
            pthread_cond_wait(&s->wq_work, &s->wq_lock);
        if (s->wq_head == NULL)
            break;   /* stopping and drained */
        /* One transaction's worth from the head; what it holds keeps its room in the queue
         * until it is written, so that the bound covers every result not yet in SQLite. */
        pending_put *list = s->wq_head, *last = list;
        size_t n = 1, bytes = list->len;
        while (n < WRITE_BATCH && last->next != NULL) {
            last = last->next;
            bytes += last->len;
            n++;
        }
        s->wq_head = last->next;
        if (s->wq_head == NULL)
            s->wq_tail = NULL;
        last->next = NULL;
        s->wq_busy = 1;
        pthread_mutex_unlock(&s->wq_lock);
        int64_t cpu0 = thread_cpu_us();
        write_pending(s, list);
        int64_t used = thread_cpu_us() - cpu0;
        pthread_mutex_lock(&s->wq_lock);
        s->wq_bytes -= bytes;
        s->wq_busy = 0;
        pthread_cond_broadcast(&s->wq_idle);
        writer_rest(s, used);
    }
    pthread_mutex_unlock(&s->wq_lock);
    return NULL;
}

/* Waits (at most max_us) until the results queued so far are written. */
static void wait_writes(srv_server *s, int64_t max_us)
{
    struct timespec until = realtime_after(max_us);
    pthread_mutex_lock(&s->wq_lock);
    s->wq_flush++;   /* someone waits: no rest until the queue is written */
    pthread_cond_broadcast(&s->wq_stopped);
    while ((s->wq_head != NULL || s->wq_busy) &&
           pthread_cond_timedwait(&s->wq_idle, &s->wq_lock, &until) == 0) {
    }
    s->wq_flush--;
    pthread_mutex_unlock(&s->wq_lock);
}

static void finish_request(request *rq)
{
    atomic_store_explicit(&rq->ready, 1, memory_order_release);
    MHD_resume_connection(rq->mc);   /* rq belongs to the HTTP thread again */
}

static void run_analysis(srv_task *task, int worker)
{
    request *rq = (request *)task;
    srv_server *s = rq->srv;
    worker_state *ws = &s->workers[worker];
    srv_body_home *home = &s->homes[worker];
    api_call *call = NULL;
    api_reply r = {0};
    rq->vary = 1;
    srv_body_home_drain(home);   /* the replies released since this worker's last task */

    if (atomic_load(&s->hard_stop)) {
        reply_problem(rq, 503, "Shutting down", "The service is stopping; try again shortly.");
        rq->retry_after = 2;
        goto done;
    }
    if (api_prepare(rq->analysis, rq->body, rq->len, &s->limits, &call, &r) != 0) {
        reply_take(rq, &r);
        goto done;
    }
    char key[65];
    int keyed = api_call_key(call, rq->fmt, key) == 0;
    if (keyed)
        snprintf(rq->etag, sizeof rq->etag, "\"%s\"", key);
    if (keyed && rq->if_none_match != NULL && srv_etag_matches(rq->if_none_match, rq->etag)) {
        reply_set(rq, 304, NULL, NULL, 0);
        goto free_call;
    }

    srv_store *wst = worker_store(s, ws);
    srv_store *st = rq->cache == SRV_CACHE_NONE || !keyed ? NULL : wst;
    rq->xcache = "bypass";
    if (st != NULL && rq->cache == SRV_CACHE_USE) {
        char *body = NULL, *ctype = NULL;
        size_t len = 0;
        srv_body *shared = NULL;
        if (s->mem != NULL && srv_memcache_get_ref(s->mem, key, &shared, rq->ctype_buf,
                                                   sizeof rq->ctype_buf, srv_cache_tick()) == 1) {
            reply_set_shared(rq, 200, rq->ctype_buf, shared);
            rq->xcache = "hit";
            srv_metrics_cache(s->metrics, SRV_CACHE_HIT, 1);
            remember_exact(s, rq, key);
            goto compress;
        }
        /* most misses are keys never stored: the key set spares them the read */
        int hit = srv_keyset_maybe(s->keys, key) ? srv_cache_get(st, key, &body, &len, &ctype)
                                                 : 0;
        if (hit == 1) {
            /* (a read proves nothing about writes: the health clocks stay as they are) */
            /* the content type stored with the bytes, so a hit answers as the miss did */
            snprintf(rq->ctype_buf, sizeof rq->ctype_buf, "%s", ctype);
            free(ctype);
            reply_set(rq, 200, rq->ctype_buf, body, len);
            remember_reply(s, rq, key, rq->ctype_buf, reply_share(rq, home));
            rq->xcache = "hit";
            srv_metrics_cache(s->metrics, SRV_CACHE_HIT, 1);
            goto compress;
        }
        if (hit < 0) {
            srv_metrics_cache(s->metrics, SRV_CACHE_STORE_ERROR, 1);
            st = NULL;   /* answer uncached */
        }
    } else if (st == NULL) {
        srv_metrics_cache(s->metrics, SRV_CACHE_BYPASS, 1);
    }

    /* The analysis's CPU time matters only to the memory cache's admission below. The
     * thread's CPU clock (a system call) is read once per analysis, at its end: the reading
     * at the end of this worker's previous analysis stands for the start (a waiting worker's
     * clock stands still). The cost then also counts what the worker did in between (this
     * request's parsing and lookups, the previous one's bookkeeping, hits it answered):
     * microseconds against KEEP_COST_US, and counting too much only keeps a result. */
    int timed = s->mem != NULL && s->writer_started;
    if (timed && ws->cpu_mark_us == 0)
        ws->cpu_mark_us = thread_cpu_us();
    run_ctl c = {.srv = s,
                 .deadline_us = srv_monotonic_us() + (int64_t)s->cfg->request_timeout_s * 1000000};
    core_ctl ctl = {.poll = poll_run, .user = &c};
    api_run(call, rq->fmt, &ctl, &r);
    int64_t cost_us = 0;
    if (timed) {
        int64_t now_us = thread_cpu_us();
        cost_us = now_us - ws->cpu_mark_us;
        ws->cpu_mark_us = now_us;
    }
    if (c.stopped || c.timed_out) {
        api_reply_free(&r);
        if (c.stopped)
            reply_problem(rq, 503, "Shutting down", "The service stopped before the analysis "
                          "finished; try again shortly.");
        else
            reply_problem(rq, 503, "Analysis too long", "The analysis ran past the request "
                          "timeout; submit it as a job (POST /v1/jobs) instead.");
        rq->retry_after = 2;
        rq->etag[0] = '\0';
        rq->xcache = NULL;
        goto free_call;
    }
    int ok = r.status == 200;
    const char *ctype = r.content_type;
    reply_take(rq, &r);
    if (!ok) {
        rq->etag[0] = '\0';
        rq->xcache = NULL;
        goto free_call;
    }
    /* With the memory cache, the result is there at once and SQLite gets it from the cache
     * writer, batched, when the writer keeps up (else it stays in memory only); while the
     * database is degraded, workers write themselves so that a failing write still answers
     * bypass. */
    if (st != NULL && s->writer_started && s->mem != NULL &&
        (uint64_t)rq->rlen <= s->cfg->cache_max_bytes && !db_degraded(s, NULL, 0)) {
        /* the reply, the memory cache and the writer's queue share the one result */
        srv_body *shared = reply_share(rq, home);
        int keep = 1;
        if (queue_put(s, key, ctype, shared) != 0) {
            srv_metrics_cache(s->metrics, SRV_CACHE_PERSIST_SKIPPED, 1);
            /* The writer is behind: keeping every such result would churn the memory cache
             * with results asked for once (a flood of distinct requests), which costs more
             * than computing a quick one again. */
            keep = cost_us >= KEEP_COST_US || srv_seen_check(s->dropped, key);
            if (!keep) {
                srv_seen_mark(s->dropped, key);
                srv_metrics_cache(s->metrics, SRV_CACHE_DROPPED, 1);
            }
        }
        if (keep)
            remember_reply(s, rq, key, ctype, shared);
        rq->xcache = "miss";
        srv_metrics_cache(s->metrics, SRV_CACHE_MISS, 1);
    } else if (st != NULL) {
        int evicted = 0;
        int rc = srv_cache_put(st, key, ctype, rq->rbody, rq->rlen, s->cfg->cache_max_bytes,
                               &evicted);
        if (rc < 0) {
            db_note(s, 0, "cache write", srv_store_errmsg(st));
            srv_metrics_cache(s->metrics, SRV_CACHE_STORE_ERROR, 1);
            srv_metrics_cache(s->metrics, SRV_CACHE_BYPASS, 1);
        } else {
            db_note(s, 1, NULL, NULL);
            if (rc == 0) {
                keys_stored(s, key);
                remember_reply(s, rq, key, ctype, reply_share(rq, home));
                srv_metrics_cache(s->metrics, SRV_CACHE_PERSISTED, 1);
            }
            rq->xcache = "miss";
            srv_metrics_cache(s->metrics, SRV_CACHE_MISS, 1);
            if (evicted > 0)
                srv_metrics_cache(s->metrics, SRV_CACHE_EVICTION, evicted);
        }
    } else if (rq->cache != SRV_CACHE_NONE && wst != NULL) {
        /* the lookup failed: counted above */
        srv_metrics_cache(s->metrics, SRV_CACHE_BYPASS, 1);
    }
compress:
    if (rq->gzip_ok && rq->rlen > 0) {
        char *gz = NULL;
        size_t gzlen = 0;
        if (gzip_bytes(rq->rbody, rq->rlen, &gz, &gzlen) == 0) {
            reply_set(rq, rq->status, rq->ctype, gz, gzlen);
            rq->gzipped = 1;
        }
    }
free_call:
    api_call_free(call);
done:
    api_reply_free(&r);
    finish_request(rq);
}

static void drop_request(srv_task *task)
{
    request *rq = (request *)task;
    reply_problem(rq, 503, "Shutting down", "The service is stopping; try again shortly.");
    rq->retry_after = 2;
    rq->close = 1;
    finish_request(rq);
}

/* ---- jobs ---- */

/* The job as API.md shows it. The stored result / problem are spliced in as they are, so the
 * numbers keep their exact text. Returns a malloc'd string or NULL. */
static char *job_json(const srv_job *job, size_t *len)
{
    char *out = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&out, &n);
    if (f == NULL)
        return NULL;
    char progress[32];
    double p = job->progress;
    snprintf(progress, sizeof progress, "%.3f", p < 0 ? 0 : p > 1 ? 1 : p);
    /* trim trailing zeros: "0.250" -> "0.25", "1.000" -> "1" */
    size_t pl = strlen(progress);
    while (pl > 1 && progress[pl - 1] == '0')
        progress[--pl] = '\0';
    if (pl > 1 && progress[pl - 1] == '.')
        progress[--pl] = '\0';
    fprintf(f, "{\"id\":\"%s\",\"analysis\":\"%s\",\"status\":\"%s\",\"progress\":%s,"
               "\"created_at\":\"%s\"",
            job->id, job->analysis, srv_job_status_name(job->status), progress,
            job->created_at);
    if (job->started_at[0] != '\0')
        fprintf(f, ",\"started_at\":\"%s\"", job->started_at);
    else
        fputs(",\"started_at\":null", f);
    if (job->finished_at[0] != '\0')
        fprintf(f, ",\"finished_at\":\"%s\"", job->finished_at);
    else
        fputs(",\"finished_at\":null", f);
    if (job->status == SRV_JOB_SUCCEEDED && job->result != NULL)
        fprintf(f, ",\"result\":%s", job->result);
    if (job->status == SRV_JOB_FAILED && job->problem != NULL)
        fprintf(f, ",\"error\":%s", job->problem);
    fputs("}", f);
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(out);
        return NULL;
    }
    *len = n;
    return out;
}

/* A problem whose error paths are made relative to the whole job request ("/request" ...). */
static void prefix_problem_paths(api_reply *r, const char *prefix)
{
    json_error_t jerr;
    json_t *root = json_loadb(r->body, r->len, 0, &jerr);
    if (root == NULL)
        return;
    json_t *errors = json_object_get(root, "errors");
    size_t i;
    json_t *item;
    json_array_foreach(errors, i, item) {
        const char *path = json_string_value(json_object_get(item, "path"));
        if (path == NULL)
            continue;
        size_t n = strlen(prefix) + strlen(path) + 1;
        char *np = malloc(n);
        if (np == NULL)
            continue;
        snprintf(np, n, "%s%s", prefix, path);
        json_object_set_new(item, "path", json_string(np));
        free(np);
    }
    char *text = json_dumps(root, JSON_COMPACT | JSON_PRESERVE_ORDER);
    json_decref(root);
    if (text == NULL)
        return;
    free(r->body);
    r->body = text;
    r->len = strlen(text);
}

static void run_job(srv_task *task, int worker);

static void drop_job(srv_task *task)
{
    free(task);   /* the row stays queued: the next start runs it */
}

/* Queues a run of a stored job, ignoring the queue bound (the job is already accepted). */
static int queue_job(srv_server *s, const char *id)
{
    job_task *jt = calloc(1, sizeof *jt);
    if (jt == NULL)
        return -ENOMEM;
    jt->task.run = run_job;
    jt->task.drop = drop_job;
    jt->srv = s;
    snprintf(jt->id, sizeof jt->id, "%s", id);
    int rc = srv_pool_submit(s->job_pool, &jt->task, 1);
    if (rc != 0)
        free(jt);
    return rc;
}

static void submit_job(srv_task *task, int worker)
{
    request *rq = (request *)task;
    srv_server *s = rq->srv;
    worker_state *ws = &s->workers[worker];
    api_call *call = NULL;
    api_reply r = {0};
    json_t *root = NULL;
    char *request_text = NULL;

    json_error_t jerr;
    /* numbers as the api reads them: an integer past 2^63 is a number like any other */
    root = json_loadb(rq->body, rq->len, JSON_REJECT_DUPLICATES | JSON_DECODE_INT_AS_REAL,
                      &jerr);
    if (root == NULL) {
        char detail[256];
        snprintf(detail, sizeof detail, "Malformed JSON at line %d, column %d: %s", jerr.line,
                 jerr.column, jerr.text);
        reply_problem(rq, 400, "Malformed JSON", detail);
        goto done;
    }
    const char *analysis = json_string_value(json_object_get(root, "analysis"));
    json_t *req = json_object_get(root, "request");
    const char *bad_path = NULL, *bad_msg = NULL;
    const char *key;
    json_t *val;
    json_object_foreach(root, key, val) {
        if (strcmp(key, "analysis") != 0 && strcmp(key, "request") != 0) {
            bad_path = "";
            bad_msg = "unknown field: a job is {\"analysis\", \"request\"}";
        }
    }
    if (!json_is_object(root)) {
        bad_path = "";
        bad_msg = "a job is an object {\"analysis\", \"request\"}";
    } else if (analysis == NULL) {
        bad_path = "/analysis";
        bad_msg = "required: the name of an analysis, e.g. \"lsim\"";
    } else if (!api_analysis_exists(analysis)) {
        bad_path = "/analysis";
        bad_msg = "unknown analysis";
    } else if (!json_is_object(req)) {
        bad_path = "/request";
        bad_msg = "required: the request object of the analysis";
    }
    if (bad_path != NULL) {
        if (api_problem_reply(422, "Invalid job", "The job request is not valid.", bad_path,
                              bad_msg, &r) == 0)
            reply_take(rq, &r);
        else
            reply_problem(rq, 500, "Out of memory", "Out of memory.");
        goto done;
    }
    request_text = json_dumps(req, JSON_COMPACT);
    if (request_text == NULL) {
        reply_problem(rq, 500, "Out of memory", "Out of memory.");
        goto done;
    }
    if (api_prepare(analysis, request_text, strlen(request_text), &s->limits, &call, &r) != 0) {
        prefix_problem_paths(&r, "/request");
        reply_take(rq, &r);
        goto done;
    }
    if (worker_store(s, ws) == NULL) {
        reply_problem(rq, 503, "Database unavailable", "Jobs need the database, which cannot "
                      "be used now; synchronous analyses still work.");
        rq->retry_after = 30;
        goto done;
    }
    char id[33], now[32];
    if (srv_random_hex(16, id) != 0) {
        reply_problem(rq, 500, "No randomness", "The kernel gave no random bytes for a job id.");
        goto done;
    }
    srv_rfc3339_now(now);
    if (srv_job_insert(ws->store, id, api_call_analysis(call), api_call_canonical(call), now) !=
        0) {
        db_note(s, 0, "job insert", srv_store_errmsg(ws->store));
        reply_problem(rq, 503, "Database unavailable", "The job could not be stored.");
        rq->retry_after = 30;
        goto done;
    }
    db_note(s, 1, NULL, NULL);
    queue_job(s, id);   /* a failure here (stopping) leaves it queued for the next start */
    srv_job job = {.status = SRV_JOB_QUEUED, .progress = 0};
    snprintf(job.id, sizeof job.id, "%s", id);
    snprintf(job.created_at, sizeof job.created_at, "%s", now);
    job.analysis = (char *)api_call_analysis(call);
    size_t len = 0;
    char *body = job_json(&job, &len);
    if (body == NULL) {
        reply_problem(rq, 500, "Out of memory", "Out of memory.");
        goto done;
    }
    reply_set(rq, 202, CT_JSON, body, len);
    snprintf(rq->location, sizeof rq->location, "/v1/jobs/%s", id);
done:
    api_call_free(call);
    api_reply_free(&r);
    free(request_text);
    json_decref(root);
    finish_request(rq);
}

static void run_job(srv_task *task, int worker)
{
    job_task *jt = (job_task *)task;
    srv_server *s = jt->srv;
    worker_state *ws = &s->workers[s->nworkers + worker];
    srv_job job = {0};
    api_call *call = NULL;
    api_reply r = {0};
    char now[32];

    if (worker_store(s, ws) == NULL || atomic_load(&s->hard_stop))
        goto free_task;   /* the row stays queued: the next start (or recovery) runs it */
    int claimed = srv_job_start(ws->store, jt->id, srv_rfc3339_now(now));
    if (claimed < 0)
        db_note(s, 0, "job start", srv_store_errmsg(ws->store));
    if (claimed != 1)
        goto free_task;
    if (srv_job_get(ws->store, jt->id, &job) != 1)
        goto free_task;

    pthread_mutex_lock(&s->running_lock);
    snprintf(ws->job_id, sizeof ws->job_id, "%s", jt->id);
    atomic_store(&ws->cancel, 0);
    pthread_mutex_unlock(&s->running_lock);

    run_ctl c = {.srv = s,
                 .deadline_us = srv_monotonic_us() + (int64_t)s->cfg->job_timeout_s * 1000000,
                 .ws = ws, .job_id = jt->id, .last_write_us = srv_monotonic_us()};
    core_ctl ctl = {.poll = poll_run, .user = &c};
    srv_job_status status = SRV_JOB_FAILED;
    const char *result = NULL, *problem = NULL;
    char *cached = NULL, *cached_ct = NULL;
    char key[65] = "";
    if (api_prepare(job.analysis, job.request, strlen(job.request), &s->limits, &call, &r) != 0) {
        problem = r.body;
        goto finish;
    }
    int keyed = api_call_key(call, API_FORMAT_JSON, key) == 0;
    size_t clen = 0;
    if (keyed && srv_cache_get(ws->store, key, &cached, &clen, &cached_ct) == 1) {
        srv_metrics_cache(s->metrics, SRV_CACHE_HIT, 1);
        status = SRV_JOB_SUCCEEDED;
        result = cached;
        goto finish;
    }
    api_run(call, API_FORMAT_JSON, &ctl, &r);
    if (c.stopped)
        goto unregister;   /* left running: the next start queues it again */
    if (c.cancelled)
        goto unregister;   /* DELETE already wrote the row */
    if (c.timed_out) {
        api_reply_free(&r);
        char detail[160];
        snprintf(detail, sizeof detail, "The job ran longer than the job timeout (%d s).",
                 s->cfg->job_timeout_s);
        api_problem_reply(504, "Job timed out", detail, NULL, NULL, &r);
        problem = r.body;
        goto finish;
    }
    if (r.status == 200) {
        status = SRV_JOB_SUCCEEDED;
        result = r.body;
        int ev = 0;
        if (keyed && srv_cache_put(ws->store, key, r.content_type, r.body, r.len,
                                   s->cfg->cache_max_bytes, &ev) == 0) {
            keys_stored(s, key);
            srv_metrics_cache(s->metrics, SRV_CACHE_PERSISTED, 1);
            if (ev > 0)
                srv_metrics_cache(s->metrics, SRV_CACHE_EVICTION, ev);
        }
    } else {
        problem = r.body;
    }
finish:
    if (srv_job_finish(ws->store, jt->id, status, result, problem, srv_rfc3339_now(now)) < 0)
        db_note(s, 0, "job finish", srv_store_errmsg(ws->store));
    else
        db_note(s, 1, NULL, NULL);
unregister:
    pthread_mutex_lock(&s->running_lock);
    ws->job_id[0] = '\0';
    pthread_mutex_unlock(&s->running_lock);
    free(cached);
    free(cached_ct);
    api_call_free(call);
    api_reply_free(&r);
    srv_job_clear(&job);
free_task:
    free(jt);
}

/* ---- HTTP-thread handlers ---- */

static int valid_job_id(const char *id)
{
    size_t n = strlen(id);
    if (n != 32)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!((id[i] >= '0' && id[i] <= '9') || (id[i] >= 'a' && id[i] <= 'f')))
            return 0;
    return 1;
}

/* 1 if the finished job is past --job-ttl. */
static int job_expired(const srv_server *s, const srv_job *job)
{
    if (job->finished_at[0] == '\0')
        return 0;
    char cutoff[32];
    srv_rfc3339(srv_realtime_us() - (int64_t)s->cfg->job_ttl_s * 1000000, cutoff);
    return strcmp(job->finished_at, cutoff) < 0;
}

static enum MHD_Result handle_job(request *rq, const char *id, int is_delete)
{
    srv_server *s = rq->srv;
    srv_job job;
    char now[32];
    int rc;
    srv_job_status was = SRV_JOB_QUEUED;
    if (front_acquire(s) == NULL) {
        pthread_mutex_unlock(&s->front_lock);
        rq->retry_after = 30;
        return respond_problem(rq, 503, "Database unavailable",
                               "Jobs need the database, which cannot be used now.");
    }
    if (is_delete) {
        rc = srv_job_cancel(s->front, id, srv_rfc3339_now(now), &was);
        if (rc == 1 && was == SRV_JOB_RUNNING) {
            pthread_mutex_lock(&s->running_lock);
            for (int i = 0; i < nstates(s); i++)
                if (strcmp(s->workers[i].job_id, id) == 0)
                    atomic_store(&s->workers[i].cancel, 1);
            pthread_mutex_unlock(&s->running_lock);
        }
    } else {
        rc = 1;
    }
    int got = rc >= 0 ? srv_job_get(s->front, id, &job) : rc;
    if (got < 0 && got != -ENOENT)
        db_note(s, 0, "job read", srv_store_errmsg(s->front));
    pthread_mutex_unlock(&s->front_lock);

    if (got == -ENOENT || got == 0)
        return respond_problem(rq, 404, "No such job", "There is no job with this id (it may "
                               "have expired).");
    if (got < 0)
        return respond_problem(rq, 503, "Database unavailable", "The job could not be read.");
    if (job_expired(s, &job)) {
        srv_job_clear(&job);
        return respond_problem(rq, 404, "No such job", "There is no job with this id (it may "
                               "have expired).");
    }
    if (is_delete && rc == 0) {
        char detail[128];
        snprintf(detail, sizeof detail, "The job already finished (%s); nothing to cancel.",
                 srv_job_status_name(job.status));
        srv_job_clear(&job);
        return respond_problem(rq, 409, "Job already finished", detail);
    }
    size_t len = 0;
    char *body = job_json(&job, &len);
    srv_job_clear(&job);
    if (body == NULL)
        return respond_problem(rq, 500, "Out of memory", "Out of memory.");
    reply_set(rq, 200, CT_JSON, body, len);
    return send_reply(rq);
}

static enum MHD_Result handle_readyz(request *rq)
{
    srv_server *s = rq->srv;
    char reason[256] = "";
    int bad;
    int ping_failed = 0;
    srv_store *front = front_acquire(s);
    if (front == NULL) {
        bad = 1;
        pthread_mutex_lock(&s->reason_lock);
        snprintf(reason, sizeof reason, "%s", s->reason[0] ? s->reason : "database unavailable");
        pthread_mutex_unlock(&s->reason_lock);
    } else if (srv_store_ping(front) != 0) {
        bad = ping_failed = 1;
        snprintf(reason, sizeof reason, "database read failed: %.200s", srv_store_errmsg(front));
    } else {
        bad = db_degraded(s, reason, sizeof reason);
    }
    pthread_mutex_unlock(&s->front_lock);
    if (ping_failed)
        db_note(s, 0, "readiness read", reason);
    json_t *o = bad ? json_pack("{s:s, s:s}", "status", "degraded", "reason", reason)
                    : json_pack("{s:s, s:i, s:i}", "status", "ready", "workers", s->nworkers,
                                "job_workers", s->njob_workers);
    char *text = o ? json_dumps(o, JSON_COMPACT | JSON_PRESERVE_ORDER) : NULL;
    json_decref(o);
    if (text == NULL)
        return MHD_NO;
    reply_set(rq, bad ? 503 : 200, CT_JSON, text, strlen(text));
    return send_reply(rq);
}

static enum MHD_Result handle_metrics(request *rq)
{
    srv_server *s = rq->srv;
    srv_gauges g = {.queue_depth = (int64_t)srv_pool_depth(s->pool),
                    .workers_busy = (int64_t)srv_pool_busy(s->pool),
                    .workers = s->nworkers,
                    .job_queue_depth = (int64_t)srv_pool_depth(s->job_pool),
                    .job_workers_busy = (int64_t)srv_pool_busy(s->job_pool),
                    .job_workers = s->njob_workers,
                    .inflight = atomic_load(&s->inflight),
                    .cache_bytes = -1, .cache_entries = -1,
                    .jobs = {-1, -1, -1, -1, -1}};
    wait_writes(s, METRICS_WAIT_US);   /* the cache totals include what was answered */
    srv_store *front = front_acquire(s);
    if (front != NULL) {
        if (srv_cache_stats(front, &g.cache_bytes, &g.cache_entries) != 0)
            g.cache_bytes = g.cache_entries = -1;
        if (srv_job_counts(front, g.jobs) != 0)
            g.jobs[0] = -1;
    }
    pthread_mutex_unlock(&s->front_lock);
    g.degraded = front == NULL || db_degraded(s, NULL, 0);
    char *out = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&out, &n);
    if (f == NULL)
        return MHD_NO;
    int rc = srv_metrics_render(s->metrics, &g, f);
    fclose(f);
    if (rc != 0) {
        free(out);
        return respond_problem(rq, 500, "Out of memory", "Out of memory.");
    }
    reply_set(rq, 200, CT_METRICS, out, n);
    return send_reply(rq);
}

/* One of the web page's files (server/assets.h): the bytes embedded at build time, under the
 * page's Content-Security-Policy, revalidated through their ETag. */
static enum MHD_Result handle_asset(request *rq, const struct srv_asset *a)
{
    const char *inm = MHD_lookup_connection_value(rq->mc, MHD_HEADER_KIND,
                                                  MHD_HTTP_HEADER_IF_NONE_MATCH);
    snprintf(rq->etag, sizeof rq->etag, "%s", a->etag);
    rq->csp = SRV_ASSET_CSP;
    if (inm != NULL && srv_etag_matches(inm, rq->etag)) {
        reply_set(rq, 304, a->content_type, NULL, 0);
        return send_reply(rq);
    }
    char *body = malloc(a->len > 0 ? a->len : 1);
    if (body == NULL)
        return respond_problem(rq, 500, "Out of memory", "Out of memory.");
    memcpy(body, a->data, a->len);
    reply_set(rq, 200, a->content_type, body, a->len);
    return send_reply(rq);
}

/* The web page at / and its files at /assets/...; a daemon built without the page
 * (-DLTI_WEB=OFF) lists the API at / instead. */
static enum MHD_Result handle_index(request *rq, const char *url)
{
    const struct srv_asset *a = srv_asset_find(url);
    if (a != NULL)
        return handle_asset(rq, a);
    char *out = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&out, &n);
    if (f == NULL)
        return MHD_NO;
    fputs("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
          "<title>ltid</title></head><body>\n<h1>ltid</h1>\n"
          "<p>Linear-system analyses over HTTP. The contract: "
          "<a href=\"/openapi.json\">/openapi.json</a>.</p>\n<h2>Analyses</h2>\n<ul>\n",
          f);
    const char *const *names = api_analysis_names();
    for (int i = 0; names[i] != NULL; i++)
        fprintf(f, "<li><code>POST /v1/%s</code></li>\n", names[i]);
    fputs("</ul>\n<h2>Jobs</h2>\n<ul><li><code>POST /v1/jobs</code></li>"
          "<li><code>GET /v1/jobs/{id}</code></li><li><code>DELETE /v1/jobs/{id}</code></li>"
          "</ul>\n<h2>Operations</h2>\n<ul><li><a href=\"/healthz\">/healthz</a></li>"
          "<li><a href=\"/readyz\">/readyz</a></li><li><a href=\"/metrics\">/metrics</a></li>"
          "</ul>\n</body></html>\n",
          f);
    fclose(f);
    if (out == NULL)
        return MHD_NO;
    reply_set(rq, 200, CT_HTML, out, n);
    return send_reply(rq);
}

static const char *header(struct MHD_Connection *mc, const char *name)
{
    return MHD_lookup_connection_value(mc, MHD_HEADER_KIND, name);
}

/* Routes the path; *allow gets the methods the route takes, *analysis the analysis name. */
static srv_route route_of(const char *url, const char **allow, const char **analysis,
                          const char **job_id)
{
    *analysis = NULL;
    *job_id = NULL;
    *allow = "GET, HEAD";
    if (strcmp(url, "/") == 0 || srv_asset_find(url) != NULL)
        return SRV_ROUTE_INDEX;
    if (strcmp(url, "/healthz") == 0)
        return SRV_ROUTE_HEALTHZ;
    if (strcmp(url, "/readyz") == 0)
        return SRV_ROUTE_READYZ;
    if (strcmp(url, "/metrics") == 0)
        return SRV_ROUTE_METRICS;
    if (strcmp(url, "/openapi.json") == 0)
        return SRV_ROUTE_OPENAPI;
    if (strncmp(url, "/v1/", 4) != 0)
        return SRV_ROUTE_OTHER;
    const char *rest = url + 4;
    if (strcmp(rest, "jobs") == 0) {
        *allow = "POST";
        return SRV_ROUTE_JOBS;
    }
    if (strncmp(rest, "jobs/", 5) == 0 && valid_job_id(rest + 5)) {
        *allow = "GET, HEAD, DELETE";
        *job_id = rest + 5;
        return SRV_ROUTE_JOB;
    }
    const char *const *names = api_analysis_names();
    for (int i = 0; names[i] != NULL && i < 16; i++) {
        if (strcmp(rest, names[i]) == 0) {
            *allow = "POST";
            *analysis = names[i];
            return (srv_route)(SRV_ROUTE_ANALYSIS + i);
        }
    }
    return SRV_ROUTE_OTHER;
}

static int method_allowed(const char *allow, const char *method)
{
    return srv_list_has(allow, method, 1);
}

static int authorized(const srv_server *s, struct MHD_Connection *mc)
{
    const char *token = s->cfg->api_token;
    if (token == NULL)
        return 1;
    const char *auth = header(mc, MHD_HTTP_HEADER_AUTHORIZATION);
    if (auth == NULL || strncasecmp(auth, "Bearer ", 7) != 0)
        return 0;
    const char *given = auth + 7;
    while (*given == ' ')
        given++;
    return srv_consttime_equal(given, strlen(given), token, strlen(token));
}

/* The HTTP threads run under SCHED_BATCH (Linux): a thread woken by a worker's resume then
 * does not preempt a worker in the middle of an analysis; it runs when a core frees up or at
 * the scheduler's next tick (the policy changes only wake-up preemption, not the fair share).
 * Measured with wrk on distinct 200-point bode requests: ~12% more requests a second and ~10%
 * less CPU per request (fewer involuntary context switches), the same p99, and the same p99
 * of cache hits while long lsim requests keep both workers busy. Set once per thread, on its
 * first request (libmicrohttpd 0.9.75 has no thread-start hook). Best effort. */
static void http_thread_policy(void)
{
#ifdef SCHED_BATCH
    static _Thread_local int set;
    if (set)
        return;
    set = 1;
    struct sched_param sp = {0};
    if (pthread_setschedparam(pthread_self(), SCHED_BATCH, &sp) != 0)
        srv_log(SRV_LOG_DEBUG, "HTTP thread: SCHED_BATCH refused; left as it was");
#endif
}

static enum MHD_Result first_call(srv_server *s, request *rq, const char *url,
                                  const char *method)
{
    http_thread_policy();
    struct MHD_Connection *mc = rq->mc;
    const char *allow, *analysis, *job_id;
    rq->route = route_of(url, &allow, &analysis, &job_id);
    rq->analysis = analysis;
    rq->cors_origin = cors_match(s->cfg, header(mc, "Origin"));

    if (atomic_load(&s->draining)) {
        rq->close = 1;
        rq->retry_after = 2;
        return respond_problem(rq, 503, "Shutting down", "The service is stopping; try "
                               "again shortly.");
    }
    if (rq->route == SRV_ROUTE_OTHER)
        return respond_problem(rq, 404, "Not found", "No such resource; see /openapi.json.");
    if (strcmp(method, "OPTIONS") == 0) {
        rq->allow = rq->route == SRV_ROUTE_JOB ? "GET, HEAD, DELETE, OPTIONS"
                    : strcmp(allow, "POST") == 0 ? "POST, OPTIONS" : "GET, HEAD, OPTIONS";
        rq->preflight = 1;
        reply_set(rq, 204, NULL, NULL, 0);
        return send_reply(rq);
    }
    if (!method_allowed(allow, method)) {
        rq->allow = allow;
        char detail[128];
        snprintf(detail, sizeof detail, "%s takes %s.", url, allow);
        return respond_problem(rq, 405, "Method not allowed", detail);
    }
    int v1 = strncmp(url, "/v1/", 4) == 0;
    if (v1 && !authorized(s, mc)) {
        rq->www_auth = 1;
        return respond_problem(rq, 401, "Unauthorized", "This service needs "
                               "Authorization: Bearer <token>.");
    }
    switch (rq->route) {
    case SRV_ROUTE_INDEX:
        return handle_index(rq, url);
    case SRV_ROUTE_HEALTHZ:
        return respond_json_static(rq, 200, "{\"status\":\"ok\"}");
    case SRV_ROUTE_READYZ:
        return handle_readyz(rq);
    case SRV_ROUTE_METRICS:
        return handle_metrics(rq);
    case SRV_ROUTE_OPENAPI:
        return respond_json_static(rq, 200, api_openapi_json());
    case SRV_ROUTE_JOB:
        return handle_job(rq, job_id, strcmp(method, "DELETE") == 0);
    default:
        break;
    }
    /* POST of an analysis or a job: check the headers now, read the body next. */
    if (!srv_is_json_content_type(header(mc, MHD_HTTP_HEADER_CONTENT_TYPE)))
        return respond_problem(rq, 415, "Unsupported media type",
                               "Send the request as Content-Type: application/json.");
    int fmt = srv_accept_format(header(mc, MHD_HTTP_HEADER_ACCEPT));
    if (fmt < 0 || (fmt == API_FORMAT_CSV && rq->route == SRV_ROUTE_JOBS))
        return respond_problem(rq, 406, "Not acceptable",
                               "Responses are application/json or, for analyses, text/csv.");
    rq->fmt = (api_format)fmt;
    const char *cl = header(mc, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl != NULL) {
        unsigned long long n = strtoull(cl, NULL, 10);
        if (n > s->cfg->max_body) {
            char detail[128];
            snprintf(detail, sizeof detail, "The body (%llu bytes) is over the limit of %zu "
                     "bytes.", n, s->cfg->max_body);
            rq->close = 1;
            return respond_problem(rq, 413, "Request too large", detail);
        }
        if (n > 0) {
            rq->body = malloc((size_t)n + 1);
            if (rq->body == NULL)
                return respond_problem(rq, 503, "Out of memory", "Try again later.");
            rq->cap = (size_t)n + 1;
        }
    }
    int no_db = 0;
    if (rq->route == SRV_ROUTE_JOBS) {
        no_db = front_acquire(s) == NULL;
        pthread_mutex_unlock(&s->front_lock);
    }
    if (no_db) {
        rq->retry_after = 30;
        return respond_problem(rq, 503, "Database unavailable", "Jobs need the database, "
                               "which cannot be used now; synchronous analyses still work.");
    }
    const char *ae = header(mc, MHD_HTTP_HEADER_ACCEPT_ENCODING);
    rq->gzip_ok = ae != NULL && srv_accepts_gzip(ae);
    rq->cache = srv_cache_control(header(mc, MHD_HTTP_HEADER_CACHE_CONTROL),
                                    header(mc, MHD_HTTP_HEADER_PRAGMA));
    const char *inm = header(mc, MHD_HTTP_HEADER_IF_NONE_MATCH);
    if (inm != NULL) {
        rq->if_none_match = dup_str(inm);
        if (rq->if_none_match == NULL)
            return respond_problem(rq, 503, "Out of memory", "Try again later.");
    }
    return MHD_YES;
}

/* 1 if the request announces a body (a nonzero Content-Length, or chunked). */
static int has_body(struct MHD_Connection *mc)
{
    const char *cl = header(mc, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl != NULL && strtoull(cl, NULL, 10) > 0)
        return 1;
    return header(mc, MHD_HTTP_HEADER_TRANSFER_ENCODING) != NULL;
}

static int append_body(srv_server *s, request *rq, const char *data, size_t n)
{
    if (rq->too_big)
        return 0;
    if (rq->len + n > s->cfg->max_body) {
        rq->too_big = 1;
        free(rq->body);
        rq->body = NULL;
        rq->len = rq->cap = 0;
        return 0;
    }
    if (rq->len + n + 1 > rq->cap) {
        size_t cap = rq->cap ? rq->cap : 4096;
        while (cap < rq->len + n + 1)
            cap *= 2;
        if (cap > s->cfg->max_body + 1)
            cap = s->cfg->max_body + 1;
        char *b = realloc(rq->body, cap);
        if (b == NULL)
            return -1;
        rq->body = b;
        rq->cap = cap;
    }
    memcpy(rq->body + rq->len, data, n);
    rq->len += n;
    rq->body[rq->len] = '\0';
    return 0;
}

static enum MHD_Result dispatch(srv_server *s, request *rq)
{
    if (rq->too_big) {
        char detail[128];
        snprintf(detail, sizeof detail, "The body is over the limit of %zu bytes.",
                 s->cfg->max_body);
        rq->close = 1;
        return respond_problem(rq, 413, "Request too large", detail);
    }
    if (rq->body == NULL) {
        rq->body = dup_str("");
        if (rq->body == NULL)
            return MHD_NO;
    }
    if (answer_from_memory(s, rq))
        return send_reply(rq);
    rq->task.run = rq->route == SRV_ROUTE_JOBS ? submit_job : run_analysis;
    rq->task.drop = drop_request;
    /* Suspend first: the worker may resume before srv_pool_submit even returns. */
    MHD_suspend_connection(rq->mc);
    int rc = srv_pool_submit(s->pool, &rq->task, 0);
    if (rc != 0) {
        if (rc == SRV_POOL_EFULL) {
            srv_metrics_rejected(s->metrics);
            reply_problem(rq, 503, "Too busy", "Every worker is busy and the queue is full; "
                          "try again shortly.");
            rq->retry_after = 1;
        } else {
            reply_problem(rq, 503, "Shutting down", "The service is stopping; try again "
                          "shortly.");
            rq->retry_after = 2;
            rq->close = 1;
        }
        finish_request(rq);
    }
    return MHD_YES;
}

static enum MHD_Result on_access(void *cls, struct MHD_Connection *mc, const char *url,
                                 const char *method, const char *version,
                                 const char *upload_data, size_t *upload_data_size,
                                 void **con_cls)
{
    srv_server *s = cls;
    request *rq = *con_cls;
    if (rq == NULL) {
        rq = calloc(1, sizeof *rq);
        if (rq == NULL)
            return MHD_NO;
        rq->srv = s;
        rq->mc = mc;
        rq->start_us = srv_monotonic_us();
        snprintf(rq->method, sizeof rq->method, "%s", method);
        snprintf(rq->path, sizeof rq->path, "%s", url);
        atomic_fetch_add(&s->inflight, 1);
        *con_cls = rq;
        /* A response queued now closes the connection (libmicrohttpd stops reading), which
         * is right for a body we refuse but wasteful otherwise: without a body, route on the
         * next call, once the request is complete, and keep the connection alive. */
        if (!has_body(mc))
            return MHD_YES;
        rq->checked = 1;
        return first_call(s, rq, url, method);
    }
    if (rq->responded) {
        *upload_data_size = 0;   /* an early error went out: discard the rest */
        return MHD_YES;
    }
    if (atomic_load_explicit(&rq->ready, memory_order_acquire))
        return send_reply(rq);
    if (*upload_data_size > 0) {
        int rc = append_body(s, rq, upload_data, *upload_data_size);
        *upload_data_size = 0;
        return rc == 0 ? MHD_YES : MHD_NO;
    }
    if (!rq->checked) {
        rq->checked = 1;
        enum MHD_Result ret = first_call(s, rq, url, method);
        if (ret == MHD_NO || rq->responded)
            return ret;
    }
    return dispatch(s, rq);
}

static void on_completed(void *cls, struct MHD_Connection *mc, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    srv_server *s = cls;
    request *rq = *con_cls;
    if (rq == NULL)
        return;
    *con_cls = NULL;
    double secs = (double)(srv_monotonic_us() - rq->start_us) / 1e6;
    int status = rq->responded ? rq->status : 0;
    srv_metrics_request(s->metrics, rq->route, status, secs);
    srv_log_access(rq->method, rq->path, status, rq->responded ? rq->rlen : 0, secs * 1000.0,
                   rq->xcache);
    free(rq->body);
    reply_drop(rq);
    free(rq->if_none_match);
    free(rq);
    atomic_fetch_sub(&s->inflight, 1);
}

/* On the listener's thread: libmicrohttpd picks an HTTP thread by socket number, enforces the
 * connection limits, and closes the socket when it refuses it. */
static void add_connection(void *user, int fd, const struct sockaddr *addr, socklen_t len)
{
    srv_server *s = user;
    if (MHD_add_connection(s->mhd, fd, addr, len) != MHD_YES)
        srv_log(SRV_LOG_DEBUG, "connection not taken by libmicrohttpd: %s", strerror(errno));
}

/* libmicrohttpd's messages: fmt is its own printf format for ap (the attribute tells the
 * compiler so, which checks the calls it can see and stops warning about the vsnprintf). */
__attribute__((format(printf, 2, 0)))
static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    char msg[512];
    vsnprintf(msg, sizeof msg, fmt, ap);
    size_t n = strlen(msg);
    while (n > 0 && (msg[n - 1] == '\n' || msg[n - 1] == '\r'))
        msg[--n] = '\0';
    srv_log(SRV_LOG_DEBUG, "libmicrohttpd: %s", msg);
}

/* ---- housekeeping ---- */

static void *housekeeper_main(void *arg)
{
    srv_server *s = arg;
    int interval = s->cfg->job_ttl_s / 4;
    if (interval < 1)
        interval = 1;
    if (interval > 60)
        interval = 60;
    int64_t next_expiry_us = srv_monotonic_us() + (int64_t)interval * 1000000;
    pthread_mutex_lock(&s->hk_lock);
    while (!s->hk_stop) {
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_sec += TOUCH_FLUSH_S;
        while (!s->hk_stop && pthread_cond_timedwait(&s->hk_cond, &s->hk_lock, &until) == 0) {
        }
        if (s->hk_stop)
            break;
        pthread_mutex_unlock(&s->hk_lock);
        flush_touches(s);
        if (srv_monotonic_us() < next_expiry_us) {
            pthread_mutex_lock(&s->hk_lock);
            continue;
        }
        next_expiry_us = srv_monotonic_us() + (int64_t)interval * 1000000;
        char cutoff[32];
        srv_rfc3339(srv_realtime_us() - (int64_t)s->cfg->job_ttl_s * 1000000, cutoff);
        int removed = 0;
        if (front_acquire(s) != NULL && srv_job_expire(s->front, cutoff, &removed) != 0)
            db_note(s, 0, "job expiry", srv_store_errmsg(s->front));
        pthread_mutex_unlock(&s->front_lock);
        if (removed > 0)
            srv_log(SRV_LOG_DEBUG, "expired %d finished jobs", removed);
        pthread_mutex_lock(&s->hk_lock);
    }
    pthread_mutex_unlock(&s->hk_lock);
    flush_touches(s);
    return NULL;
}

/* ---- start and stop ---- */

static void requeue_one(const char *id, void *user)
{
    queue_job(user, id);
}

static void open_stores(srv_server *s)
{
    char err[512];
    int rc = open_store(s, &s->front, err, sizeof err);
    if (rc != 0) {
        srv_keyset_disable(s->keys);   /* nothing known of what it holds */
        atomic_store(&s->db_failed, 1);
        snprintf(s->reason, sizeof s->reason, "%.200s", err);
        srv_metrics_db_error(s->metrics);
        srv_log(SRV_LOG_ERROR, "database unavailable, serving uncached and without jobs: %s",
                err);
        return;
    }
    for (int i = 0; i < nstates(s); i++) {
        rc = open_store(s, &s->workers[i].store, err, sizeof err);
        if (rc != 0)
            break;
    }
    if (rc != 0) {
        for (int i = 0; i < nstates(s); i++) {
            srv_store_close(s->workers[i].store);
            s->workers[i].store = NULL;
        }
        srv_store_close(s->front);
        s->front = NULL;
        srv_keyset_disable(s->keys);
        atomic_store(&s->db_failed, 1);
        snprintf(s->reason, sizeof s->reason, "%.200s", err);
        srv_metrics_db_error(s->metrics);
        srv_log(SRV_LOG_ERROR, "database unavailable, serving uncached and without jobs: %s",
                err);
        return;
    }
    if (srv_cache_keys(s->front, load_key, s->keys) != 0) {
        srv_keyset_disable(s->keys);
        srv_log(SRV_LOG_WARN, "cannot list the cached keys (%s): every miss reads SQLite",
                srv_store_errmsg(s->front));
    }
}

int srv_server_start(const srv_config *cfg, srv_server **out, char *err, size_t errsz)
{
    int rc = -ENOMEM;
    *out = NULL;
    snprintf(err, errsz, "out of memory");
    srv_server *s = calloc(1, sizeof *s);
    if (s == NULL)
        return -ENOMEM;
    s->cfg = cfg;
    api_limits_default(&s->limits);
    s->limits.max_body = cfg->max_body;
    s->limits.max_points = cfg->max_points;
    s->limits.max_order = cfg->max_order;
    s->nworkers = cfg->workers;
    srv_rfc3339_now(s->started_at);
    s->njob_workers = cfg->job_workers > 0 ? cfg->job_workers : 1;
    pthread_mutex_init(&s->running_lock, NULL);
    pthread_mutex_init(&s->front_lock, NULL);
    pthread_mutex_init(&s->reason_lock, NULL);
    pthread_mutex_init(&s->hk_lock, NULL);
    pthread_cond_init(&s->hk_cond, NULL);
    pthread_mutex_init(&s->wq_lock, NULL);
    pthread_cond_init(&s->wq_work, NULL);
    pthread_cond_init(&s->wq_idle, NULL);
    pthread_cond_init(&s->wq_stopped, NULL);
    s->stopped = 1;   /* until everything runs, free only frees */
    s->metrics = srv_metrics_new(api_analysis_names());
    if (cfg->cache_mem_bytes > 0) {
        size_t abytes = cfg->cache_mem_bytes / ALIAS_SHARE;
        s->mem = srv_memcache_new(cfg->cache_mem_bytes, MEM_SHARDS);
        s->alias = srv_memcache_new(abytes > 0 ? abytes : 1, MEM_SHARDS);
        if (s->mem == NULL || s->alias == NULL)
            goto fail;
    }
    s->workers = calloc((size_t)(nstates(s)), sizeof *s->workers);
    s->homes = malloc((size_t)s->nworkers * sizeof *s->homes);
    if (s->homes != NULL)
        for (int i = 0; i < s->nworkers; i++)
            srv_body_home_init(&s->homes[i], HOME_MAX_BYTES);
    s->keys = srv_keyset_new();
    s->dropped = srv_seen_new(DROPPED_LOG2);
    if (s->metrics == NULL || s->workers == NULL || s->homes == NULL || s->keys == NULL ||
        s->dropped == NULL)
        goto fail;

    /* The database first: a newer schema is a configuration error, not a degraded mode. */
    char dberr[512];
    srv_store *probe = NULL;
    int prc = srv_store_open(cfg->db, &probe, dberr, sizeof dberr);
    srv_store_close(probe);
    if (prc == SRV_STORE_ETOONEW) {
        snprintf(err, errsz, "%s", dberr);
        rc = prc;
        goto fail;
    }
    open_stores(s);
    rc = srv_pool_create(s->nworkers, cfg->queue, &s->pool);
    if (rc == 0)
        rc = srv_pool_create(s->njob_workers, 1, &s->job_pool);   /* jobs are forced in */
    if (rc != 0) {
        snprintf(err, errsz, "cannot start %d worker threads", s->nworkers);
        goto fail;
    }
    if (pthread_create(&s->writer, NULL, writer_main, s) == 0)   /* it reads s->pool */
        s->writer_started = 1;

    /* libmicrohttpd listens on nothing: the listener accepts and hands it each connection */
    unsigned flags = MHD_USE_EPOLL_INTERNAL_THREAD | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ERROR_LOG | MHD_USE_NO_LISTEN_SOCKET;
    s->mhd = MHD_start_daemon(
        flags, 0, NULL, NULL, on_access, s,
        MHD_OPTION_THREAD_POOL_SIZE, (unsigned)cfg->http_threads,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)cfg->conn_timeout_s,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)cfg->max_connections,
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)cfg->max_connections_per_ip,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)CONN_MEMORY,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, s,
        MHD_OPTION_EXTERNAL_LOGGER, mhd_log, s,
        MHD_OPTION_END);
    if (s->mhd == NULL) {
        snprintf(err, errsz, "cannot start libmicrohttpd's %d HTTP threads", cfg->http_threads);
        rc = -ENOMEM;
        goto fail;
    }
    rc = srv_listener_start(cfg->bind, cfg->port, add_connection, s, &s->listener, err, errsz);
    if (rc != 0)
        goto fail;
    s->port = srv_listener_port(s->listener);
    s->stopped = 0;

    {
        int count = 0;
        pthread_mutex_lock(&s->front_lock);
        if (s->front != NULL && srv_job_requeue(s->front, NULL, requeue_one, s, &count) != 0)
            db_note(s, 0, "job requeue", srv_store_errmsg(s->front));
        pthread_mutex_unlock(&s->front_lock);
        if (count > 0)
            srv_log(SRV_LOG_INFO, "queued again %d jobs left by an earlier run", count);
        if (pthread_create(&s->housekeeper, NULL, housekeeper_main, s) == 0)
            s->housekeeper_started = 1;
    }
    *out = s;
    err[0] = '\0';
    return 0;
fail:
    srv_server_free(s);
    return rc;
}

int srv_server_port(const srv_server *s)
{
    return s->port;
}

static void wait_inflight(srv_server *s, int64_t until_us)
{
    while (atomic_load(&s->inflight) > 0 && srv_monotonic_us() < until_us)
        usleep(10000);
}

/* Lets the cache writer write what is queued, then joins it. */
static void stop_writer(srv_server *s)
{
    if (!s->writer_started)
        return;
    pthread_mutex_lock(&s->wq_lock);
    s->wq_stop = 1;
    pthread_cond_broadcast(&s->wq_work);
    pthread_cond_broadcast(&s->wq_stopped);
    pthread_mutex_unlock(&s->wq_lock);
    pthread_join(s->writer, NULL);
    s->writer_started = 0;
}

void srv_server_stop(srv_server *s)
{
    if (s == NULL || s->stopped)
        return;
    s->stopped = 1;
    atomic_store(&s->draining, 1);
    srv_listener_stop(s->listener);   /* new connections are refused from now on */
    wait_inflight(s, srv_monotonic_us() + (int64_t)s->cfg->shutdown_grace_s * 1000000);
    atomic_store(&s->hard_stop, 1);
    if (s->housekeeper_started) {
        pthread_mutex_lock(&s->hk_lock);
        s->hk_stop = 1;
        pthread_cond_broadcast(&s->hk_cond);
        pthread_mutex_unlock(&s->hk_lock);
        pthread_join(s->housekeeper, NULL);
        s->housekeeper_started = 0;
    }
    srv_pool_stop(s->pool);   /* every suspended connection is resumed by now */
    srv_pool_stop(s->job_pool);
    stop_writer(s);
    wait_inflight(s, srv_monotonic_us() + FINAL_DRAIN_US);
    MHD_stop_daemon(s->mhd);
    s->mhd = NULL;
}

void srv_server_free(srv_server *s)
{
    if (s == NULL)
        return;
    srv_server_stop(s);
    stop_writer(s);   /* when the start failed after it began */
    srv_listener_free(s->listener);   /* before libmicrohttpd: it hands connections to it */
    if (s->mhd != NULL)
        MHD_stop_daemon(s->mhd);
    srv_pool_free(s->pool);
    srv_pool_free(s->job_pool);
    if (s->workers != NULL)
        for (int i = 0; i < nstates(s); i++)
            srv_store_close(s->workers[i].store);
    srv_store_close(s->front);
    free(s->workers);
    srv_metrics_free(s->metrics);
    srv_memcache_free(s->mem);
    srv_memcache_free(s->alias);
    /* every body is released now (responses, the writer's queue, the memory cache) */
    if (s->homes != NULL)
        for (int i = 0; i < s->nworkers; i++)
            srv_body_home_drain(&s->homes[i]);
    free(s->homes);
    srv_keyset_free(s->keys);
    srv_seen_free(s->dropped);
    pthread_cond_destroy(&s->hk_cond);
    pthread_cond_destroy(&s->wq_work);
    pthread_cond_destroy(&s->wq_idle);
    pthread_cond_destroy(&s->wq_stopped);
    pthread_mutex_destroy(&s->wq_lock);
    pthread_mutex_destroy(&s->hk_lock);
    pthread_mutex_destroy(&s->reason_lock);
    pthread_mutex_destroy(&s->front_lock);
    pthread_mutex_destroy(&s->running_lock);
    free(s);
}
