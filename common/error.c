#include <string.h>

#include "parke/common.h"

const char *parke_strerror(int err)
{
    switch (err) {
    case 0:                     return "success";
    case PARKE_ERR_EOF:         return "end of stream";
    case PARKE_ERR_DATA:        return "invalid data";
    case PARKE_ERR_UNSUPPORTED: return "unsupported feature or version";
    case PARKE_ERR_LIMIT:       return "value past a limit";
    case PARKE_ERR_NOFACE:      return "no face found";
    }
    if (err < 0 && err > -4096)
        return strerror(-err);
    return "unknown error";
}
