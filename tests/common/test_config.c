/* The configuration loader is the single gate for bad configuration: each kind of mistake is
 * refused with a message that names the key, and the shipped config/ufm.ini holds SPEC's arm. */
#define _POSIX_C_SOURCE 200809L
#include <check.h>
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
    tcase_add_test(tc, test_shipped_config_is_spec);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
