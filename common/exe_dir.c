#include <errno.h>
#include <string.h>
#include <unistd.h>

#include "exe_dir.h"

int parke_exe_dir(char *dir, size_t len)
{
    if (len < 2)
        return PARKE_ERR(ENAMETOOLONG);
    ssize_t n = readlink("/proc/self/exe", dir, len);
    if (n <= 0)
        return PARKE_ERR(ENOENT);
    if ((size_t)n >= len)        /* readlink truncates silently */
        return PARKE_ERR(ENAMETOOLONG);
    dir[n] = 0;
    char *slash = strrchr(dir, '/');
    if (!slash)
        return PARKE_ERR(ENOENT);
    *slash = 0;
    return 0;
}
