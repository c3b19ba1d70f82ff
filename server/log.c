/* ltid's log: one JSON object per line on stderr, with a level filter (server/log.h). */
#include "server/log.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

#include "server/util.h"

static _Atomic int log_level = SRV_LOG_INFO;

static const char *const level_names[] = {"error", "warn", "info", "debug"};

void srv_log_set_level(srv_log_level level)
{
    atomic_store(&log_level, (int)level);
}

int srv_log_enabled(srv_log_level level)
{
    return (int)level <= atomic_load(&log_level);
}

void srv_json_escape(char *out, size_t outsz, size_t *pos, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    size_t p = *pos;
    for (; s != NULL && *s != '\0'; s++) {
        unsigned char c = (unsigned char)*s;
        char esc[7];
        size_t n = 0;
        if (c == '"' || c == '\\') {
            esc[n++] = '\\';
            esc[n++] = (char)c;
        } else if (c < 0x20 || c == 0x7f) {
            esc[n++] = '\\';
            esc[n++] = 'u';
            esc[n++] = '0';
            esc[n++] = '0';
            esc[n++] = hex[c >> 4];
            esc[n++] = hex[c & 15];
        } else {
            esc[n++] = (char)c;
        }
        if (p + n + 1 > outsz)
            break;
        memcpy(out + p, esc, n);
        p += n;
    }
    if (p < outsz)
        out[p] = '\0';
    *pos = p;
}

static void put(char *out, size_t outsz, size_t *pos, const char *s)
{
    size_t n = strlen(s);
    if (*pos + n + 1 > outsz)
        n = *pos + 1 < outsz ? outsz - *pos - 1 : 0;
    memcpy(out + *pos, s, n);
    *pos += n;
    out[*pos] = '\0';
}

void srv_log(srv_log_level level, const char *fmt, ...)
{
    if (!srv_log_enabled(level))
        return;
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    char line[2048], ts[32];
    size_t pos = 0;
    put(line, sizeof line, &pos, "{\"ts\":\"");
    put(line, sizeof line, &pos, srv_rfc3339_now(ts));
    put(line, sizeof line, &pos, "\",\"level\":\"");
    put(line, sizeof line, &pos, level_names[level]);
    put(line, sizeof line, &pos, "\",\"msg\":\"");
    srv_json_escape(line, sizeof line - 3, &pos, msg);
    put(line, sizeof line, &pos, "\"}\n");
    fputs(line, stderr);
}

void srv_log_access(const char *method, const char *path, int status, size_t bytes, double ms,
                    const char *cache)
{
    if (!srv_log_enabled(SRV_LOG_INFO))
        return;
    char line[1024], ts[32], num[96];
    size_t pos = 0;
    put(line, sizeof line, &pos, "{\"ts\":\"");
    put(line, sizeof line, &pos, srv_rfc3339_now(ts));
    put(line, sizeof line, &pos, "\",\"level\":\"info\",\"method\":\"");
    srv_json_escape(line, 64 + pos, &pos, method);
    put(line, sizeof line, &pos, "\",\"path\":\"");
    srv_json_escape(line, sizeof line - 160, &pos, path);
    snprintf(num, sizeof num, "\",\"status\":%d,\"bytes\":%zu,\"ms\":%.3f,\"cache\":", status,
             bytes, ms);
    put(line, sizeof line, &pos, num);
    if (cache != NULL) {
        put(line, sizeof line, &pos, "\"");
        put(line, sizeof line, &pos, cache);
        put(line, sizeof line, &pos, "\"}\n");
    } else {
        put(line, sizeof line, &pos, "null}\n");
    }
    fputs(line, stderr);
}
