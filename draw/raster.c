/* The z-buffered triangle rasteriser and cameras (ins_draw.h). */
#include "ins_draw.h"

#include <assert.h>
#include <math.h>

uint8_t ins_draw_linear_to_srgb8(float v)
{
    if (!(v > 0))
        return 0;
    if (v >= 1)
        return 255;
    float s = v <= 0.0031308f ? 12.92f * v : 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
    return (uint8_t)lrintf(s * 255.0f);
}

float ins_draw_srgb8_to_linear(uint8_t c)
{
    float s = (float)c / 255.0f;
    return s <= 0.04045f ? s / 12.92f : powf((s + 0.055f) / 1.055f, 2.4f);
}

static void v3_sub(float *o, const float *a, const float *b)
{
    for (int i = 0; i < 3; i++)
        o[i] = a[i] - b[i];
}

static void v3_cross(float *o, const float *a, const float *b)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static float v3_dot(const float *a, const float *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static int v3_normalize(float *v)
{
    float n = sqrtf(v3_dot(v, v));
    if (!(n > 0))
        return 0;
    for (int i = 0; i < 3; i++)
        v[i] /= n;
    return 1;
}

void ins_draw_camera_look_at(ins_draw_camera *camera, const float eye[3], const float target[3],
                             const float up[3], int perspective, float scale, int width,
                             int height)
{
    assert(camera && eye && target && up);
    float back[3], right[3], u[3];
    v3_sub(back, eye, target);
    int ok = v3_normalize(back);
    v3_cross(right, up, back);
    ok &= v3_normalize(right);
    assert(ok && "look_at: eye == target or up parallel to the view direction");
    (void)ok;
    v3_cross(u, back, right);
    *camera = (ins_draw_camera){0};
    for (int i = 0; i < 3; i++) {
        camera->rotation[i] = right[i];
        camera->rotation[3 + i] = u[i];
        camera->rotation[6 + i] = back[i];
        camera->eye[i] = eye[i];
    }
    camera->perspective = perspective;
    camera->scale = scale;
    camera->cx = 0.5f * (float)width;
    camera->cy = 0.5f * (float)height;
}

void ins_draw_camera_frame_box(ins_draw_camera *camera, const float lo[3], const float hi[3],
                               const float from[3], int width, int height, float fill)
{
    assert(lo && hi && from);
    float c[3], d[3] = {from[0], from[1], from[2]}, r = 0;
    for (int i = 0; i < 3; i++) {
        c[i] = 0.5f * (lo[i] + hi[i]);
        r += 0.25f * (hi[i] - lo[i]) * (hi[i] - lo[i]);
    }
    r = sqrtf(r);
    if (!(r > 0))
        r = 1;
    int ok = v3_normalize(d);
    assert(ok && "frame_box: `from` is zero");
    (void)ok;
    float up[3] = {0, 1, 0};
    if (fabsf(d[1]) > 0.999f)
        up[1] = 0, up[2] = 1;
    float eye[3];
    for (int i = 0; i < 3; i++)
        eye[i] = c[i] + 2 * r * d[i];
    if (!(fill > 0))
        fill = 0.9f;
    float side = (float)(width < height ? width : height);
    ins_draw_camera_look_at(camera, eye, c, up, 0, fill * 0.5f * side / r, width, height);
}

/* Camera-space point. */
static void camera_space(const ins_draw_camera *cam, const float *p, float *c)
{
    float d[3];
    v3_sub(d, p, cam->eye);
    for (int i = 0; i < 3; i++)
        c[i] = v3_dot(cam->rotation + 3 * i, d);
}

int ins_draw_camera_project(const ins_draw_camera *camera, const float p[3], float xy[2],
                            float *depth)
{
    assert(camera && p && xy && depth);
    float c[3];
    camera_space(camera, p, c);
    float z = -c[2];
    if (camera->perspective) {
        float near = camera->near > 0 ? camera->near : 1e-3f;
        if (!(z >= near))
            return 0;
        xy[0] = camera->cx + camera->scale * c[0] / z;
        xy[1] = camera->cy - camera->scale * c[1] / z;
    } else {
        xy[0] = camera->cx + camera->scale * c[0];
        xy[1] = camera->cy - camera->scale * c[1];
    }
    *depth = z;
    return 1;
}

void ins_draw_depth_clear(float *depth, int width, int height)
{
    assert(depth || (size_t)width * (size_t)height == 0);
    for (size_t i = 0; i < (size_t)width * (size_t)height; i++)
        depth[i] = INFINITY;
}

void ins_draw_texture_sample(const ins_io_image8 *t, float u, float v, float rgb[3])
{
    assert(t && rgb && t->width > 0 && t->height > 0 && t->num_channels >= 3);
    if (!(fabsf(u) < 1e6f) || !(fabsf(v) < 1e6f)) /* NaN, infinite or absurd: no overflow */
        u = v = 0;
    float x = u * (float)t->width - 0.5f, y = v * (float)t->height - 0.5f;
    float fx = floorf(x), fy = floorf(y);
    float ax = x - fx, ay = y - fy;
    long x0 = (long)fx, y0 = (long)fy;
    rgb[0] = rgb[1] = rgb[2] = 0;
    for (int k = 0; k < 4; k++) {
        long xi = x0 + (k & 1), yi = y0 + (k >> 1);
        xi %= t->width;
        yi %= t->height;
        if (xi < 0)
            xi += t->width;
        if (yi < 0)
            yi += t->height;
        float w = ((k & 1) ? ax : 1 - ax) * ((k >> 1) ? ay : 1 - ay);
        const uint8_t *p = t->pixels + ((size_t)yi * (size_t)t->width + (size_t)xi) *
                                           (size_t)t->num_channels;
        for (int i = 0; i < 3; i++)
            rgb[i] += w * ins_draw_srgb8_to_linear(p[i]);
    }
}

size_t ins_draw_mesh_render(ins_io_image8 *image, float *depth, const ins_draw_camera *camera,
                            const ins_draw_mesh *mesh, const ins_draw_render_options *options)
{
    assert(image && depth && camera && mesh);
    assert(image->num_channels == 3 || image->num_channels == 4);
    assert(mesh->positions || mesh->num_vertices == 0);
    assert(mesh->faces || mesh->num_faces == 0);
    ins_draw_render_options o = options ? *options : (ins_draw_render_options){0};
    float ambient = o.ambient < 0 ? 0 : o.ambient > 0 ? o.ambient : 0.25f;
    float base[3] = {o.color[0], o.color[1], o.color[2]};
    if (!(base[0] > 0 || base[1] > 0 || base[2] > 0))
        base[0] = base[1] = base[2] = 0.7f;
    float light[3] = {o.light_dir[0], o.light_dir[1], o.light_dir[2]};
    int headlight = !v3_normalize(light);
    const int textured = mesh->uvs && mesh->texture;
    if (textured)
        assert(mesh->texture->width > 0 && mesh->texture->height > 0 &&
               mesh->texture->num_channels >= 3);
    const int W = image->width, H = image->height, C = image->num_channels;
    size_t writes = 0;

    for (size_t f = 0; f < mesh->num_faces; f++) {
        const uint32_t *tri = mesh->faces + 3 * f;
        float sx[3], sy[3], z[3], iz[3];
        const float *P[3];
        int visible = 1;
        for (int k = 0; k < 3; k++) {
            assert(tri[k] < mesh->num_vertices);
            P[k] = mesh->positions + 3 * (size_t)tri[k];
            float xy[2];
            visible &= ins_draw_camera_project(camera, P[k], xy, &z[k]);
            sx[k] = xy[0], sy[k] = xy[1];
            iz[k] = camera->perspective ? 1.0f / z[k] : 1.0f;
        }
        if (!visible)
            continue;
        float area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]);
        if (!(fabsf(area) > 1e-12f))
            continue;
        /* Face normal and the direction towards the camera. */
        float e1[3], e2[3], fn[3], to_cam[3];
        v3_sub(e1, P[1], P[0]);
        v3_sub(e2, P[2], P[0]);
        v3_cross(fn, e1, e2);
        if (camera->perspective) {
            for (int i = 0; i < 3; i++)
                to_cam[i] = camera->eye[i] - (P[0][i] + P[1][i] + P[2][i]) / 3.0f;
            v3_normalize(to_cam);
        } else {
            for (int i = 0; i < 3; i++)
                to_cam[i] = camera->rotation[6 + i];
        }
        if (o.cull_back && v3_dot(fn, to_cam) <= 0)
            continue;
        v3_normalize(fn);
        const float *l = headlight ? to_cam : light;

        float fx0 = fminf(sx[0], fminf(sx[1], sx[2])), fx1 = fmaxf(sx[0], fmaxf(sx[1], sx[2]));
        float fy0 = fminf(sy[0], fminf(sy[1], sy[2])), fy1 = fmaxf(sy[0], fmaxf(sy[1], sy[2]));
        if (!(fx1 >= 0 && fy1 >= 0 && fx0 < (float)W && fy0 < (float)H))
            continue;
        int x0 = (int)fmaxf(0, floorf(fx0 - 0.5f)), x1 = (int)fminf((float)(W - 1), ceilf(fx1));
        int y0 = (int)fmaxf(0, floorf(fy0 - 0.5f)), y1 = (int)fminf((float)(H - 1), ceilf(fy1));
        for (int y = y0; y <= y1; y++) {
            float py = (float)y + 0.5f;
            for (int x = x0; x <= x1; x++) {
                float px = (float)x + 0.5f;
                float b[3];
                b[0] = ((sx[1] - px) * (sy[2] - py) - (sy[1] - py) * (sx[2] - px)) / area;
                b[1] = ((sx[2] - px) * (sy[0] - py) - (sy[2] - py) * (sx[0] - px)) / area;
                b[2] = 1.0f - b[0] - b[1];
                if (b[0] < 0 || b[1] < 0 || b[2] < 0)
                    continue;
                /* Perspective-correct weights (orthographic: iz = 1). */
                float wsum = b[0] * iz[0] + b[1] * iz[1] + b[2] * iz[2];
                float w[3] = {b[0] * iz[0] / wsum, b[1] * iz[1] / wsum, b[2] * iz[2] / wsum};
                float d = camera->perspective ? 1.0f / wsum : b[0] * z[0] + b[1] * z[1] + b[2] * z[2];
                size_t pi = (size_t)y * (size_t)W + (size_t)x;
                if (!(d < depth[pi]))
                    continue;
                depth[pi] = d;
                float rgb[3] = {base[0], base[1], base[2]};
                if (textured) {
                    float uv[2] = {0, 0};
                    for (int k = 0; k < 3; k++)
                        for (int i = 0; i < 2; i++)
                            uv[i] += w[k] * mesh->uvs[2 * (size_t)tri[k] + i];
                    ins_draw_texture_sample(mesh->texture, uv[0], uv[1], rgb);
                } else if (mesh->colors) {
                    for (int i = 0; i < 3; i++)
                        rgb[i] = w[0] * mesh->colors[3 * (size_t)tri[0] + i] +
                                 w[1] * mesh->colors[3 * (size_t)tri[1] + i] +
                                 w[2] * mesh->colors[3 * (size_t)tri[2] + i];
                }
                float n[3] = {fn[0], fn[1], fn[2]};
                if (mesh->normals) {
                    for (int i = 0; i < 3; i++)
                        n[i] = w[0] * mesh->normals[3 * (size_t)tri[0] + i] +
                               w[1] * mesh->normals[3 * (size_t)tri[1] + i] +
                               w[2] * mesh->normals[3 * (size_t)tri[2] + i];
                    if (!v3_normalize(n))
                        for (int i = 0; i < 3; i++)
                            n[i] = fn[i];
                }
                if (v3_dot(n, to_cam) < 0)
                    for (int i = 0; i < 3; i++)
                        n[i] = -n[i];
                float lambert = fmaxf(0, v3_dot(n, l));
                float shade = ambient + (1 - ambient) * lambert;
                uint8_t *out = image->pixels + pi * (size_t)C;
                for (int i = 0; i < 3; i++)
                    out[i] = ins_draw_linear_to_srgb8(rgb[i] * shade);
                if (C == 4)
                    out[3] = 255;
                writes++;
            }
        }
    }
    return writes;
}
