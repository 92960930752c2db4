/* Status codes of the model library (errors are values, never exits or globals). */
#ifndef UFM_MODEL_STATUS_H
#define UFM_MODEL_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/** Result of every fallible model-library function. */
typedef enum {
    UFM_MODEL_OK = 0,         /**< success */
    UFM_MODEL_EINVAL = 1,     /**< a parameter or argument is out of range, NULL or not finite */
    UFM_MODEL_ENOROOT = 2,    /**< the mode-shape frequency equation did not yield its roots */
    UFM_MODEL_ESINGULAR = 3,  /**< a mass matrix is not symmetric positive definite */
    UFM_MODEL_ENONFINITE = 4, /**< a computed state or term is NaN or infinite */
    UFM_MODEL_ECARRIER = 5    /**< the carrier-motion callback failed */
} ufm_model_status_t;

/** Static text for a status code (never NULL). */
const char *ufm_model_strerror(ufm_model_status_t status);

#ifdef __cplusplus
}
#endif
#endif
