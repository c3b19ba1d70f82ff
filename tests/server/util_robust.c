#include "tests/server/util_robust.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

int rb_connect(int port, int timeout_ms)
{
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    struct timeval tv = {timeout_ms / 1000, (timeout_ms % 1000) * 1000};
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

long rb_rss_kib(pid_t pid)
{
    char path[64], line[256];
    long kib = -1;
    FILE *f;
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    f = fopen(path, "r");
    if (f == NULL)
        return -1;
    while (fgets(line, sizeof line, f) != NULL)
        if (strncmp(line, "VmRSS:", 6) == 0)
            kib = strtol(line + 6, NULL, 10);
    fclose(f);
    return kib;
}

double rb_cpu_s(pid_t pid)
{
    char path[64], line[1024];
    unsigned long long utime, stime;
    const char *after;
    long ticks = sysconf(_SC_CLK_TCK);
    FILE *f;
    snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
    f = fopen(path, "r");
    if (f == NULL)
        return -1;
    if (fgets(line, sizeof line, f) == NULL) {
        fclose(f);
        return -1;
    }
    fclose(f);
    /* "pid (comm) state ppid ...": comm may hold spaces and parentheses, so count the
     * fields after its last ')': utime and stime are fields 14 and 15 of the line, the
     * 12th and 13th after state */
    after = strrchr(line, ')');
    if (after == NULL || ticks <= 0 ||
        sscanf(after + 1, " %*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime,
               &stime) != 2)
        return -1;
    return (double)(utime + stime) / (double)ticks;
}

double rb_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int send_all(int fd, const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = send(fd, p, n, MSG_NOSIGNAL);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

/* The value of header name in the head block, into buf; NULL when absent. */
static const char *head_value(const char *head, const char *name, char *buf, size_t bufsz)
{
    size_t nl = strlen(name);
    for (const char *p = strstr(head, "\r\n"); p != NULL; p = strstr(p + 2, "\r\n")) {
        const char *h = p + 2;
        if (strncasecmp(h, name, nl) == 0 && h[nl] == ':') {
            const char *v = h + nl + 1, *e;
            size_t n;
            while (*v == ' ')
                v++;
            e = strstr(v, "\r\n");
            n = e != NULL ? (size_t)(e - v) : strlen(v);
            if (n >= bufsz)
                n = bufsz - 1;
            memcpy(buf, v, n);
            buf[n] = '\0';
            return buf;
        }
    }
    return NULL;
}

int rb_exchange(int fd, const char *method, const char *path, const char *extra,
                const char *body, size_t len, int *closed, char **body_out, char *head,
                size_t headsz)
{
    char req[1024], val[64];
    size_t have = 0, blen;
    char *b, *end;
    int n, status;

    *closed = 0;
    if (body_out != NULL)
        *body_out = NULL;
    n = snprintf(req, sizeof req, "%s %s HTTP/1.1\r\nHost: 127.0.0.1\r\n%s%s%s"
                 "Content-Length: %zu\r\n\r\n", method, path,
                 body != NULL ? "Content-Type: application/json\r\n" : "",
                 extra != NULL ? extra : "", "", body != NULL ? len : 0);
    if (n <= 0 || (size_t)n >= sizeof req || send_all(fd, req, (size_t)n) != 0)
        return -1;
    if (body != NULL && len > 0 && send_all(fd, body, len) != 0)
        return -1;
    /* the head, byte by byte up to the blank line (small, and keeps the next reply intact) */
    while (have + 1 < headsz) {
        ssize_t r = recv(fd, head + have, 1, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return -1;
        have++;
        head[have] = '\0';
        if (have >= 4 && memcmp(head + have - 4, "\r\n\r\n", 4) == 0)
            break;
    }
    if (have + 1 >= headsz || sscanf(head, "HTTP/1.%*d %d", &status) != 1)
        return -1;
    if (head_value(head, "Connection", val, sizeof val) != NULL && strcasecmp(val, "close") == 0)
        *closed = 1;
    if (head_value(head, "Content-Length", val, sizeof val) == NULL)
        return -1;
    blen = (size_t)strtoull(val, &end, 10);
    b = malloc(blen + 1);
    if (b == NULL)
        return -1;
    for (size_t got = 0; got < blen;) {
        ssize_t r = recv(fd, b + got, blen - got, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0) {
            free(b);
            return -1;
        }
        got += (size_t)r;
    }
    b[blen] = '\0';
    if (body_out != NULL)
        *body_out = b;
    else
        free(b);
    return status;
}

static int scan_proc(const char *file, int port, int *other)
{
    char line[512];
    int found = 0;
    FILE *f = fopen(file, "r");
    if (f == NULL)
        return 0;
    while (fgets(line, sizeof line, f) != NULL) {
        char local[128];
        unsigned lport, st;
        if (sscanf(line, " %*d: %127[0-9A-Fa-f]:%x %*[0-9A-Fa-f]:%*x %x", local, &lport, &st) !=
            3)
            continue;
        if ((int)lport != port || st != 0x0A) /* 0A: LISTEN */
            continue;
        found = 1;
        /* 127.0.0.1 is 0100007F in /proc/net/tcp; ::1 is 0...01000000 in tcp6 */
        if (strcmp(local, "0100007F") != 0 &&
            strcmp(local, "00000000000000000000000001000000") != 0)
            *other = 1;
    }
    fclose(f);
    return found;
}

int rb_accept_queue(int port)
{
    char line[512];
    int queued = -1;
    FILE *f = fopen("/proc/net/tcp", "r");
    if (f == NULL)
        return -1;
    while (fgets(line, sizeof line, f) != NULL) {
        unsigned lport, st, rxq;
        /* "sl: local rem st tx_queue:rx_queue ...": for a LISTEN socket rx_queue is the
         * number of connections waiting to be accepted */
        if (sscanf(line, " %*d: 0100007F:%x %*[0-9A-Fa-f]:%*x %x %*x:%x", &lport, &st, &rxq) ==
                3 &&
            (int)lport == port && st == 0x0A)
            queued = (int)rxq;
    }
    fclose(f);
    return queued;
}

int rb_listens_loopback_only(int port)
{
    int other = 0;
    int found = scan_proc("/proc/net/tcp", port, &other);
    found |= scan_proc("/proc/net/tcp6", port, &other);
    if (!found)
        return -1;
    return other ? 0 : 1;
}
