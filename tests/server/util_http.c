#include "tests/server/util_http.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

void msleep(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

static int send_all(int fd, const void *p, size_t n)
{
    const char *c = p;
    while (n > 0) {
        ssize_t w = send(fd, c, n, MSG_NOSIGNAL);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        c += w;
        n -= (size_t)w;
    }
    return 0;
}

static int send_str(int fd, const char *s)
{
    return send_all(fd, s, strlen(s));
}

int http_request(int port, const char *method, const char *path, const char *extra,
                 const void *body, size_t len, size_t chunk, http_resp *out)
{
    memset(out, 0, sizeof *out);
    out->status = -1;
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    struct timeval tv = {120, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        close(fd);
        return -1;
    }
    size_t headsz = (extra != NULL ? strlen(extra) : 0) + 512;
    char *head = malloc(headsz);
    if (head == NULL) {
        close(fd);
        return -1;
    }
    int hn;
    if (chunk > 0)
        hn = snprintf(head, headsz, "%s %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                      "Connection: close\r\nTransfer-Encoding: chunked\r\n%s\r\n",
                      method, path, port, extra ? extra : "");
    else if (body != NULL)
        hn = snprintf(head, headsz, "%s %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                      "Connection: close\r\nContent-Length: %zu\r\n%s\r\n",
                      method, path, port, len, extra ? extra : "");
    else
        hn = snprintf(head, headsz, "%s %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                      "Connection: close\r\n%s\r\n", method, path, port, extra ? extra : "");
    int failed = hn <= 0 || (size_t)hn >= headsz || send_str(fd, head) != 0;
    free(head);
    if (!failed && body != NULL && chunk == 0)
        failed = send_all(fd, body, len) != 0;
    if (!failed && chunk > 0) {
        const char *b = body;
        for (size_t off = 0; off < len && !failed; off += chunk) {
            size_t n = len - off < chunk ? len - off : chunk;
            char sz[32];
            snprintf(sz, sizeof sz, "%zx\r\n", n);
            failed = send_str(fd, sz) != 0 || send_all(fd, b + off, n) != 0 ||
                     send_str(fd, "\r\n") != 0;
        }
        if (!failed)
            failed = send_str(fd, "0\r\n\r\n") != 0;
    }
    /* A server may answer early (413) and close: read the answer even if sending failed. */
    size_t cap = 65536, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (n + 4096 > cap) {
            cap *= 2;
            buf = realloc(buf, cap);
        }
        ssize_t r = recv(fd, buf + n, cap - n - 1, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        n += (size_t)r;
    }
    close(fd);
    buf[n] = '\0';
    char *sep = strstr(buf, "\r\n\r\n");
    if (sep == NULL || strncmp(buf, "HTTP/1.", 7) != 0) {
        free(buf);
        return -1;
    }
    *sep = '\0';
    out->status = atoi(buf + 9);
    out->head = strdup(buf);
    size_t blen = n - (size_t)(sep + 4 - buf);
    out->body = malloc(blen + 1);
    memcpy(out->body, sep + 4, blen);
    out->body[blen] = '\0';
    out->len = blen;
    free(buf);
    (void)failed;
    return 0;
}

int http_post_json(int port, const char *path, const char *extra, const char *json,
                   http_resp *out)
{
    size_t n = (extra != NULL ? strlen(extra) : 0) + 64;
    char *hdr = malloc(n);
    if (hdr == NULL) {
        memset(out, 0, sizeof *out);
        out->status = -1;
        return -1;
    }
    snprintf(hdr, n, "Content-Type: application/json\r\n%s", extra ? extra : "");
    int rc = http_request(port, "POST", path, hdr, json, strlen(json), 0, out);
    free(hdr);
    return rc;
}

int http_get(int port, const char *path, const char *extra, http_resp *out)
{
    return http_request(port, "GET", path, extra, NULL, 0, 0, out);
}

void http_get_expect(int port, const char *path, const char *extra, int status)
{
    http_resp r;
    ck_assert_msg(http_get(port, path, extra, &r) == 0, "GET %s: no answer", path);
    ck_assert_msg(r.status == status, "GET %s: status %d, expected %d: %.300s", path, r.status,
                  status, r.body);
    http_resp_free(&r);
}

void http_post_expect(int port, const char *path, const char *extra, const char *json,
                      int status)
{
    http_resp r;
    ck_assert_msg(http_post_json(port, path, extra, json, &r) == 0, "POST %s: no answer", path);
    ck_assert_msg(r.status == status, "POST %s: status %d, expected %d: %.300s", path, r.status,
                  status, r.body);
    http_resp_free(&r);
}

const char *http_header(const http_resp *r, const char *name, char *buf, size_t bufsz)
{
    if (r->head == NULL)
        return NULL;
    size_t nl = strlen(name);
    const char *p = strstr(r->head, "\r\n");
    while (p != NULL) {
        p += 2;
        if (strncasecmp(p, name, nl) == 0 && p[nl] == ':') {
            const char *v = p + nl + 1;
            while (*v == ' ')
                v++;
            const char *e = strstr(v, "\r\n");
            size_t vn = e ? (size_t)(e - v) : strlen(v);
            if (vn >= bufsz)
                vn = bufsz - 1;
            memcpy(buf, v, vn);
            buf[vn] = '\0';
            return buf;
        }
        p = strstr(p, "\r\n");
    }
    return NULL;
}

void http_resp_free(http_resp *r)
{
    free(r->head);
    free(r->body);
    memset(r, 0, sizeof *r);
}

char *ltid_log(const ltid_proc *p)
{
    FILE *f = fopen(p->log_path, "rb");
    if (f == NULL)
        return strdup("");
    size_t cap = 4096, n = 0;
    char *b = malloc(cap);
    size_t r;
    for (r = fread(b + n, 1, cap - n - 1, f); r > 0; r = fread(b + n, 1, cap - n - 1, f)) {
        n += r;
        if (n + 1 >= cap) {
            cap *= 2;
            b = realloc(b, cap);
        }
    }
    fclose(f);
    b[n] = '\0';
    return b;
}

static int exit_code(int status)
{
    if (WIFEXITED(status))
        return WEXITSTATUS(status);
    if (WIFSIGNALED(status))
        return 128 + WTERMSIG(status);
    return -1;
}

int ltid_start(ltid_proc *p, const char *db, const char *log_path, const char *const *args)
{
    const char *build = getenv("LTI_BUILD");
    char exe[512];
    snprintf(exe, sizeof exe, "%s/ltid", build ? build : ".");
    snprintf(p->log_path, sizeof p->log_path, "%s", log_path);
    p->port = 0;
    const char *argv[64];
    int argc = 0;
    argv[argc++] = exe;
    argv[argc++] = "--port";
    argv[argc++] = "0";
    argv[argc++] = "--db";
    argv[argc++] = db;
    for (int i = 0; args != NULL && args[i] != NULL && argc < 62; i++)
        argv[argc++] = args[i];
    argv[argc] = NULL;
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        int fd = open(log_path, O_WRONLY | O_CREAT | O_APPEND, 0600);
        if (fd >= 0) {
            dup2(fd, 2);
            close(fd);
        }
        setenv("OPENBLAS_NUM_THREADS", "1", 1);
        execv(exe, (char *const *)argv);
        _exit(127);
    }
    p->pid = pid;
    /* The log may hold earlier runs (restart tests append): count listening lines. */
    char *before = ltid_log(p);
    int seen = 0;
    for (const char *q = strstr(before, "ltid listening on http://"); q != NULL;
         q = strstr(q + 1, "ltid listening on http://"))
        seen++;
    free(before);
    for (int waited = 0; waited < 30000; waited += 20) {
        int status;
        if (waitpid(pid, &status, WNOHANG) == pid) {
            p->pid = 0;
            return exit_code(status);
        }
        char *log = ltid_log(p);
        const char *q = log;
        int k = 0;
        const char *last = NULL;
        for (q = strstr(q, "ltid listening on http://"); q != NULL;
             q = strstr(q + 1, "ltid listening on http://")) {
            k++;
            last = q;
        }
        if (k > seen && last != NULL) {
            const char *nl = strchr(last, '\n');
            if (nl == NULL) {   /* the line is still being written */
                free(log);
                msleep(20);
                continue;
            }
            char line[256];
            size_t ln = (size_t)(nl - last) < sizeof line - 1 ? (size_t)(nl - last)
                                                               : sizeof line - 1;
            memcpy(line, last, ln);
            line[ln] = '\0';
            const char *colon = strrchr(line, ':');
            if (colon != NULL)
                p->port = atoi(colon + 1);
            free(log);
            return p->port > 0 ? 0 : -1;
        }
        free(log);
        msleep(20);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    p->pid = 0;
    return -1;
}

int ltid_stop(ltid_proc *p, int sig)
{
    if (p->pid <= 0)
        return -1;
    kill(p->pid, sig);
    for (int waited = 0; waited < 60000; waited += 10) {
        int status;
        if (waitpid(p->pid, &status, WNOHANG) == p->pid) {
            p->pid = 0;
            return exit_code(status);
        }
        msleep(10);
    }
    kill(p->pid, SIGKILL);
    waitpid(p->pid, NULL, 0);
    p->pid = 0;
    return -1;
}

int ltid_suite_main(const char *name, Suite *s)
{
    const char *build = getenv("LTI_BUILD");
    char exe[1024];
    SRunner *sr = srunner_create(s);
    int rc = 77;

    snprintf(exe, sizeof exe, "%s/ltid", build != NULL ? build : ".");
    if (access(exe, X_OK) != 0) {
        printf("%s: %s not built, skipped\n", name, exe);
        goto free_runner;
    }
    srunner_run_all(sr, CK_NORMAL);
    rc = srunner_ntests_failed(sr) == 0 ? 0 : 1;
free_runner:
    srunner_free(sr);
    return rc;
}

char *chain_lsim_request(const char *stop)
{
    enum { N = 150 };
    size_t cap = 262144, n = 0;
    char *b = malloc(cap);
    ck_assert_ptr_nonnull(b);
    n += (size_t)snprintf(b + n, cap - n, "{\"system\":{\"ss\":{\"A\":[");
    for (int i = 0; i < N; i++) {
        n += (size_t)snprintf(b + n, cap - n, "%s[", i ? "," : "");
        for (int j = 0; j < N; j++)
            n += (size_t)snprintf(b + n, cap - n, "%s%d", j ? "," : "",
                                  i == j ? -(i + 1) : (j == i + 1 ? 1 : 0));
        n += (size_t)snprintf(b + n, cap - n, "]");
    }
    n += (size_t)snprintf(b + n, cap - n, "],\"B\":[");
    for (int i = 0; i < N; i++)
        n += (size_t)snprintf(b + n, cap - n, "%s[1]", i ? "," : "");
    n += (size_t)snprintf(b + n, cap - n, "],\"C\":[[");
    for (int j = 0; j < N; j++)
        n += (size_t)snprintf(b + n, cap - n, "%s1", j ? "," : "");
    n += (size_t)snprintf(b + n, cap - n, "]],\"D\":[[0]]}},\"t\":{\"stop\":%s,\"dt\":0.001},"
                          "\"u\":{\"step\":{\"amplitude\":1}}}", stop);
    ck_assert_uint_lt(n, cap);
    return b;
}

char *slow_request(void)
{
    return chain_lsim_request("1999");
}
