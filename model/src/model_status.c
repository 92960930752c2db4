#include "ufm/model_status.h"

const char *ufm_model_strerror(ufm_model_status_t status)
{
    switch (status) {
    case UFM_MODEL_OK: return "ok";
    case UFM_MODEL_EINVAL: return "invalid parameter or argument";
    case UFM_MODEL_ENOROOT: return "mode frequency equation: roots not bracketed";
    case UFM_MODEL_ESINGULAR: return "mass matrix not symmetric positive definite";
    case UFM_MODEL_ENONFINITE: return "non-finite state or model term";
    case UFM_MODEL_ECARRIER: return "carrier motion callback failed";
    }
    return "unknown model status";
}
