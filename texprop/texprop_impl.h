/* Private helpers shared by the files of ins_texprop. */
#ifndef INS_TEXPROP_IMPL_H
#define INS_TEXPROP_IMPL_H

#include "ins_texprop.h"

#include <stdio.h>
#include <stdlib.h>

#define TEXPROP_ASSERT(c)                                                                   \
    do {                                                                                    \
        if (!(c)) {                                                                         \
            fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #c);      \
            abort();                                                                        \
        }                                                                                   \
    } while (0)

#endif
