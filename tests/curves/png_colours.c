/* png_colours FILE.png [RRGGBB ...]: prints "WIDTH HEIGHT" and then, per colour, how many
 * pixels have exactly it (for tests/curves/check_curves_cli.sh). Exit 1 if unreadable. */
#include <stdio.h>
#include <stdlib.h>

#include "ins_io.h"

int main(int argc, char **argv)
{
    if (argc < 2) return fprintf(stderr, "usage: png_colours FILE.png [RRGGBB ...]\n"), 2;
    ins_io_image8 im = {0};
    if (ins_io_png_read(argv[1], &im)) return fprintf(stderr, "%s\n", ins_io_last_error()), 1;
    printf("%d %d", im.width, im.height);
    for (int k = 2; k < argc; k++) {
        unsigned long rgb = strtoul(argv[k][0] == '#' ? argv[k] + 1 : argv[k], NULL, 16);
        long n = 0;
        for (size_t i = 0; i < (size_t)im.width * im.height; i++) {
            const unsigned char *p = im.pixels + i * im.num_channels;
            n += p[0] == (rgb >> 16 & 255) && p[1] == (rgb >> 8 & 255) && p[2] == (rgb & 255);
        }
        printf(" %ld", n);
    }
    printf("\n");
    ins_io_image8_free(&im);
    return 0;
}
