#include "tests/fixture.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void die(const char *what, const char *name)
{
    fprintf(stderr, "fixture %s: %s: %s\n", name, what, strerror(errno));
    abort();
}

char *fixture_path(const char *name)
{
    const char *dir = getenv("LTI_FIXTURES");
    if (dir == NULL || dir[0] == '\0')
        dir = "tests/fixtures";
    size_t len = strlen(dir) + strlen(name) + 2;
    char *path = malloc(len);
    if (path == NULL)
        die("out of memory", name);
    snprintf(path, len, "%s/%s", dir, name);
    return path;
}

char *file_read(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    size_t cap = 1 << 16, used = 0;
    char *buf = NULL;
    if (f == NULL)
        goto out;
    buf = malloc(cap);
    if (buf == NULL)
        goto close_file;
    for (;;) {
        if (used + 1 >= cap) {
            cap *= 2;
            char *grown = realloc(buf, cap);
            if (grown == NULL)
                goto free_buf;
            buf = grown;
        }
        size_t got = fread(buf + used, 1, cap - used - 1, f);
        used += got;
        if (got == 0)
            break;
    }
    if (ferror(f))
        goto free_buf;
    buf[used] = '\0';
    if (len != NULL)
        *len = used;
    goto close_file;
free_buf:
    free(buf);
    buf = NULL;
close_file:
    fclose(f);
out:
    return buf;
}

char *fixture_read(const char *name, size_t *len)
{
    char *path = fixture_path(name);
    char *buf = file_read(path, len);
    if (buf == NULL)
        die("cannot read", path);
    free(path);
    return buf;
}

static DIR *json_test_suite_open(const char *who, char *dir, size_t dirsz)
{
    const char *src = getenv("LTI_SOURCE");
    const char *const rel[] = {"/../shared/data/JSONTestSuite/test_parsing",
                               "/../../shared/data/JSONTestSuite/test_parsing"};
    DIR *d = NULL;
    if (src == NULL) {
        printf("%s: LTI_SOURCE not set, skipped\n", who);
        return NULL;
    }
    for (size_t r = 0; r < sizeof rel / sizeof rel[0] && d == NULL; r++) {
        snprintf(dir, dirsz, "%s%s", src, rel[r]);
        d = opendir(dir);
    }
    if (d == NULL)
        printf("%s: JSONTestSuite corpus not found under %s, skipped\n", who, src);
    return d;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int is_json_name(const char *name)
{
    size_t n = strlen(name);
    return name[0] != '.' && n > 5 && strcmp(name + n - 5, ".json") == 0;
}

int json_test_suite_each(const char *who, json_corpus_fn *each, void *user)
{
    char dir[4096];
    DIR *d = json_test_suite_open(who, dir, sizeof dir);
    if (d == NULL)
        return -1;
    size_t count = 0, cap = 512;
    char **names = malloc(cap * sizeof *names);
    if (names == NULL)
        die("out of memory", dir);
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (!is_json_name(e->d_name))
            continue;
        if (count == cap) {
            cap *= 2;
            char **grown = realloc(names, cap * sizeof *names);
            if (grown == NULL)
                die("out of memory", dir);
            names = grown;
        }
        names[count] = strdup(e->d_name);
        if (names[count] == NULL)
            die("out of memory", dir);
        count++;
    }
    closedir(d);
    qsort(names, count, sizeof *names, by_name);
    for (size_t i = 0; i < count; i++) {
        char path[8192];
        size_t len = 0;
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        char *bytes = file_read(path, &len);
        if (bytes == NULL)
            die("cannot read", path);
        each(names[i], bytes, len, user);
        free(bytes);
        free(names[i]);
    }
    free(names);
    return (int)count;
}

double *fixture_numbers(const char *name, size_t *n)
{
    char *text = fixture_read(name, NULL);
    size_t cap = 1024, count = 0;
    double *v = malloc(cap * sizeof *v);
    if (v == NULL)
        die("out of memory", name);
    char *p = text;
    for (;;) {
        char *end;
        double x = strtod(p, &end);
        if (end == p)
            break;
        if (count == cap) {
            cap *= 2;
            double *grown = realloc(v, cap * sizeof *v);
            if (grown == NULL)
                die("out of memory", name);
            v = grown;
        }
        v[count++] = x;
        p = end;
    }
    free(text);
    *n = count;
    return v;
}
