/* Table-driven loading of the INI configuration (config/ufm.ini), on top of inih.
 *
 * A component describes the keys it owns in a table; ufm_cfg_load() fills them from the file and
 * is the single gate for configuration errors: every key of the table must be present exactly
 * once, numbers must parse completely, be finite and lie in the stated range, and a key the table
 * does not know inside a section the table owns is an error (so a typo is not silently ignored).
 * Sections the table does not mention belong to other components and are skipped.
 * Runs at start-up only; it allocates nothing itself (inih reads line by line).
 */
#ifndef UFM_CONFIG_H
#define UFM_CONFIG_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    UFM_CFG_DOUBLE, /**< dst is double*, range [min, max] */
    UFM_CFG_INT,    /**< dst is int*, range [min, max] */
    UFM_CFG_BOOL,   /**< dst is int*, accepts 0/1/true/false/yes/no/on/off */
    UFM_CFG_STRING  /**< dst is char[UFM_CFG_STRLEN] */
} ufm_cfg_type_t;

#define UFM_CFG_STRLEN 128

/** One configuration key: where it lives in the file, where it goes, what is allowed. */
typedef struct {
    const char *section;
    const char *key;
    ufm_cfg_type_t type;
    void *dst;
    double min, max; /**< inclusive bounds for DOUBLE and INT; ignored otherwise */
} ufm_cfg_key_t;

typedef enum {
    UFM_CFG_OK = 0,
    UFM_CFG_E_OPEN,      /**< file cannot be opened */
    UFM_CFG_E_SYNTAX,    /**< a line inih cannot parse */
    UFM_CFG_E_UNKNOWN,   /**< a key the owning table does not know */
    UFM_CFG_E_DUPLICATE, /**< a key given twice */
    UFM_CFG_E_VALUE,     /**< not a number / not finite / not a boolean / too long */
    UFM_CFG_E_RANGE,     /**< outside [min, max] */
    UFM_CFG_E_MISSING,   /**< a key of the table is absent */
    UFM_CFG_E_TABLE      /**< the table itself is malformed (programming error) */
} ufm_cfg_status_t;

/** Short text for a status code. */
const char *ufm_cfg_strerror(ufm_cfg_status_t st);

/**
 * Fill every key of @p keys from the INI file at @p path.
 * On failure returns the first error found and writes a one-line message naming the file, line,
 * section and key into @p err (if non-NULL); destinations of keys already read may be written.
 */
ufm_cfg_status_t ufm_cfg_load(const char *path, const ufm_cfg_key_t *keys, size_t n_keys,
                              char *err, size_t err_len);

/**
 * As ufm_cfg_load, for a section of departures from other values: every key may be absent (its
 * destination then keeps what it held), the other rules hold. @p present (n_keys entries, or
 * NULL) says which keys the file gave.
 */
ufm_cfg_status_t ufm_cfg_load_optional(const char *path, const ufm_cfg_key_t *keys, size_t n_keys,
                                       unsigned char *present, char *err, size_t err_len);

#ifdef __cplusplus
}
#endif
#endif
