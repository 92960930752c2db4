/* The configuration loader is the single gate for bad configuration: each kind of mistake is
 * refused with a message that names the key, and the shipped config/ufm.ini holds SPEC's arm. */
#define _POSIX_C_SOURCE 200809L
#include <check.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "spec_params.h"
#include "ufm/arm_config.h"
#include "ufm_check.h"

static char path[64];

static const char *write_ini(const char *text)
{
    strcpy(path, "/tmp/ufm_test_cfg_XXXXXX");
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    FILE *f = fdopen(fd, "w");
    fputs(text, f);
    fclose(f);
    return path;
}

typedef struct {
    double a;
    int n;
    int b;
    char s[UFM_CFG_STRLEN];
} small_t;

static ufm_cfg_status_t load_small(const char *text, small_t *v, char *err, size_t len)
{
    const ufm_cfg_key_t keys[] = {
        {"sec", "a", UFM_CFG_DOUBLE, &v->a, -1.0, 1.0},
        {"sec", "n", UFM_CFG_INT, &v->n, 1, 10},
        {"sec", "b", UFM_CFG_BOOL, &v->b, 0, 1},
        {"other", "s", UFM_CFG_STRING, v->s, 0, 0},
    };
    ufm_cfg_status_t st = ufm_cfg_load(write_ini(text), keys, 4, err, len);
    unlink(path);
    return st;
}

START_TEST(test_good_file)
{
    small_t v;
    char err[256];
    ck_assert_int_eq(load_small("; comment\n[sec]\na = -0.5 ; inline\nn = 3\nb = yes\n"
                                "[foreign]\nwhatever = 1\n[other]\ns = socketcan:vcan0\n",
                                &v, err, sizeof err),
                     UFM_CFG_OK);
    ck_assert(v.a == -0.5);
    ck_assert_int_eq(v.n, 3);
    ck_assert_int_eq(v.b, 1);
    ck_assert_str_eq(v.s, "socketcan:vcan0");
    ck_assert_str_eq(err, "");
}
END_TEST

/* Each bad file, the status it must produce, and a piece of the message that must name the key. */
static const struct {
    const char *text;
    ufm_cfg_status_t st;
    const char *names;
} bad[] = {
    {"[sec]\na = 0.1\nn = 3\n[other]\ns = x\n", UFM_CFG_E_MISSING, "[sec] b is missing"},
    {"[sec]\na = 0.1\nn = 3\nb = 1\nc = 2\n[other]\ns = x\n", UFM_CFG_E_UNKNOWN, "no key 'c'"},
    {"[sec]\na = 0.1x\nn = 3\nb = 1\n[other]\ns = x\n", UFM_CFG_E_VALUE, "a = '0.1x'"},
    {"[sec]\na = nan\nn = 3\nb = 1\n[other]\ns = x\n", UFM_CFG_E_VALUE, "a = 'nan'"},
    {"[sec]\na = inf\nn = 3\nb = 1\n[other]\ns = x\n", UFM_CFG_E_VALUE, "a = 'inf'"},
    {"[sec]\na = 1e400\nn = 3\nb = 1\n[other]\ns = x\n", UFM_CFG_E_VALUE, "a = '1e400'"},
    {"[sec]\na =\nn = 3\nb = 1\n[other]\ns = x\n", UFM_CFG_E_VALUE, "a = ''"},
    {"[sec]\na = 1.5\nn = 3\nb = 1\n[other]\ns = x\n", UFM_CFG_E_RANGE, "a = 1.5 is outside"},
    {"[sec]\na = 0\nn = 2.5\nb = 1\n[other]\ns = x\n", UFM_CFG_E_VALUE, "n = '2.5' is not an integer"},
    {"[sec]\na = 0\nn = 11\nb = 1\n[other]\ns = x\n", UFM_CFG_E_RANGE, "n = 11"},
    {"[sec]\na = 0\nn = 1\nb = maybe\n[other]\ns = x\n", UFM_CFG_E_VALUE, "b = 'maybe'"},
    {"[sec]\na = 0\na = 0\nn = 1\nb = 1\n[other]\ns = x\n", UFM_CFG_E_DUPLICATE, "line 3: [sec] a is given twice"},
    {"[sec]\na = 0\nthis line is not ini\nn = 1\nb = 1\n[other]\ns = x\n", UFM_CFG_E_SYNTAX, "line 3"},
};

START_TEST(test_bad_file)
{
    small_t v;
    char err[256];
    ufm_cfg_status_t st = load_small(bad[_i].text, &v, err, sizeof err);
    if (st != bad[_i].st || !strstr(err, bad[_i].names))
        ck_abort_msg("case %d: got %d '%s', want %d containing '%s'", _i, st, err, bad[_i].st,
                     bad[_i].names);
}
END_TEST

START_TEST(test_missing_file)
{
    small_t v;
    char err[256];
    const ufm_cfg_key_t keys[] = {{"sec", "a", UFM_CFG_DOUBLE, &v.a, 0, 1}};
    ck_assert_int_eq(ufm_cfg_load("/nonexistent/ufm.ini", keys, 1, err, sizeof err), UFM_CFG_E_OPEN);
    ck_assert_ptr_nonnull(strstr(err, "/nonexistent/ufm.ini"));
    /* A tiny message buffer truncates, never overflows. */
    char tiny[8];
    ck_assert_int_eq(ufm_cfg_load("/nonexistent/ufm.ini", keys, 1, tiny, sizeof tiny), UFM_CFG_E_OPEN);
    ck_assert_int_eq((int)strlen(tiny), 7);
    /* No buffer, whatever its stated length: nothing written, the status still told. */
    ck_assert_int_eq(ufm_cfg_load("/nonexistent/ufm.ini", keys, 1, NULL, sizeof err), UFM_CFG_E_OPEN);
}
END_TEST

/* Optional keys: an absent one keeps its destination and is reported absent; the rest of the
 * rules (unknown key, twice, range) hold. */
START_TEST(test_optional_keys)
{
    small_t v = {0.25, 7, 0, "kept"};
    const ufm_cfg_key_t keys[] = {
        {"sec", "a", UFM_CFG_DOUBLE, &v.a, -1.0, 1.0},
        {"sec", "n", UFM_CFG_INT, &v.n, 1, 10},
        {"other", "s", UFM_CFG_STRING, v.s, 0, 0},
    };
    unsigned char present[3];
    char err[256];
    ck_assert_int_eq(ufm_cfg_load_optional(write_ini("[sec]\nn = 3\n"), keys, 3, present, err, sizeof err), UFM_CFG_OK);
    unlink(path);
    ck_assert(v.a == 0.25);
    ck_assert_int_eq(v.n, 3);
    ck_assert_str_eq(v.s, "kept");
    ck_assert_int_eq(present[0], 0);
    ck_assert_int_eq(present[1], 1);
    ck_assert_int_eq(present[2], 0);
    ck_assert_int_eq(ufm_cfg_load_optional(write_ini("[sec]\nm = 3\n"), keys, 3, present, err, sizeof err),
                     UFM_CFG_E_UNKNOWN);
    unlink(path);
    ck_assert_int_eq(ufm_cfg_load_optional(write_ini("[sec]\nn = 3\nn = 4\n"), keys, 3, NULL, err, sizeof err),
                     UFM_CFG_E_DUPLICATE);
    unlink(path);
    ck_assert_int_eq(ufm_cfg_load_optional(write_ini("[sec]\na = 2\n"), keys, 3, NULL, err, sizeof err),
                     UFM_CFG_E_RANGE);
    unlink(path);
    ck_assert_ptr_nonnull(strstr(err, "[sec] a"));
}
END_TEST

/* The loader's edges: every status has its own text; a table of 256 keys is fine and 257 are
 * not; an incomplete entry or INT bounds beyond an int are refused before the file is read (at
 * exactly INT_MIN / INT_MAX they are fine); every boolean word in any case; an integer given as
 * 1e1; a string of 127 characters, not 128, copied with its end; keys of the same name in two
 * sections kept apart; the first key of a table reported missing too; the message never written
 * outside its buffer, and emptied on success. */
START_TEST(test_loader_edges)
{
    for (int a = 0; a <= UFM_CFG_E_TABLE; ++a) {
        ck_assert_str_ne(ufm_cfg_strerror((ufm_cfg_status_t)a), "");
        ck_assert_str_ne(ufm_cfg_strerror((ufm_cfg_status_t)a), "unknown status");
        for (int b = 0; b < a; ++b)
            ck_assert_str_ne(ufm_cfg_strerror((ufm_cfg_status_t)a), ufm_cfg_strerror((ufm_cfg_status_t)b));
    }
    ck_assert_str_eq(ufm_cfg_strerror(UFM_CFG_OK), "ok");
    ck_assert_str_eq(ufm_cfg_strerror((ufm_cfg_status_t)99), "unknown status");

    struct { char before[8]; char err[256]; char after[8]; } m;
    memset(&m, 'x', sizeof m);
    static double many[257];
    static ufm_cfg_key_t table[257];
    static char names[257][8];
    for (int i = 0; i < 257; ++i) {
        snprintf(names[i], sizeof names[i], "k%d", i);
        table[i] = (ufm_cfg_key_t){"sec", names[i], UFM_CFG_DOUBLE, &many[i], 0, 1};
    }
    const char *p = write_ini("[sec]\nk0 = 0.5\nk255 = 0.25\n");
    ck_assert_int_eq(ufm_cfg_load_optional(p, table, 256, NULL, m.err, sizeof m.err), UFM_CFG_OK);
    ck_assert_str_eq(m.err, ""); /* emptied */
    ck_assert(many[0] == 0.5 && many[255] == 0.25);
    ck_assert_int_eq(ufm_cfg_load_optional(p, table, 257, NULL, m.err, sizeof m.err), UFM_CFG_E_TABLE);
    ck_assert_ptr_nonnull(strstr(m.err, "key table of 257 entries (at most 256)"));
    unlink(p); /* (write_ini reuses one path) */
    /* the first key missing is reported */
    const char *q = write_ini("[sec]\nk1 = 0.5\n");
    ck_assert_int_eq(ufm_cfg_load(q, table, 2, m.err, sizeof m.err), UFM_CFG_E_MISSING);
    ck_assert_ptr_nonnull(strstr(m.err, "[sec] k0 is missing"));
    unlink(q);
    /* an incomplete entry is refused even when the file sets it (nothing is stored through it) */
    ufm_cfg_key_t hole[2] = {table[0], {"sec", "k1", UFM_CFG_DOUBLE, NULL, 0, 1}};
    const char *r = write_ini("[sec]\nk0 = 0.5\nk1 = 0.5\n");
    ck_assert_int_eq(ufm_cfg_load(r, hole, 2, m.err, sizeof m.err), UFM_CFG_E_TABLE);
    ck_assert_ptr_nonnull(strstr(m.err, "entry 1 is incomplete"));
    unlink(r);
    /* ... a section or key name missing too */
    ufm_cfg_key_t nosec[1] = {{NULL, "k0", UFM_CFG_DOUBLE, &many[0], 0, 1}}, nokey[1] = {{"sec", NULL, UFM_CFG_DOUBLE, &many[0], 0, 1}};
    r = write_ini("[sec]\nk0 = 0.5\n");
    ck_assert_int_eq(ufm_cfg_load(r, nosec, 1, m.err, sizeof m.err), UFM_CFG_E_TABLE);
    ck_assert_int_eq(ufm_cfg_load(r, nokey, 1, m.err, sizeof m.err), UFM_CFG_E_TABLE);
    ck_assert_ptr_nonnull(strstr(m.err, "entry 0 is incomplete"));
    unlink(r);
    /* a number out of range names the range, low end first; one strtod cannot hold is no number */
    double dv = 0;
    ufm_cfg_key_t dk = {"sec", "d", UFM_CFG_DOUBLE, &dv, -2, 10};
    r = write_ini("[sec]\nd = 11\n");
    ck_assert_int_eq(ufm_cfg_load(r, &dk, 1, m.err, sizeof m.err), UFM_CFG_E_RANGE);
    ck_assert_msg(strstr(m.err, "line 2: [sec] d = 11 is outside [-2, 10]") != NULL, "%s", m.err);
    unlink(r);
    /* the first line garbage: a syntax error at line 1; two errors: the first is the one told */
    r = write_ini("garbage\n[sec]\nd = 1\n");
    ck_assert_int_eq(ufm_cfg_load(r, &dk, 1, m.err, sizeof m.err), UFM_CFG_E_SYNTAX);
    ck_assert_msg(strstr(m.err, "line 1: not 'key = value'") != NULL, "%s", m.err);
    unlink(r);
    r = write_ini("[sec]\nd = 11\nd = x\nzz = 1\n");
    ck_assert_int_eq(ufm_cfg_load(r, &dk, 1, m.err, sizeof m.err), UFM_CFG_E_RANGE);
    ck_assert_msg(strstr(m.err, "line 2: [sec] d = 11 is outside") != NULL, "%s", m.err);
    unlink(r);
    /* a number with a byte after it that is not ASCII (UTF-8 here) is no number */
    r = write_ini("[sec]\nd = 0.5\xc3\xa9\n");
    ck_assert_int_eq(ufm_cfg_load(r, &dk, 1, m.err, sizeof m.err), UFM_CFG_E_VALUE);
    unlink(r);
    static const char *const unheld[] = {"1e-400", "-1e-400", "1e400"};
    for (size_t i = 0; i < sizeof unheld / sizeof *unheld; ++i) {
        char t2[64];
        snprintf(t2, sizeof t2, "[sec]\nd = %s\n", unheld[i]);
        r = write_ini(t2);
        ck_assert_msg(ufm_cfg_load(r, &dk, 1, m.err, sizeof m.err) == UFM_CFG_E_VALUE, "%s taken: %s", unheld[i], m.err);
        ck_assert_ptr_nonnull(strstr(m.err, "is not a finite number"));
        unlink(r);
    }
    /* INT bounds */
    int iv = 0;
    const char *s = write_ini("[sec]\ni = 1e1\n");
    static const struct { double lo, hi; ufm_cfg_status_t st; } bounds[] = {
        {INT_MIN, INT_MAX, UFM_CFG_OK}, {-1e10, 10, UFM_CFG_E_TABLE}, {0, 1e10, UFM_CFG_E_TABLE},
        {(double)INT_MIN - 1, 10, UFM_CFG_E_TABLE}, {0, (double)INT_MAX + 1, UFM_CFG_E_TABLE}};
    for (size_t i = 0; i < sizeof bounds / sizeof *bounds; ++i) {
        ufm_cfg_key_t ik = {"sec", "i", UFM_CFG_INT, &iv, bounds[i].lo, bounds[i].hi};
        iv = 0;
        ck_assert_msg(ufm_cfg_load(s, &ik, 1, m.err, sizeof m.err) == bounds[i].st, "bounds %zu: %s", i, m.err);
        if (bounds[i].st == UFM_CFG_OK)
            ck_assert_int_eq(iv, 10);
        else
            ck_assert_ptr_nonnull(strstr(m.err, "[sec] i: integer bounds beyond int"));
    }
    unlink(s);
    /* booleans */
    static const struct { const char *word; int v; } words[] = {
        {"1", 1}, {"true", 1}, {"TRUE", 1}, {"Yes", 1}, {"on", 1}, {"ON", 1},
        {"0", 0}, {"false", 0}, {"False", 0}, {"no", 0}, {"NO", 0}, {"off", 0}, {"Off", 0}};
    for (size_t i = 0; i < sizeof words / sizeof *words; ++i) {
        char text[64];
        snprintf(text, sizeof text, "[sec]\nb = %s\n", words[i].word);
        int bv = !words[i].v;
        ufm_cfg_key_t bk = {"sec", "b", UFM_CFG_BOOL, &bv, 0, 1};
        const char *bp = write_ini(text);
        ck_assert_msg(ufm_cfg_load(bp, &bk, 1, m.err, sizeof m.err) == UFM_CFG_OK, "%s: %s", words[i].word, m.err);
        ck_assert_msg(bv == words[i].v, "%s read as %d", words[i].word, bv);
        unlink(bp);
    }
    /* strings: 127 characters with their end, not 128 */
    char sv[UFM_CFG_STRLEN];
    ufm_cfg_key_t sk = {"sec", "s", UFM_CFG_STRING, sv, 0, 0};
    char text[300], value[200];
    memset(value, 'v', 127);
    value[127] = '\0';
    snprintf(text, sizeof text, "[sec]\ns = %s\n", value);
    const char *sp = write_ini(text);
    memset(sv, 'X', sizeof sv);
    ck_assert_int_eq(ufm_cfg_load(sp, &sk, 1, m.err, sizeof m.err), UFM_CFG_OK);
    ck_assert_str_eq(sv, value);
    unlink(sp);
    sp = write_ini("[sec]\ns = ab\n");
    memset(sv, 'X', sizeof sv);
    ck_assert_int_eq(ufm_cfg_load(sp, &sk, 1, m.err, sizeof m.err), UFM_CFG_OK);
    ck_assert_str_eq(sv, "ab");
    unlink(sp);
    value[127] = 'v';
    value[128] = '\0';
    snprintf(text, sizeof text, "[sec]\ns = %s\n", value);
    sp = write_ini(text);
    ck_assert_int_eq(ufm_cfg_load(sp, &sk, 1, m.err, sizeof m.err), UFM_CFG_E_VALUE);
    ck_assert_ptr_nonnull(strstr(m.err, "line 2: [sec] s is longer than 127 characters"));
    unlink(sp);
    /* the same key name in two sections */
    double xa = 0, xb = 0;
    ufm_cfg_key_t two[2] = {{"a", "x", UFM_CFG_DOUBLE, &xa, 0, 10}, {"b", "x", UFM_CFG_DOUBLE, &xb, 0, 10}};
    const char *tp = write_ini("[b]\nx = 2\n[a]\nx = 1\n");
    ck_assert_int_eq(ufm_cfg_load(tp, two, 2, m.err, sizeof m.err), UFM_CFG_OK);
    ck_assert(xa == 1 && xb == 2);
    unlink(tp);
    /* the message: a path longer than the buffer truncates inside it */
    ck_assert_int_eq(ufm_cfg_load("/nonexistent/a/rather/long/path/to/ufm.ini", table, 1, m.err, 16), UFM_CFG_E_OPEN);
    ck_assert_int_eq((int)strlen(m.err), 15);
    ck_assert_int_eq(ufm_cfg_load("/nonexistent/ufm.ini", table, 1, m.err, sizeof m.err), UFM_CFG_E_OPEN);
    ck_assert_ptr_nonnull(strstr(m.err, "/nonexistent/ufm.ini: cannot open: "));
    for (int i = 0; i < 8; ++i)
        ck_assert(m.before[i] == 'x' && m.after[i] == 'x');
}
END_TEST

START_TEST(test_shipped_config_is_spec)
{
    ufm_arm_params_t p, s = ufm_spec_arm_params();
    char err[256];
    ufm_cfg_status_t st = ufm_arm_params_load(UFM_CONFIG_FILE, &p, err, sizeof err);
    ck_assert_msg(st == UFM_CFG_OK, "%s", err);
#define SAME(f) ck_assert_msg(fabs(p.f - s.f) <= 1e-4 * fabs(s.f), #f ": %g vs %g", p.f, s.f)
    SAME(l0); SAME(l1); SAME(l2); SAME(rho1); SAME(rho2); SAME(EI); SAME(m_tip); SAME(g);
    SAME(zeta[0]); SAME(zeta[1]); SAME(J_hub[0]); SAME(J_hub[1]); SAME(rho_f); SAME(C_D);
    SAME(C_M); SAME(D); SAME(A_d);
#undef SAME
    ck_assert_int_eq(p.water, s.water);
    ck_assert_int_eq(p.n_units, s.n_units);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("config");
    TCase *tc = tcase_create("loader");
    tcase_add_test(tc, test_good_file);
    tcase_add_loop_test(tc, test_bad_file, 0, (int)(sizeof bad / sizeof *bad));
    tcase_add_test(tc, test_missing_file);
    tcase_add_test(tc, test_optional_keys);
    tcase_add_test(tc, test_loader_edges);
    tcase_add_test(tc, test_shipped_config_is_spec);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
