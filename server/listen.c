/* The listening socket and the accepting thread that hands connections to libmicrohttpd
 * (server/listen.h). */
#include "server/listen.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "server/log.h"
#include "server/util.h"

/* Connections taken per wake-up before polling again (the backlog is drained in turns). */
#define ACCEPT_BATCH 64
/* After running out of descriptors or memory, accepting pauses this long (the connection
 * waits in the backlog) instead of spinning on the same error. */
#define PAUSE_MS 50
/* Such an error is logged at most this often. */
#define LOG_EVERY_US 10000000

struct srv_listener {
    int fd;
    int wake[2];          /* a pipe: a byte in it stops the thread */
    int port;
    srv_accept_fn fn;
    void *user;
    pthread_t thread;
    int started, stopped;
    int64_t logged_us;    /* last resource error logged (accepting thread only) */
};

static int set_flags(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    int fd_fl = fcntl(fd, F_GETFD);
    if (fl < 0 || fd_fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0 ||
        fcntl(fd, F_SETFD, fd_fl | FD_CLOEXEC) != 0)
        return -errno;
    return 0;
}

/* Waits until the stop byte arrives, or (with listening) the socket has a connection, or
 * timeout_ms pass (-1: no bound). Returns 1 to stop, else 0. */
static int wait_ready(srv_listener *l, int listening, int timeout_ms)
{
    struct pollfd pf[2] = {{.fd = l->wake[0], .events = POLLIN}, {.fd = l->fd, .events = POLLIN}};
    int n = poll(pf, listening ? 2 : 1, timeout_ms);
    if (n < 0 && errno != EINTR) {
        struct timespec t = {0, 1000000};   /* poll itself failing (ENOMEM): do not spin */
        nanosleep(&t, NULL);
    }
    return n > 0 && pf[0].revents != 0;
}

/* Out of descriptors, buffers or memory: what accept says when the process or the system is
 * at a limit that closing connections will lift. */
static int resource_error(int e)
{
    return e == EMFILE || e == ENFILE || e == ENOBUFS || e == ENOMEM;
}

static void *accept_main(void *arg)
{
    srv_listener *l = arg;
    int stop = 0;
    while (!stop && !wait_ready(l, 1, -1)) {
        for (int k = 0; k < ACCEPT_BATCH; k++) {
            struct sockaddr_storage ss;
            socklen_t len = sizeof ss;
            /* accept, then the flags: accept4 would need _GNU_SOURCE before every header,
             * which the fuzz build's forced include comes before */
            int c = accept(l->fd, (struct sockaddr *)&ss, &len);
            if (c >= 0 && set_flags(c) == 0) {
                l->fn(l->user, c, (const struct sockaddr *)&ss, len);
                continue;
            }
            int e = errno;
            if (c >= 0) {
                close(c);   /* fcntl failed on it: drop that one connection */
                continue;
            }
            if (e == EINTR || e == ECONNABORTED || e == EPROTO)
                continue;   /* that connection is gone; the next one may be there */
            if (e != EAGAIN && e != EWOULDBLOCK) {
                int64_t now = srv_monotonic_us();
                if (now - l->logged_us >= LOG_EVERY_US) {
                    l->logged_us = now;
                    srv_log(SRV_LOG_WARN, "accept failed: %s%s", strerror(e),
                            resource_error(e) ? "; new connections wait" : "");
                }
                /* resource errors repeat until something is closed: pause (a stop still
                 * ends the pause at once) */
                stop = wait_ready(l, 0, resource_error(e) ? PAUSE_MS : 1);
            }
            break;
        }
    }
    return NULL;
}

static int fail(srv_listener *l, int rc, char *err, size_t errsz, const char *addr_text, int port,
                const char *what)
{
    snprintf(err, errsz, "cannot listen on %s port %d: %s%s", addr_text, port, what,
             rc == -EADDRINUSE ? " (the port is in use)"
                               : rc == -EACCES ? " (not allowed)" : "");
    srv_listener_free(l);
    return rc;
}

int srv_listener_start(const char *addr_text, int port, srv_accept_fn fn, void *user,
                       srv_listener **out, char *err, size_t errsz)
{
    *out = NULL;
    srv_listener *l = calloc(1, sizeof *l);
    if (l == NULL) {
        snprintf(err, errsz, "out of memory");
        return -ENOMEM;
    }
    l->fd = l->wake[0] = l->wake[1] = -1;
    l->fn = fn;
    l->user = user;
    l->logged_us = -LOG_EVERY_US;
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    socklen_t sl;
    int v6 = strchr(addr_text, ':') != NULL;
    int ok;
    if (v6) {
        struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)&ss;
        a6->sin6_family = AF_INET6;
        a6->sin6_port = htons((uint16_t)port);
        ok = inet_pton(AF_INET6, addr_text, &a6->sin6_addr) == 1;
        sl = sizeof *a6;
    } else {
        struct sockaddr_in *a4 = (struct sockaddr_in *)&ss;
        a4->sin_family = AF_INET;
        a4->sin_port = htons((uint16_t)port);
        ok = inet_pton(AF_INET, addr_text, &a4->sin_addr) == 1;
        sl = sizeof *a4;
    }
    if (!ok)
        return fail(l, -EINVAL, err, errsz, addr_text, port, "not an IP address");
    l->fd = socket(ss.ss_family, SOCK_STREAM, 0);
    if (l->fd < 0)
        return fail(l, -errno, err, errsz, addr_text, port, strerror(errno));
    int one = 1;
    if (setsockopt(l->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
        (v6 && setsockopt(l->fd, IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one) != 0))
        return fail(l, -errno, err, errsz, addr_text, port, strerror(errno));
    if (bind(l->fd, (struct sockaddr *)&ss, sl) != 0 || listen(l->fd, SOMAXCONN) != 0)
        return fail(l, -errno, err, errsz, addr_text, port, strerror(errno));
    int rc = set_flags(l->fd);
    if (rc == 0 && pipe(l->wake) != 0)
        rc = -errno;
    if (rc == 0)
        rc = set_flags(l->wake[0]);
    if (rc == 0)
        rc = set_flags(l->wake[1]);
    if (rc != 0)
        return fail(l, rc, err, errsz, addr_text, port, strerror(-rc));
    sl = sizeof ss;
    if (getsockname(l->fd, (struct sockaddr *)&ss, &sl) != 0)
        return fail(l, -errno, err, errsz, addr_text, port, strerror(errno));
    l->port = ntohs(v6 ? ((struct sockaddr_in6 *)&ss)->sin6_port
                       : ((struct sockaddr_in *)&ss)->sin_port);
    rc = pthread_create(&l->thread, NULL, accept_main, l);
    if (rc != 0)
        return fail(l, -rc, err, errsz, addr_text, port, "cannot start the accepting thread");
    l->started = 1;
    *out = l;
    err[0] = '\0';
    return 0;
}

int srv_listener_port(const srv_listener *l)
{
    return l->port;
}

void srv_listener_stop(srv_listener *l)
{
    if (l == NULL || l->stopped)
        return;
    l->stopped = 1;
    if (l->started) {
        char b = 1;
        while (write(l->wake[1], &b, 1) < 0 && errno == EINTR) {
        }
        pthread_join(l->thread, NULL);
        l->started = 0;
    }
    if (l->fd >= 0)
        close(l->fd);
    l->fd = -1;
}

void srv_listener_free(srv_listener *l)
{
    if (l == NULL)
        return;
    srv_listener_stop(l);
    for (int i = 0; i < 2; i++)
        if (l->wake[i] >= 0)
            close(l->wake[i]);
    free(l);
}
