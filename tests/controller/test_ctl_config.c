/* The controller's configuration loader on [fast] laws: law names (spaces or commas, any case)
 * become the bit mask the library tests with ufm_ctl_fast_on, "none" none; an unknown name, an
 * empty list or "none" beside a name is refused with a message naming the key. Its gain-section
 * parser and process keys refuse, each with a message naming the section and key: a value that
 * is not one or two finite numbers (three, text, nan, 1e999), the wrong arity for the key, an
 * unknown key, a key given twice, a key too long to be one of ours, a string value longer than its
 * buffer ([controller] can), a value the file has elsewhere
 * ([ctl] dt), telemetry_slots not a power of two, and a line longer than the parser takes. Each
 * case is config/ufm.ini with that one line changed. */
#define _DEFAULT_SOURCE /* mkstemp */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_config.h"
#include "ufm_check.h"

#ifndef UFM_CONFIG
#error "UFM_CONFIG must name config/ufm.ini"
#endif

/* config/ufm.ini with the first line of [@p section] that starts with @p prefix replaced by
 * @p text (which may hold two lines); the load's status. */
static ufm_cfg_status_t load_edit(const char *section, const char *prefix, const char *text, ufm_ctl_config_t *c,
                                  char *err, size_t n)
{
    FILE *in = fopen(UFM_CONFIG, "r");
    ck_assert_ptr_nonnull(in);
    char path[] = "/tmp/ufm_ctl_config_XXXXXX";
    const int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    FILE *out = fdopen(fd, "w");
    char line[1024], head[64];
    snprintf(head, sizeof head, "[%s]", section);
    int inside = 0, replaced = 0;
    while (fgets(line, sizeof line, in)) {
        if (line[0] == '[')
            inside = strncmp(line, head, strlen(head)) == 0;
        if (inside && !replaced && strncmp(line, prefix, strlen(prefix)) == 0) {
            fprintf(out, "%s\n", text);
            ++replaced;
        } else {
            fputs(line, out);
        }
    }
    fclose(in);
    fclose(out);
    ck_assert_msg(replaced == 1, "no line '%s' in [%s]", prefix, section);
    const ufm_cfg_status_t st = ufm_ctl_config_load(path, c, err, n);
    remove(path);
    return st;
}

/* config/ufm.ini with its "laws = ..." line replaced by "laws = @p value"; the load's status. */
static ufm_cfg_status_t load_with(const char *value, ufm_ctl_config_t *c, char *err, size_t n)
{
    char line[256];
    snprintf(line, sizeof line, "laws = %s", value);
    return load_edit("fast", "laws = ", line, c, err, n);
}

START_TEST(gain_sections_refused)
{
    static ufm_ctl_config_t c;
    char longkey[160], longline[400], longcan[180];
    memset(longkey, 'K', sizeof longkey - 8);
    snprintf(longkey + sizeof longkey - 8, 8, " = 1");
    snprintf(longline, sizeof longline, "C1 = 12.89%0300d", 0);
    snprintf(longcan, sizeof longcan, "can = socketcan:%0150d", 0);
    const struct {
        const char *section, *prefix, *text, *says;
        ufm_cfg_status_t st;
    } bad[] = {
        {"anfsmc", "C1 ", "C1 = 1 2 3", "[anfsmc] C1: expected one or two finite numbers", UFM_CFG_E_VALUE},
        {"anfsmc", "C1 ", "C1 = fast", "[anfsmc] C1: expected one or two finite numbers", UFM_CFG_E_VALUE},
        {"anfsmc", "C1 ", "C1 = nan", "[anfsmc] C1: expected one or two finite numbers", UFM_CFG_E_VALUE},
        {"anfsmc", "C1 ", "C1 = 1e999", "[anfsmc] C1: expected one or two finite numbers", UFM_CFG_E_VALUE},
        {"obs", "L ", "L = 15 16", "[obs] L: wrong number of values", UFM_CFG_E_VALUE},
        {"anfsmc", "C1 ", "C99 = 1", "[anfsmc] C99: no such controller parameter", UFM_CFG_E_UNKNOWN},
        {"anfsmc", "C2 ", "C2 = 13 13\nC2 = 14 14", "[anfsmc] C2: given twice", UFM_CFG_E_DUPLICATE},
        {"anfsmc", "C1 ", longkey, "too long", UFM_CFG_E_UNKNOWN},
        {"ctl", "law ", "dt = 0.001", "[ctl] dt: comes from [timing] rate_hz", UFM_CFG_E_UNKNOWN},
        {"controller", "telemetry_slots", "telemetry_slots = 1000", "telemetry_slots = 1000 is not a power of two",
         UFM_CFG_E_VALUE},
        {"anfsmc", "C1 ", longline, "not 'key = value'", UFM_CFG_E_SYNTAX},
        {"controller", "can ", longcan, "[controller] can is longer than 127 characters", UFM_CFG_E_VALUE},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        char err[512] = "";
        const ufm_cfg_status_t st = load_edit(bad[i].section, bad[i].prefix, bad[i].text, &c, err, sizeof err);
        printf("[%s] '%.40s': %d %s\n", bad[i].section, bad[i].text, st, err);
        ck_assert_msg(st == bad[i].st, "[%s] %.40s: status %d, want %d (%s)", bad[i].section, bad[i].text, st,
                      bad[i].st, err);
        ck_assert_msg(strstr(err, bad[i].says) != NULL, "'%s' does not say '%s'", err, bad[i].says);
    }
    /* and the same file unchanged loads */
    char err[512] = "";
    ck_assert_int_eq(load_edit("anfsmc", "C1 ", "C1 = 12.89 12.89", &c, err, sizeof err), UFM_CFG_OK);
    ck_assert_double_eq(c.ctl.anfsmc.C1[1], 12.89);
}
END_TEST

START_TEST(laws_by_name)
{
    static ufm_ctl_config_t c;
    char err[512] = "";
    ck_assert_int_eq(load_with("ANFSMC", &c, err, sizeof err), UFM_CFG_OK);
    ck_assert_int_eq(c.ctl.fast.laws, 1 << UFM_CTL_ANFSMC);
    c.ctl.law = UFM_CTL_ANFSMC;
    ck_assert_int_eq(ufm_ctl_fast_on(&c.ctl), 1);
    c.ctl.law = UFM_CTL_NFSMC;
    ck_assert_int_eq(ufm_ctl_fast_on(&c.ctl), 0);
    ck_assert_int_eq(load_with("nfsmc, ANFSMC  IFTSMC", &c, err, sizeof err), UFM_CFG_OK);
    ck_assert_int_eq(c.ctl.fast.laws, (1 << UFM_CTL_ANFSMC) | (1 << UFM_CTL_NFSMC) | (1 << UFM_CTL_IFTSMC));
    ck_assert_int_eq(load_with("none", &c, err, sizeof err), UFM_CFG_OK);
    ck_assert_int_eq(c.ctl.fast.laws, 0);
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        c.ctl.law = law;
        ck_assert_int_eq(ufm_ctl_fast_on(&c.ctl), 0);
    }
    /* and fast.enabled = 0 turns it off for a law in the list */
    ck_assert_int_eq(load_with("ANFSMC", &c, err, sizeof err), UFM_CFG_OK);
    c.ctl.law = UFM_CTL_ANFSMC;
    c.ctl.fast.enabled = 0;
    ck_assert_int_eq(ufm_ctl_fast_on(&c.ctl), 0);
}
END_TEST

START_TEST(laws_refused)
{
    static ufm_ctl_config_t c;
    const char *bad[] = {"ANFSMCX", "none ANFSMC", "", "ANFSMC SMC"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        char err[512] = "";
        const ufm_cfg_status_t st = load_with(bad[i], &c, err, sizeof err);
        printf("laws = '%s': %s\n", bad[i], err);
        ck_assert_int_eq(st, UFM_CFG_E_VALUE);
        ck_assert_ptr_nonnull(strstr(err, "[fast] laws"));
    }
}
END_TEST

/* Every law, by its name, runs on the shipped configuration: its gains are all there and valid,
 * and the name round-trips (CTPD included: the baseline). */
START_TEST(every_law_runs_on_the_shipped_config)
{
    static ufm_ctl_config_t c;
    char err[512] = "";
    ck_assert_msg(ufm_ctl_config_load(UFM_CONFIG, &c, err, sizeof err) == UFM_CFG_OK, "%s", err);
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        ck_assert_int_eq(ufm_ctl_law_parse(ufm_ctl_law_name(law)), law);
        c.ctl.law = law;
        char msg[256] = "";
        ck_assert_msg(ufm_ctl_params_validate(&c.ctl, msg, sizeof msg) == UFM_CTL_OK, "%s: %s",
                      ufm_ctl_law_name(law), msg);
    }
    ck_assert_int_eq(ufm_ctl_law_parse("ctpd"), UFM_CTL_CTPD);
    ck_assert_int_eq(ufm_ctl_law_parse("PID"), -1);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ctl_config");
    TCase *tc = tcase_create("fast_laws");
    tcase_add_test(tc, laws_by_name);
    tcase_add_test(tc, laws_refused);
    tcase_add_test(tc, every_law_runs_on_the_shipped_config);
    tcase_add_test(tc, gain_sections_refused);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
