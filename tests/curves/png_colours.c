/* png_colours FILE.png [box=X0,Y0,X1,Y1] [RRGGBB|nonwhite ...]: prints "WIDTH HEIGHT" and
 * then, per colour, how many pixels have exactly it ("nonwhite": how many are not white),
 * counting inside the last box= given before it (half-open; the whole image before any).
 * For tests/curves/check_curves_cli.sh. Exit 1 if unreadable. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_io.h"

int main(int argc, char **argv)
{
    if (argc < 2) return fprintf(stderr, "usage: png_colours FILE.png [box=X0,Y0,X1,Y1] [RRGGBB|nonwhite ...]\n"), 2;
    ins_io_image8 im = {0};
    if (ins_io_png_read(argv[1], &im)) return fprintf(stderr, "%s\n", ins_io_last_error()), 1;
    printf("%d %d", im.width, im.height);
    int x0 = 0, y0 = 0, x1 = im.width, y1 = im.height;
    for (int k = 2; k < argc; k++) {
        if (!strncmp(argv[k], "box=", 4)) {
            if (sscanf(argv[k] + 4, "%d,%d,%d,%d", &x0, &y0, &x1, &y1) != 4)
                return fprintf(stderr, "png_colours: bad %s\n", argv[k]), 2;
            x0 = x0 < 0 ? 0 : x0, y0 = y0 < 0 ? 0 : y0;
            x1 = x1 > im.width ? im.width : x1, y1 = y1 > im.height ? im.height : y1;
            continue;
        }
        int nonwhite = !strcmp(argv[k], "nonwhite");
        unsigned long rgb = nonwhite ? 0xffffff : strtoul(argv[k][0] == '#' ? argv[k] + 1 : argv[k], NULL, 16);
        long n = 0;
        for (int y = y0; y < y1; y++)
            for (int x = x0; x < x1; x++) {
                const unsigned char *p = im.pixels + ((size_t)y * im.width + x) * im.num_channels;
                int same = p[0] == (rgb >> 16 & 255) && p[1] == (rgb >> 8 & 255) && p[2] == (rgb & 255);
                n += nonwhite ? !same : same;
            }
        printf(" %ld", n);
    }
    printf("\n");
    ins_io_image8_free(&im);
    return 0;
}
