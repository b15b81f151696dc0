/* Anti-aliased labels in the figure font (ins_draw.h): DejaVu Sans, found by fontconfig and
 * drawn by cairo's FreeType backend. The font is looked up once per process; its hinting
 * and anti-aliasing are fixed here, not taken from the user's fontconfig settings, so a
 * figure's pixels depend only on the font file and the library versions. */
#include "draw_impl.h"

#include <assert.h>
#include <cairo-ft.h>
#include <fontconfig/fontconfig.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define FIGURE_FONT "DejaVu Sans"

static struct {
    pthread_once_t once;
    cairo_font_face_t *face[2]; /* regular, bold */
    char family[128];
    int dejavu;
} font = {PTHREAD_ONCE_INIT, {NULL, NULL}, "", 0};

/* The font fontconfig matches for FIGURE_FONT at that weight, as a cairo face with
 * hinting off and grey anti-aliasing; NULL when fontconfig has no font at all. */
static cairo_font_face_t *font_face_load(int bold, char *family, size_t size)
{
    FcPattern *want = FcNameParse((const FcChar8 *)FIGURE_FONT);
    if (!want)
        return NULL;
    FcPatternAddInteger(want, FC_WEIGHT, bold ? FC_WEIGHT_BOLD : FC_WEIGHT_REGULAR);
    FcConfigSubstitute(NULL, want, FcMatchPattern);
    FcDefaultSubstitute(want);
    FcResult result;
    FcPattern *match = FcFontMatch(NULL, want, &result);
    FcPatternDestroy(want);
    FcChar8 *file = NULL, *name = NULL;
    if (!match || FcPatternGetString(match, FC_FILE, 0, &file) != FcResultMatch) {
        if (match)
            FcPatternDestroy(match);
        return NULL;
    }
    if (family && FcPatternGetString(match, FC_FAMILY, 0, &name) == FcResultMatch)
        snprintf(family, size, "%s", (const char *)name);
    /* Values in the matched pattern win over cairo's font options: these make the text
     * the same whatever the machine's fonts.conf says. */
    FcPatternDel(match, FC_HINTING);
    FcPatternDel(match, FC_HINT_STYLE);
    FcPatternDel(match, FC_ANTIALIAS);
    FcPatternDel(match, FC_RGBA);
    FcPatternDel(match, FC_AUTOHINT);
    FcPatternAddBool(match, FC_HINTING, FcFalse);
    FcPatternAddInteger(match, FC_HINT_STYLE, FC_HINT_NONE);
    FcPatternAddBool(match, FC_ANTIALIAS, FcTrue);
    FcPatternAddInteger(match, FC_RGBA, FC_RGBA_NONE);
    FcPatternAddBool(match, FC_AUTOHINT, FcFalse);
    cairo_font_face_t *face = cairo_ft_font_face_create_for_pattern(match);
    FcPatternDestroy(match); /* the face keeps its own reference */
    if (cairo_font_face_status(face) != CAIRO_STATUS_SUCCESS) {
        cairo_font_face_destroy(face);
        return NULL;
    }
    return face;
}

/* At exit: the faces, cairo's font caches, then fontconfig's configuration, so that leak
 * checkers (ASan's, valgrind's) see nothing left; fontconfig 2.14 loses track of a few
 * blocks of its parsed configuration until FcFini. Drawing must be over by then. */
static void font_release(void)
{
    for (int i = 0; i < 2; i++) {
        if (font.face[i])
            cairo_font_face_destroy(font.face[i]);
        font.face[i] = NULL;
    }
    cairo_debug_reset_static_data();
    FcFini();
}

static void font_init(void)
{
    atexit(font_release);
    if (FcInit()) {
        font.face[0] = font_face_load(0, font.family, sizeof font.family);
        font.face[1] = font_face_load(1, NULL, 0);
    }
    if (!font.face[0] || !font.face[1]) {
        for (int i = 0; i < 2; i++) {
            if (font.face[i])
                cairo_font_face_destroy(font.face[i]);
            /* without fonts cairo's toy face falls back to its built-in stroke font */
            font.face[i] = cairo_toy_font_face_create("sans-serif", CAIRO_FONT_SLANT_NORMAL,
                                                      i ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
        }
        snprintf(font.family, sizeof font.family, "cairo built-in");
    }
    font.dejavu = !strcasecmp(font.family, FIGURE_FONT);
    if (!font.dejavu)
        fprintf(stderr, "ins: warning: font '%s' not found (Debian package fonts-dejavu-core); "
                        "figure text uses '%s'\n", FIGURE_FONT, font.family);
}

const char *ins_draw_font_family(void)
{
    pthread_once(&font.once, font_init);
    return font.family;
}

int ins_draw_font_is_dejavu(void)
{
    pthread_once(&font.once, font_init);
    return font.dejavu;
}

void draw_font_set(cairo_t *cr, double size, int bold)
{
    pthread_once(&font.once, font_init);
    cairo_set_font_face(cr, font.face[bold ? 1 : 0]);
    cairo_set_font_size(cr, size);
    cairo_font_options_t *o = cairo_font_options_create();
    cairo_font_options_set_antialias(o, CAIRO_ANTIALIAS_GRAY);
    cairo_font_options_set_hint_style(o, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(o, CAIRO_HINT_METRICS_OFF);
    cairo_set_font_options(cr, o);
    cairo_font_options_destroy(o);
}

ins_draw_label_style draw_label_style(const ins_draw_label_style *style)
{
    ins_draw_label_style s = style ? *style : (ins_draw_label_style){0};
    if (!(s.size > 0))
        s.size = 12;
    return s;
}

double draw_label_width(cairo_t *cr, const ins_draw_label_style *style, const char *text)
{
    assert(text);
    ins_draw_label_style s = draw_label_style(style);
    draw_font_set(cr, s.size, s.bold);
    cairo_text_extents_t e;
    cairo_text_extents(cr, text, &e);
    return e.x_advance;
}

double draw_label_height(cairo_t *cr, const ins_draw_label_style *style)
{
    ins_draw_label_style s = draw_label_style(style);
    draw_font_set(cr, s.size, s.bold);
    cairo_font_extents_t f;
    cairo_font_extents(cr, &f);
    return f.ascent + f.descent;
}

ins_draw_box draw_label(cairo_t *cr, double x, double y, const ins_draw_label_style *style, const char *text)
{
    assert(text);
    ins_draw_label_style s = draw_label_style(style);
    draw_font_set(cr, s.size, s.bold);
    cairo_font_extents_t f;
    cairo_font_extents(cr, &f);
    cairo_text_extents_t e;
    cairo_text_extents(cr, text, &e);
    const double w = e.x_advance, h = f.ascent + f.descent;
    const double shift = s.align == INS_DRAW_ALIGN_CENTER ? w / 2 : s.align == INS_DRAW_ALIGN_RIGHT ? w : 0;
    ins_draw_box box;
    cairo_save(cr);
    if (s.up) { /* reading upwards from `start`: ascent to the left, descent to the right */
        const double start = y + (s.align == INS_DRAW_ALIGN_LEFT ? 0 : s.align == INS_DRAW_ALIGN_CENTER ? w / 2 : w);
        box = (ins_draw_box){(int)floor(x), (int)floor(start - w), (int)ceil(x + h), (int)ceil(start)};
        cairo_translate(cr, x + f.ascent, start);
        cairo_rotate(cr, -M_PI / 2);
        cairo_move_to(cr, 0, 0);
    } else {
        box = (ins_draw_box){(int)floor(x - shift), (int)floor(y), (int)ceil(x - shift + w), (int)ceil(y + h)};
        cairo_move_to(cr, x - shift, y + f.ascent);
    }
    cairo_show_text(cr, text);
    cairo_restore(cr);
    return box;
}

/* ---- on ins_io_image8 ------------------------------------------------------------------ */

/* A context on a 1 x 1 surface, to measure text. */
static cairo_t *measure_context(cairo_surface_t **surface)
{
    *surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1);
    return cairo_create(*surface);
}

double ins_draw_label_width(const ins_draw_label_style *style, const char *text)
{
    cairo_surface_t *surface;
    cairo_t *cr = measure_context(&surface);
    double w = cairo_status(cr) == CAIRO_STATUS_SUCCESS ? draw_label_width(cr, style, text) : 0;
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
    return w;
}

double ins_draw_label_height(const ins_draw_label_style *style)
{
    cairo_surface_t *surface;
    cairo_t *cr = measure_context(&surface);
    double h = cairo_status(cr) == CAIRO_STATUS_SUCCESS ? draw_label_height(cr, style) : 0;
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
    return h;
}

ins_draw_box ins_draw_label(ins_io_image8 *image, double x, double y, const ins_draw_label_style *style,
                            const uint8_t rgb[3], const char *text)
{
    draw_check_image(image);
    assert(rgb && text);
    ins_draw_label_style s = draw_label_style(style);
    double w = ins_draw_label_width(&s, text), h = ins_draw_label_height(&s);
    double shift = s.align == INS_DRAW_ALIGN_CENTER ? w / 2 : s.align == INS_DRAW_ALIGN_RIGHT ? w : 0;
    /* Only the box the text can reach is copied to cairo and back (glyphs may overhang
     * their advance a little: a margin of half the size). */
    double m = 0.5 * s.size;
    double bx0 = s.up ? x : x - shift, by0 = s.up ? y + shift - w : y; /* up: its start - w */
    double bx1 = bx0 + (s.up ? h : w), by1 = by0 + (s.up ? w : h);
    draw_canvas c;
    ins_draw_box box = {(int)floor(bx0), (int)floor(by0), (int)ceil(bx1), (int)ceil(by1)};
    if (!draw_canvas_open(&c, image, (int)floor(bx0 - m), (int)floor(by0 - m), (int)ceil(bx1 + m),
                          (int)ceil(by1 + m), 1))
        return box;
    draw_set_rgb(c.cr, rgb);
    box = draw_label(c.cr, x, y, &s, text);
    draw_canvas_close(&c);
    return box;
}

/* Length of the longest prefix of text, at most n bytes, that ends on a UTF-8 boundary. */
static size_t utf8_prefix(const char *text, size_t n)
{
    while (n > 0 && ((unsigned char)text[n] & 0xc0) == 0x80)
        n--;
    return n;
}

const char *draw_label_fit(cairo_t *cr, char *buf, size_t size, const ins_draw_label_style *style,
                           const char *text, double max_width)
{
    assert(buf && size >= 8 && text);
    static const char ellipsis[] = "\xe2\x80\xa6"; /* U+2026 */
    snprintf(buf, size, "%s", text);
    if (draw_label_width(cr, style, buf) <= max_width)
        return buf;
    char trial[512];
    for (size_t n = utf8_prefix(buf, strlen(buf)); n > 0;) {
        n = utf8_prefix(buf, n - 1);
        if (n == 0 || n + sizeof ellipsis > sizeof trial || n + sizeof ellipsis > size)
            continue;
        memcpy(trial, buf, n);
        memcpy(trial + n, ellipsis, sizeof ellipsis);
        if (draw_label_width(cr, style, trial) <= max_width) {
            memcpy(buf, trial, n + sizeof ellipsis);
            return buf;
        }
    }
    snprintf(buf, size, "%s", ellipsis);
    return buf;
}

const char *ins_draw_label_fit(char *buf, size_t size, const ins_draw_label_style *style, const char *text,
                               double max_width)
{
    assert(buf && size >= 8 && text);
    cairo_surface_t *surface;
    cairo_t *cr = measure_context(&surface);
    if (cairo_status(cr) == CAIRO_STATUS_SUCCESS)
        draw_label_fit(cr, buf, size, style, text, max_width);
    else
        snprintf(buf, size, "%s", text);
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
    return buf;
}
