/* report.html: report.md rendered by cmark-gfm (its tables extension: the tables as
 * report.md has them, so the two never disagree) into tools/viewer/compare.html, with the
 * player's list of files, or without the player's part. */
#include "compare_report_html.h"

#include <assert.h>
#include <cmark-gfm-core-extensions.h>
#include <cmark-gfm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_io.h"

#include "compare_template.h" /* compare_template[]: tools/viewer/compare.html, NUL-terminated */

#define PLAYER_BEGIN "<!--@INS_PLAYER_BEGIN@-->"
#define PLAYER_END "<!--@INS_PLAYER_END@-->"
#define PLAYER_JSON "@INS_PLAYER_JSON@"
#define REPORT "@INS_REPORT@"

/* Markdown to HTML with GitHub's tables; raw HTML in the text is left out (the default,
 * "safe" rendering), so method names and paths cannot inject markup. */
static char *markdown_html(const char *md)
{
    cmark_gfm_core_extensions_ensure_registered();
    cmark_parser *parser = cmark_parser_new(CMARK_OPT_DEFAULT);
    if (!parser) return NULL;
    cmark_syntax_extension *table = cmark_find_syntax_extension("table");
    char *html = NULL;
    if (table && cmark_parser_attach_syntax_extension(parser, table)) {
        cmark_parser_feed(parser, md, strlen(md));
        cmark_node *doc = cmark_parser_finish(parser);
        if (doc) html = cmark_render_html(doc, CMARK_OPT_DEFAULT, cmark_parser_get_syntax_extensions(parser));
        cmark_node_free(doc);
    }
    cmark_parser_free(parser);
    return html;
}

/* A growing string. */
typedef struct {
    char *s;
    size_t n, cap;
    int failed;
} text;

static void put(text *t, const char *s, size_t n)
{
    if (t->failed) return;
    if (t->n + n + 1 > t->cap) {
        size_t cap = 2 * (t->n + n + 1);
        char *g = realloc(t->s, cap);
        if (!g) {
            t->failed = 1;
            return;
        }
        t->s = g, t->cap = cap;
    }
    memcpy(t->s + t->n, s, n);
    t->n += n;
    t->s[t->n] = '\0';
}

/* Copies tpl [from, to) with `mark` in it replaced by `with` (where mark occurs). */
static void put_filled(text *t, const char *from, const char *to, const char *mark, const char *with)
{
    const char *m = strstr(from, mark);
    if (m && m + strlen(mark) <= to) {
        put(t, from, (size_t)(m - from));
        put(t, with, strlen(with));
        from = m + strlen(mark);
    }
    put(t, from, (size_t)(to - from));
}

ins_status compare_report_html_write(const char *path, const char *report_md, const compare_player *p)
{
    const char *tpl = (const char *)compare_template, *end = tpl + strlen(tpl);
    const char *begin = strstr(tpl, PLAYER_BEGIN), *stop = strstr(tpl, PLAYER_END), *report = strstr(tpl, REPORT);
    assert(begin && stop && report && begin < stop && stop < report); /* the built-in template's marks */
    char *body = markdown_html(report_md);
    char *list = p ? compare_player_manifest_json(p) : NULL;
    if (!body || (p && !list)) {
        free(body), free(list);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    text t = {0};
    put(&t, tpl, (size_t)(begin - tpl));
    if (p) put_filled(&t, begin, stop + strlen(PLAYER_END), PLAYER_JSON, list);
    put_filled(&t, stop + strlen(PLAYER_END), end, REPORT, body);
    free(body), free(list);
    ins_status s = INS_OK;
    if (t.failed) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    else if (ins_io_atomic_write(path, t.s, t.n)) s = ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    free(t.s);
    return s;
}
