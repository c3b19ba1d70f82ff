/* Test support: locating and reading stored fixtures.
 *
 * Fixtures live in tests/fixtures/ and are produced by the scripts in tests/fixtures/gen/
 * (reference tools: numpy and scipy from Debian). The suites only read them. */
#ifndef LTI_TESTS_FIXTURE_H
#define LTI_TESTS_FIXTURE_H

#include <stddef.h>

/* Returns a malloc'd path "<fixtures dir>/<name>", from the LTI_FIXTURES environment
 * variable that CTest sets. The caller frees it. Never NULL (aborts on failure). */
char *fixture_path(const char *name);

/* Reads the whole fixture file into a NUL-terminated malloc'd buffer; *len gets its length
 * (len may be NULL). Aborts with a message if the file cannot be read. Caller frees. */
char *fixture_read(const char *name, size_t *len);

/* Reads the whole file at path (any file, not only a fixture) into a NUL-terminated malloc'd
 * buffer; *len gets its length (len may be NULL). Returns NULL when it cannot be opened,
 * read or allocated. Caller frees. */
char *file_read(const char *path, size_t *len);

/* Calls each(name, bytes, len, user) for every file of the JSONTestSuite parsing corpus,
 * $LTI_SOURCE/../shared/data/JSONTestSuite/test_parsing (or one folder further up), whose
 * name ends in ".json", in the order of strcmp on the names. bytes holds the file's len
 * bytes and a NUL past them; it is freed after the call. Returns the number of files, or -1
 * (after printing that who is skipped) when LTI_SOURCE is unset or the corpus is not there.
 * Aborts with a message when a listed file cannot be read. */
typedef void json_corpus_fn(const char *name, const char *bytes, size_t len, void *user);
int json_test_suite_each(const char *who, json_corpus_fn *each, void *user);

/* Reads a fixture made of whitespace-separated numbers ("nan", "inf" allowed).
 * Returns a malloc'd array and stores the count in *n. Aborts on failure. Caller frees. */
double *fixture_numbers(const char *name, size_t *n);

#endif
