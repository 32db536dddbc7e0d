/* tyndall view SCENE: the interactive viewer (GLFW, OpenGL 4.5 core), rendering through
 * the same library calls as `tyndall render`, then tyn_renderer_present into the window,
 * with automatic exposure, a text overlay (view_overlay.c) and live controls of the
 * medium and the lights. A script of frame-numbered events (--script) drives it without
 * a person, for tests. */
#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stb_image_write.h>

#include "cli.h"
#include "tyndall/gl.h"
#include "tyndall/image.h"
#include "view_overlay.h"

static const char controls[] =
    "  mouse left drag   orbit the camera around its target\n"
    "  mouse right drag  pan;  wheel: zoom;  W A S D: fly\n"
    "  Tab               select the next light\n"
    "  arrows, PgUp/PgDn move the selected light in x, z and y; a sun: turn it (azimuth, elevation)\n"
    "  Y U               its intensity x0.8 / x1.25;  C: its colour (white, warm, cool, red, green, blue)\n"
    "  J K               a spot's cone: outer half-angle -2 / +2 degrees, the inner in proportion\n"
    "                    (editing a light pauses the animation)\n"
    "  1 2 3             classic | scatter | full;  I: indirect single scattering on/off\n"
    "  4 5               the baselines: ray marching (64 steps) | froxels (160x90x64)\n"
    "  + -               extinction x1.25 / x0.8;  [ ]: albedo -0.05 / +0.05\n"
    "  , .               phase asymmetry g -0.05 / +0.05 (Henyey-Greenstein; the tables are rebuilt)\n"
    "  9 0               exposure half a stop down / up;  X: automatic exposure on / off\n"
    "  O                 the overlay: mode, frame and pass times, medium, the selected light, exposure\n"
    "  F1 or H           this help on screen (and on stdout);  T: print the frame's timing\n"
    "  Space             play / pause the scene's animation;  P: screenshot as shown (tyndall-view-NNNN.png)\n"
    "  Esc               quit\n";

#define TYN_VIEW_DEG (3.14159265358979323846 / 180.0)

/* the mode's name, and the baselines' parameters the viewer runs them with */
static const char *mode_name(tyn_render_mode m)
{
    return m == TYN_MODE_RAYMARCH ? "raymarch-64" : m == TYN_MODE_FROXEL ? "froxel-160x90x64" : tyn_render_mode_name(m);
}

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall view SCENE [--width W --height H] [--exposure E|auto] [--overlay] [--cutoff E]\n"
            "                          [--shadows exact|sorted|map] [--shadow-map N] [--script FILE]\n"
            "\n"
            "Opens SCENE (a scene file, a glTF/OBJ/PLY file or a built-in scene) in a window and\n"
            "renders it in real time with the same renderer as `tyndall render`. The title bar\n"
            "shows fps, the frame time, the CPU's shadow-volume time, the mode and the medium;\n"
            "the overlay (O) more.\n"
            "\n"
            "%s\n"
            "  --width W, --height H   window size (default the scene's image size)\n"
            "  --exposure E     a fixed display exposure; auto (default): the log-average luminance\n"
            "                   to middle grey, the brightest 1 %% at most clipping, adapting over\n"
            "                   0.4 s as an eye does (keys 9 0 shift it, X holds it)\n"
            "  --overlay        start with the overlay shown\n"
            "  --cutoff E       each point and spot light only as far as it adds more than the\n"
            "                   radiance E to a pixel (docs/light-reach.md; default 0: everywhere)\n"
            "  --shadows M      how the volumetric shadows are found, as `tyndall render --shadows`:\n"
            "                   exact (default), sorted, map (each light's shadow map of --shadow-map\n"
            "                   N texels per side, default 1024: docs/shadow-map-volumes.md)\n"
            "  --script FILE    drive the viewer by events, one per line, FRAME ACTION [ARGS]:\n"
            "                   key NAME (1 2 3 4 5 9 0 i plus minus bracketleft bracketright comma\n"
            "                   period tab left right up down pageup pagedown space p w a s d h f1 t\n"
            "                   y u c j k x o escape), drag left|right DX DY, scroll DY, resize W H,\n"
            "                   screenshot FILE (.pfm: the linear radiance; .png: the window as\n"
            "                   shown, overlay included), state (print the parameters on stdout),\n"
            "                   quit; the session ends after the last event; automatic exposure\n"
            "                   then adapts by 1/30 s a frame, so that a session repeats exactly\n"
            "Without a display it stops with exit status 2: `tyndall render` is the headless path.\n",
            controls);
}

typedef struct script_event { int frame; char action[32], arg[1024]; double x, y; } script_event;

typedef struct viewer {
    const char *scene_name;
    tyn_scene scene;
    tyn_renderer *r;
    GLFWwindow *win;
    tyn_overlay *overlay;
    tyn_camera cam;
    double dist, yaw, pitch;        /* the camera around its target */
    tyn_render_mode mode;
    bool no_iss, playing, light_edited, medium_edited, phase_edited, quit, scripted;
    bool show_overlay, show_help;
    double time, g;
    tyn_medium medium;
    int selected, shots, colour;
    double exposure_fixed;          /* > 0: fixed (--exposure, or X); 0: automatic */
    float adapted, bias_stops;      /* automatic: the adapted exposure, and the keys' shift in stops */
    float exposure;                 /* what the frame is shown with */
    double last_frame_s;            /* for the adaptation's time step */
    char note[160];                 /* the last key's word, in the overlay */
    char pending_shot[64];          /* P: a screenshot of the frame being drawn */
    int fw, fh;                     /* the framebuffer's size */
    double mouse_x, mouse_y;
    int drag_button;
} viewer;

static void camera_from_angles(viewer *v)
{
    v->cam.position[0] = v->cam.target[0] + (float)(v->dist * cos(v->pitch) * sin(v->yaw));
    v->cam.position[1] = v->cam.target[1] + (float)(v->dist * sin(v->pitch));
    v->cam.position[2] = v->cam.target[2] + (float)(v->dist * cos(v->pitch) * cos(v->yaw));
}

static void angles_from_camera(viewer *v)
{
    double d[3];
    for (int i = 0; i < 3; i++) d[i] = v->cam.position[i] - v->cam.target[i];
    v->dist = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(v->dist > 0)) v->dist = 1;
    v->pitch = asin(fmax(-1.0, fmin(1.0, d[1] / v->dist)));
    v->yaw = atan2(d[0], d[2]);
}

static void orbit(viewer *v, double dx, double dy)
{
    v->yaw -= dx * 0.005;
    v->pitch = fmax(-1.5, fmin(1.5, v->pitch + dy * 0.005));
    camera_from_angles(v);
}

static void pan(viewer *v, double dx, double dy)
{
    double F[3], R[3], U[3];
    tyn_camera_basis(&v->cam, F, R, U);
    double s = v->dist * 0.002;
    for (int i = 0; i < 3; i++) {
        float m = (float)(-dx * s * R[i] + dy * s * U[i]);
        v->cam.position[i] += m;
        v->cam.target[i] += m;
    }
}

static void fly(viewer *v, double fwd, double side)
{
    double F[3], R[3], U[3];
    tyn_camera_basis(&v->cam, F, R, U);
    double s = 0.05 * v->dist;
    for (int i = 0; i < 3; i++) {
        float m = (float)(s * (fwd * F[i] + side * R[i]));
        v->cam.position[i] += m;
        v->cam.target[i] += m;
    }
}

static int selected_light(const viewer *v)
{
    int n = tyn_renderer_num_lights(v->r);
    return n > 0 ? v->selected % n : -1;
}

static void note(viewer *v, const char *text)
{
    snprintf(v->note, sizeof v->note, "%.150s", text);
    printf("view: %s\n", text);
    fflush(stdout);
}

/* the selected light through `edit`, then back into the renderer (pauses the animation) */
static void edit_light(viewer *v, void (*edit)(viewer *, tyn_light *, float), float amount)
{
    int i = selected_light(v);
    if (i < 0) { note(v, "the scene has no light to edit"); return; }
    tyn_light l = *tyn_renderer_light(v->r, i);
    edit(v, &l, amount);
    tyn_error err;
    if (!tyn_renderer_set_light(v->r, i, &l, &err)) { note(v, err.msg); return; }
    v->light_edited = true;
    v->playing = false;
}

static void light_move(viewer *v, tyn_light *l, float step, int axis)
{
    (void)v;
    if (l->type != TYN_LIGHT_DIRECTIONAL) { l->position[axis] += step; return; }
    /* a sun turns: towards it s = -direction, azimuth about y, elevation above the horizon */
    double sx = -l->direction[0], sy = -l->direction[1], sz = -l->direction[2];
    double az = atan2(sx, sz), el = asin(fmax(-1.0, fmin(1.0, sy)));
    if (axis == 0) az += step * (5.0 * TYN_VIEW_DEG / 0.1);   /* left / right: 5 degrees */
    else el = fmax(-89.0 * TYN_VIEW_DEG, fmin(89.0 * TYN_VIEW_DEG, el - step * (2.0 * TYN_VIEW_DEG / 0.1))); /* up / down: 2 */
    l->direction[0] = (float)(-cos(el) * sin(az));
    l->direction[1] = (float)(-sin(el));
    l->direction[2] = (float)(-cos(el) * cos(az));
}
static void light_move_x(viewer *v, tyn_light *l, float step) { light_move(v, l, step, 0); }
static void light_move_y(viewer *v, tyn_light *l, float step) { light_move(v, l, step, 1); }
static void light_move_z(viewer *v, tyn_light *l, float step) { light_move(v, l, step, 2); }

static void light_scale(viewer *v, tyn_light *l, float factor)
{
    (void)v;
    for (int c = 0; c < 3; c++) l->intensity[c] = fminf(l->intensity[c] * factor, 1e20f);
}

/* the next colour of the list at the same luminance (Rec. 709 weights) */
static void light_colour(viewer *v, tyn_light *l, float unused)
{
    (void)unused;
    static const float colours[][3] = {{1, 1, 1}, {1, 0.72f, 0.42f}, {0.75f, 0.85f, 1}, {1, 0.15f, 0.1f}, {0.2f, 1, 0.25f}, {0.2f, 0.35f, 1}};
    static const char *names[] = {"white", "warm", "cool", "red", "green", "blue"};
    int n = (int)(sizeof colours / sizeof colours[0]);
    v->colour = (v->colour + 1) % n;
    const float *k = colours[v->colour];
    double y = 0.2126 * l->intensity[0] + 0.7152 * l->intensity[1] + 0.0722 * l->intensity[2];
    double yk = 0.2126 * k[0] + 0.7152 * k[1] + 0.0722 * k[2];
    if (!(y > 0)) y = 1;
    for (int c = 0; c < 3; c++) l->intensity[c] = (float)(k[c] * y / yk);
    char t[64];
    snprintf(t, sizeof t, "light colour %s", names[v->colour]);
    note(v, t);
}

static void light_cone(viewer *v, tyn_light *l, float step)
{
    if (l->type != TYN_LIGHT_SPOT) { note(v, "J K: the selected light is not a spot"); return; }
    float outer = fmaxf(1.0f, fminf(90.0f, l->outer_cone_deg + step));
    l->inner_cone_deg = l->outer_cone_deg > 0 ? l->inner_cone_deg * outer / l->outer_cone_deg : 0;
    l->outer_cone_deg = outer;
}

static void set_phase(viewer *v, double g)
{
    tyn_error err;
    g = fmax(-0.95, fmin(0.95, g));
    if (tyn_renderer_set_phase(v->r, &(tyn_phase_desc){.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = g}, &err)) {
        v->g = g;
        v->phase_edited = true;
    } else fprintf(stderr, "tyndall view: %s\n", err.msg);
}

static void print_state(const viewer *v)
{
    printf("state: mode %s iss %s extinction %.6g %.6g %.6g albedo %.6g %.6g %.6g g %.4g time %.3f lights %d exposure %s %.4g\n",
           mode_name(v->mode), v->no_iss ? "off" : "on", v->medium.extinction[0], v->medium.extinction[1],
           v->medium.extinction[2], v->medium.albedo[0], v->medium.albedo[1], v->medium.albedo[2], v->g, v->time,
           tyn_renderer_num_lights(v->r), v->exposure_fixed > 0 ? "fixed" : "auto", v->exposure);
    int i = selected_light(v);
    if (i >= 0) {
        const tyn_light *l = tyn_renderer_light(v->r, i);
        printf("state: light %d position %.6g %.6g %.6g direction %.4g %.4g %.4g intensity %.6g %.6g %.6g cone %.4g %.4g\n", i,
               l->position[0], l->position[1], l->position[2], l->direction[0], l->direction[1], l->direction[2],
               l->intensity[0], l->intensity[1], l->intensity[2], l->inner_cone_deg, l->outer_cone_deg);
    }
    fflush(stdout);
}

/* what the overlay shows: the mode, the frame's and the passes' times, the medium, the
 * selected light and the exposure (ASCII only: the font has nothing else) */
static void overlay_text(const viewer *v, char *t, size_t cap)
{
    tyn_frame_timing ft = tyn_renderer_timing(v->r);
    size_t n = 0;
#define OUT(...) (n += (size_t)snprintf(t + n, n < cap ? cap - n : 0, __VA_ARGS__))
    OUT("%s  |  %s, ISS %s%s\n", v->scene_name, mode_name(v->mode), v->no_iss ? "off" : "on",
        v->playing ? "  |  playing" : "");
    OUT("frame %.1f ms (%.1f fps): CPU shadow volumes %.2f ms (%d lights rebuilt, %d reused)\n", ft.frame_ms,
        ft.frame_ms > 0 ? 1000.0 / ft.frame_ms : 0.0, ft.cpu_volumes_ms, ft.volumes_rebuilt, ft.volumes_reused);
    OUT("GPU: surfaces %.2f ms, shadow volumes %.2f ms, lights %.2f ms (%d in-scattering tables built, %d kept)\n",
        ft.gpu_surface_ms, ft.gpu_shadow_ms, ft.gpu_light_ms, ft.tables_built, ft.tables_kept);
    if (v->scene.has_medium)
        OUT("medium: extinction %.4g %.4g %.4g /m, albedo %.3g %.3g %.3g, phase %s g %.2f\n", v->medium.extinction[0],
            v->medium.extinction[1], v->medium.extinction[2], v->medium.albedo[0], v->medium.albedo[1],
            v->medium.albedo[2], v->phase_edited ? "henyey-greenstein" : tyn_phase_type_name(v->scene.phase.type), v->g);
    else
        OUT("medium: none (clear air)\n");
    int i = selected_light(v);
    if (i >= 0) {
        const tyn_light *l = tyn_renderer_light(v->r, i);
        OUT("light %d of %d '%s' %s:", i + 1, tyn_renderer_num_lights(v->r), l->name[0] ? l->name : "-", tyn_light_type_name(l->type));
        if (l->type != TYN_LIGHT_DIRECTIONAL) OUT(" at (%.3g, %.3g, %.3g)", l->position[0], l->position[1], l->position[2]);
        if (l->type != TYN_LIGHT_POINT) OUT(" towards (%.3f, %.3f, %.3f)", l->direction[0], l->direction[1], l->direction[2]);
        OUT("\n    intensity (%.4g, %.4g, %.4g) %s", l->intensity[0], l->intensity[1], l->intensity[2],
            l->type == TYN_LIGHT_DIRECTIONAL ? "W/m^2" : "W/sr");
        if (l->type == TYN_LIGHT_SPOT) OUT(", cone %.1f-%.1f deg", l->inner_cone_deg, l->outer_cone_deg);
        OUT("\n");
    } else {
        OUT("no lights\n");
    }
    if (v->exposure_fixed > 0) OUT("exposure %.4g (fixed; X: automatic)\n", v->exposure);
    else OUT("exposure %.4g (automatic, %+.1f stops; X: hold)\n", v->exposure, v->bias_stops);
    if (v->note[0]) OUT("%s\n", v->note);
    OUT("O: overlay off   H: help");
#undef OUT
}

/* .pfm: the renderer's linear radiance; .png: the window's pixels as shown (exposure,
 * sRGB, overlay), read from the back buffer of the frame just drawn */
static bool screenshot(viewer *v, const char *path)
{
    int fw = v->fw, fh = v->fh;
    bool ok;
    if (tyn_image_format_is_png(path)) {
        unsigned char *px = malloc((size_t)fw * fh * 3);
        ok = px && tyn_cli_make_parent_dirs(path);
        if (ok) {
            glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
            glReadBuffer(GL_BACK);
            glPixelStorei(GL_PACK_ALIGNMENT, 1);
            glReadPixels(0, 0, fw, fh, GL_RGB, GL_UNSIGNED_BYTE, px);
            stbi_flip_vertically_on_write(1); /* GL's rows run bottom to top */
            ok = stbi_write_png(path, fw, fh, 3, px, fw * 3) != 0;
            stbi_flip_vertically_on_write(0);
        }
        if (!ok) fprintf(stderr, "tyndall view: %s: cannot write the screenshot\n", path);
        free(px);
    } else {
        tyn_image img;
        tyn_error err;
        ok = tyn_renderer_read(v->r, &img, &err);
        if (!ok) fprintf(stderr, "tyndall view: %s\n", err.msg);
        else ok = tyn_cli_write_image("view", &img, path, v->exposure);
        tyn_image_release(&img);
    }
    if (ok) printf("screenshot: %s\n", path);
    return ok;
}

static void shift_exposure(viewer *v, float stops)
{
    if (v->exposure_fixed > 0) v->exposure_fixed = fmin(1e30, fmax(1e-30, v->exposure_fixed * exp2(stops)));
    else v->bias_stops = fmaxf(-20.0f, fminf(20.0f, v->bias_stops + stops));
}

static void key(viewer *v, int k)
{
    switch (k) {
    case GLFW_KEY_ESCAPE: v->quit = true; break;
    case GLFW_KEY_1: v->mode = TYN_MODE_CLASSIC; break;
    case GLFW_KEY_2: v->mode = TYN_MODE_SCATTER; break;
    case GLFW_KEY_3: v->mode = TYN_MODE_FULL; break;
    case GLFW_KEY_4: v->mode = TYN_MODE_RAYMARCH; break;
    case GLFW_KEY_5: v->mode = TYN_MODE_FROXEL; break;
    case GLFW_KEY_I: v->no_iss = !v->no_iss; break;
    case GLFW_KEY_EQUAL: case GLFW_KEY_KP_ADD: case GLFW_KEY_MINUS: case GLFW_KEY_KP_SUBTRACT:
    case GLFW_KEY_LEFT_BRACKET: case GLFW_KEY_RIGHT_BRACKET: {
        bool up = k == GLFW_KEY_EQUAL || k == GLFW_KEY_KP_ADD;
        for (int c = 0; c < 3; c++) {
            if (k == GLFW_KEY_LEFT_BRACKET || k == GLFW_KEY_RIGHT_BRACKET)
                v->medium.albedo[c] = fmax(0.0, fmin(1.0, v->medium.albedo[c] + (k == GLFW_KEY_RIGHT_BRACKET ? 0.05 : -0.05)));
            else
                v->medium.extinction[c] *= up ? 1.25 : 0.8;
        }
        v->medium_edited = true;
        break;
    }
    case GLFW_KEY_COMMA: set_phase(v, v->g - 0.05); break;
    case GLFW_KEY_PERIOD: set_phase(v, v->g + 0.05); break;
    case GLFW_KEY_TAB: v->selected++; break;
    case GLFW_KEY_LEFT: edit_light(v, light_move_x, -0.1f); break;
    case GLFW_KEY_RIGHT: edit_light(v, light_move_x, 0.1f); break;
    case GLFW_KEY_UP: edit_light(v, light_move_z, -0.1f); break;
    case GLFW_KEY_DOWN: edit_light(v, light_move_z, 0.1f); break;
    case GLFW_KEY_PAGE_UP: edit_light(v, light_move_y, 0.1f); break;
    case GLFW_KEY_PAGE_DOWN: edit_light(v, light_move_y, -0.1f); break;
    case GLFW_KEY_Y: edit_light(v, light_scale, 0.8f); break;
    case GLFW_KEY_U: edit_light(v, light_scale, 1.25f); break;
    case GLFW_KEY_C: edit_light(v, light_colour, 0); break;
    case GLFW_KEY_J: edit_light(v, light_cone, -2.0f); break;
    case GLFW_KEY_K: edit_light(v, light_cone, 2.0f); break;
    case GLFW_KEY_9: shift_exposure(v, -0.5f); break;
    case GLFW_KEY_0: shift_exposure(v, 0.5f); break;
    case GLFW_KEY_X:
        if (v->exposure_fixed > 0) { /* back to automatic, adapting from the fixed value */
            v->adapted = (float)(v->exposure_fixed / exp2(v->bias_stops));
            v->exposure_fixed = 0;
            note(v, "automatic exposure");
        } else {
            v->exposure_fixed = v->exposure;
            note(v, "exposure held");
        }
        break;
    case GLFW_KEY_O: v->show_overlay = !v->show_overlay; break;
    case GLFW_KEY_SPACE: v->playing = !v->playing; break;
    case GLFW_KEY_W: fly(v, 1, 0); break;
    case GLFW_KEY_S: fly(v, -1, 0); break;
    case GLFW_KEY_A: fly(v, 0, -1); break;
    case GLFW_KEY_D: fly(v, 0, 1); break;
    case GLFW_KEY_F1: case GLFW_KEY_H:
        v->show_help = !v->show_help;
        printf("tyndall view controls:\n%s", controls);
        fflush(stdout);
        break;
    case GLFW_KEY_T: {
        tyn_frame_timing t = tyn_renderer_timing(v->r);
        printf("timing: frame %.2f ms, CPU volumes %.2f ms, GPU surfaces %.2f ms, shadow volumes %.2f ms, lights %.2f ms\n",
               t.frame_ms, t.cpu_volumes_ms, t.gpu_surface_ms, t.gpu_shadow_ms, t.gpu_light_ms);
        fflush(stdout);
        break;
    }
    case GLFW_KEY_P: {
        snprintf(v->pending_shot, sizeof v->pending_shot, "tyndall-view-%04d.png", v->shots++); /* after this frame is drawn */
        break;
    }
    default: break;
    }
}

static void on_key(GLFWwindow *w, int k, int scancode, int action, int mods)
{
    (void)scancode;
    (void)mods;
    if (action == GLFW_PRESS || action == GLFW_REPEAT) key(glfwGetWindowUserPointer(w), k);
}

static void on_button(GLFWwindow *w, int button, int action, int mods)
{
    (void)mods;
    viewer *v = glfwGetWindowUserPointer(w);
    v->drag_button = action == GLFW_PRESS ? button : -1;
    glfwGetCursorPos(w, &v->mouse_x, &v->mouse_y);
}

static void on_cursor(GLFWwindow *w, double x, double y)
{
    viewer *v = glfwGetWindowUserPointer(w);
    if (v->drag_button == GLFW_MOUSE_BUTTON_LEFT) orbit(v, x - v->mouse_x, y - v->mouse_y);
    else if (v->drag_button == GLFW_MOUSE_BUTTON_RIGHT) pan(v, x - v->mouse_x, y - v->mouse_y);
    v->mouse_x = x;
    v->mouse_y = y;
}

static void on_scroll(GLFWwindow *w, double dx, double dy)
{
    (void)dx;
    viewer *v = glfwGetWindowUserPointer(w);
    v->dist = fmax(0.05, v->dist * pow(0.9, dy));
    camera_from_angles(v);
}

static int key_by_name(const char *n)
{
    static const struct { const char *name; int key; } names[] = {
        {"1", GLFW_KEY_1}, {"2", GLFW_KEY_2}, {"3", GLFW_KEY_3}, {"4", GLFW_KEY_4}, {"5", GLFW_KEY_5}, {"i", GLFW_KEY_I}, {"plus", GLFW_KEY_EQUAL},
        {"minus", GLFW_KEY_MINUS}, {"bracketleft", GLFW_KEY_LEFT_BRACKET}, {"bracketright", GLFW_KEY_RIGHT_BRACKET},
        {"comma", GLFW_KEY_COMMA}, {"period", GLFW_KEY_PERIOD}, {"tab", GLFW_KEY_TAB}, {"left", GLFW_KEY_LEFT},
        {"right", GLFW_KEY_RIGHT}, {"up", GLFW_KEY_UP}, {"down", GLFW_KEY_DOWN}, {"pageup", GLFW_KEY_PAGE_UP},
        {"pagedown", GLFW_KEY_PAGE_DOWN}, {"space", GLFW_KEY_SPACE}, {"p", GLFW_KEY_P}, {"w", GLFW_KEY_W},
        {"a", GLFW_KEY_A}, {"s", GLFW_KEY_S}, {"d", GLFW_KEY_D}, {"h", GLFW_KEY_H}, {"f1", GLFW_KEY_F1}, {"t", GLFW_KEY_T},
        {"y", GLFW_KEY_Y}, {"u", GLFW_KEY_U}, {"c", GLFW_KEY_C}, {"j", GLFW_KEY_J}, {"k", GLFW_KEY_K}, {"9", GLFW_KEY_9},
        {"0", GLFW_KEY_0}, {"x", GLFW_KEY_X}, {"o", GLFW_KEY_O}, {"escape", GLFW_KEY_ESCAPE}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(n, names[i].name)) return names[i].key;
    return -1;
}

/* reads the whole script first, so that a bad line stops before any window opens */
static script_event *read_script(const char *path, int *count)
{
    FILE *f = fopen(path, "r");
    if (!f) { fprintf(stderr, "tyndall view: %s: cannot open the script\n", path); return NULL; }
    script_event *ev = NULL;
    int n = 0, cap = 0, line = 0;
    char buf[1200];
    while (fgets(buf, sizeof buf, f)) {
        line++;
        char *p = buf + strspn(buf, " \t");
        if (*p == '#' || *p == '\n' || !*p) continue;
        if (n == cap) { cap = cap * 2 + 16; ev = realloc(ev, sizeof *ev * (size_t)cap); }
        script_event *e = &ev[n];
        memset(e, 0, sizeof *e);
        int used = 0;
        if (sscanf(p, "%d %31s %n", &e->frame, e->action, &used) < 2 || e->frame < 0) {
            fprintf(stderr, "tyndall view: %s:%d: expected FRAME ACTION [ARGS]\n", path, line);
            goto bad;
        }
        char *rest = p + used;
        rest[strcspn(rest, "\n")] = 0;
        snprintf(e->arg, sizeof e->arg, "%s", rest);
        bool ok = true;
        if (!strcmp(e->action, "key")) ok = key_by_name(e->arg) >= 0;
        else if (!strcmp(e->action, "drag")) {
            char b[16];
            ok = sscanf(e->arg, "%15s %lf %lf", b, &e->x, &e->y) == 3 && (!strcmp(b, "left") || !strcmp(b, "right"));
        } else if (!strcmp(e->action, "scroll")) ok = sscanf(e->arg, "%lf", &e->y) == 1;
        else if (!strcmp(e->action, "screenshot")) ok = tyn_image_format_known(e->arg);
        else if (!strcmp(e->action, "resize")) ok = sscanf(e->arg, "%lf %lf", &e->x, &e->y) == 2 && e->x >= 16 && e->y >= 16;
        else ok = !strcmp(e->action, "state") || !strcmp(e->action, "quit");
        if (!ok) {
            fprintf(stderr, "tyndall view: %s:%d: bad event '%s %s' (see 'tyndall view --help')\n", path, line, e->action, e->arg);
            goto bad;
        }
        n++;
    }
    fclose(f);
    *count = n;
    return ev ? ev : calloc(1, sizeof *ev);
bad:
    fclose(f);
    free(ev);
    return NULL;
}

/* false if the event failed (a screenshot that could not be written) */
static bool run_event(viewer *v, const script_event *e)
{
    if (!strcmp(e->action, "key")) key(v, key_by_name(e->arg));
    else if (!strcmp(e->action, "drag")) {
        if (e->arg[0] == 'l') orbit(v, e->x, e->y);
        else pan(v, e->x, e->y);
    } else if (!strcmp(e->action, "scroll")) {
        v->dist = fmax(0.05, v->dist * pow(0.9, e->y));
        camera_from_angles(v);
    } else if (!strcmp(e->action, "screenshot")) return screenshot(v, e->arg);
    else if (!strcmp(e->action, "state")) print_state(v);
    else if (!strcmp(e->action, "resize")) glfwSetWindowSize(v->win, (int)e->x, (int)e->y);
    else if (!strcmp(e->action, "quit")) v->quit = true;
    return true;
}

/* one frame on screen: the state into the renderer, draw, the automatic exposure from the
 * frame's radiance, present, the overlay or the help over it */
static bool draw_frame(viewer *v, tyn_error *err)
{
    if (!tyn_renderer_set_camera(v->r, &v->cam, err)) fprintf(stderr, "tyndall view: %s\n", err->msg);
    tyn_renderer_set_mode(v->r, v->mode, v->no_iss);
    if (v->scene.has_medium && !tyn_renderer_set_medium(v->r, &v->medium, err)) fprintf(stderr, "tyndall view: %s\n", err->msg);
    if (!tyn_renderer_draw(v->r, err)) return false;
    if (v->exposure_fixed > 0) {
        v->exposure = (float)v->exposure_fixed;
    } else {
        /* eye adaptation: read the radiance back (a stall, and at full size: the viewer is
         * a tool; an engine would reduce it on the GPU) */
        tyn_image img;
        if (!tyn_renderer_read(v->r, &img, err)) return false;
        double now = glfwGetTime();
        float dt = v->scripted ? 1.0f / 30.0f : (float)(now - v->last_frame_s);
        v->last_frame_s = now;
        v->adapted = tyn_exposure_adapt(v->adapted, tyn_image_auto_exposure(&img, 0), dt);
        v->exposure = v->adapted * exp2f(v->bias_stops);
        tyn_image_release(&img);
    }
    if (!tyn_renderer_present(v->r, 0, 0, 0, v->fw, v->fh, v->exposure, true, err)) return false;
    float scale = v->fh >= 700 ? 2.0f : 1.0f;
    if (v->show_help && v->overlay) {
        tyn_overlay_draw(v->overlay, "tyndall view: the controls (H or F1 closes this)", 8, 8, scale, v->fw, v->fh);
        tyn_overlay_draw_columns(v->overlay, controls, 20, 8, 8 + (int)(24 * scale), scale, v->fw, v->fh); /* keys, then what they do */
    } else if (v->show_overlay && v->overlay) {
        char t[2048];
        overlay_text(v, t, sizeof t);
        tyn_overlay_draw(v->overlay, t, 8, 8, scale, v->fw, v->fh);
    }
    return true;
}

int tyn_cmd_view(int argc, char **argv)
{
    viewer v = {.mode = TYN_MODE_FULL, .drag_button = -1};
    const char *script = NULL;
    int width = 0, height = 0;
    float cutoff = 0;
    tyn_shadow_method shadows = TYN_SHADOWS_EXACT;
    int map_size = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "--width") || !strcmp(a, "--height")) {
            if (!tyn_cli_parse_int("view", a, val, 16, 16384, a[2] == 'w' ? &width : &height)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--exposure")) {
            if (!tyn_cli_parse_exposure("view", a, val, &v.exposure_fixed)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--overlay")) {
            v.show_overlay = true;
        } else if (!strcmp(a, "--cutoff")) {
            if (!tyn_cli_parse_cutoff("view", a, val, &cutoff)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--shadows")) {
            if (!tyn_cli_parse_shadows("view", a, val, &shadows)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--shadow-map")) {
            if (!tyn_cli_parse_int("view", a, val, 16, 8192, &map_size)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--script")) {
            if (!val) { fprintf(stderr, "tyndall view: --script: expected a file name\n"); return TYN_EXIT_USAGE; }
            script = val;
            i++;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "tyndall view: unknown option '%s' (try 'tyndall view --help')\n", a);
            return TYN_EXIT_USAGE;
        } else if (!v.scene_name) {
            v.scene_name = a;
        } else {
            fprintf(stderr, "tyndall view: expected one scene, got '%s' and '%s'\n", v.scene_name, a);
            return TYN_EXIT_USAGE;
        }
    }
    if (!v.scene_name) { fprintf(stderr, "tyndall view: expected a scene (try 'tyndall view --help')\n"); return TYN_EXIT_USAGE; }
    int nev = 0, next_ev = 0;
    script_event *ev = NULL;
    if (script && !(ev = read_script(script, &nev))) return TYN_EXIT_USAGE;
    v.scripted = script != NULL;
    tyn_error err;
    if (!tyn_scene_open(v.scene_name, &v.scene, &err)) {
        fprintf(stderr, "tyndall view: %s\n", err.msg);
        free(ev);
        return TYN_EXIT_USAGE;
    }
    if (!glfwInit()) {
        fprintf(stderr, "tyndall view: no display: a window cannot be opened here (GLFW could not start); "
                        "`tyndall render` renders without one\n");
        tyn_scene_release(&v.scene);
        free(ev);
        return TYN_EXIT_USAGE;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    v.win = glfwCreateWindow(width ? width : v.scene.width, height ? height : v.scene.height, "tyndall view", NULL, NULL);
    if (!v.win) {
        fprintf(stderr, "tyndall view: no OpenGL 4.5 core window could be opened on this display; "
                        "`tyndall render` renders without one\n");
        glfwTerminate();
        tyn_scene_release(&v.scene);
        free(ev);
        return TYN_EXIT_USAGE;
    }
    glfwMakeContextCurrent(v.win);
    glfwSwapInterval(0);
    glfwSetWindowUserPointer(v.win, &v);
    glfwSetKeyCallback(v.win, on_key);
    glfwSetMouseButtonCallback(v.win, on_button);
    glfwSetCursorPosCallback(v.win, on_cursor);
    glfwSetScrollCallback(v.win, on_scroll);
    v.overlay = tyn_overlay_create(); /* without it the viewer runs, the overlay keys do nothing */
    v.cam = v.scene.camera;
    angles_from_camera(&v);
    v.medium = v.scene.medium;
    v.g = v.scene.phase.type == TYN_PHASE_HENYEY_GREENSTEIN ? v.scene.phase.g : 0.0;
    int rc = TYN_EXIT_OK;
    double last = glfwGetTime();
    v.last_frame_s = last;
    for (int frame = 0; !v.quit && !glfwWindowShouldClose(v.win); frame++) {
        int w, h;
        glfwGetFramebufferSize(v.win, &w, &h);
        if (w > 0 && h > 0 && (w != v.fw || h != v.fh)) { /* a new size: the same renderer, its tables kept */
            bool ok = v.r ? tyn_renderer_resize(v.r, w, h, &err)
                          : (v.r = tyn_renderer_create(&v.scene, &(tyn_renderer_desc){.width = w, .height = h, .mode = v.mode,
                                                                                     .no_iss = v.no_iss,
                                                                                     .radiance_cutoff = cutoff,
                                                                                     .shadows = shadows,
                                                                                     .baseline = {.shadow_map_size = map_size}},
                                                       &err)) != NULL;
            if (!ok) { fprintf(stderr, "tyndall view: %s\n", err.msg); rc = TYN_EXIT_FAIL; break; }
            v.fw = w;
            v.fh = h;
        }
        if (v.playing) {
            double now = glfwGetTime();
            v.time += now - last;
        }
        last = glfwGetTime();
        if (!v.light_edited) {
            tyn_renderer_set_time(v.r, (float)v.time);
            if (!v.medium_edited && tyn_renderer_medium(v.r)) v.medium = *tyn_renderer_medium(v.r);
        }
        while (next_ev < nev && ev[next_ev].frame < frame) next_ev++;
        bool drawn = false;
        while (next_ev < nev && ev[next_ev].frame == frame) {
            const script_event *e = &ev[next_ev++];
            if (!strcmp(e->action, "screenshot") || !strcmp(e->action, "state")) {
                /* the state as the events before it left it, drawn as it is shown */
                if (!draw_frame(&v, &err)) { fprintf(stderr, "tyndall view: %s\n", err.msg); rc = TYN_EXIT_FAIL; }
                drawn = true;
            }
            if (!run_event(&v, e)) rc = TYN_EXIT_FAIL;
        }
        if (!drawn && !draw_frame(&v, &err)) { fprintf(stderr, "tyndall view: %s\n", err.msg); rc = TYN_EXIT_FAIL; break; }
        if (v.pending_shot[0]) {
            screenshot(&v, v.pending_shot);
            v.pending_shot[0] = '\0';
        }
        glfwSwapBuffers(v.win);
        glfwPollEvents();
        tyn_frame_timing t = tyn_renderer_timing(v.r);
        char title[512];
        snprintf(title, sizeof title,
                 "tyndall view: %s | %.1f fps, %.1f ms: CPU volumes %.2f, GPU surfaces %.1f, shadows %.1f, lights %.1f | "
                 "%s, ISS %s | k %.3g albedo %.2f g %.2f | exposure %.3g | O: overlay, H: help",
                 v.scene.name, t.frame_ms > 0 ? 1000.0 / t.frame_ms : 0.0, t.frame_ms, t.cpu_volumes_ms, t.gpu_surface_ms,
                 t.gpu_shadow_ms, t.gpu_light_ms, mode_name(v.mode), v.no_iss ? "off" : "on", v.medium.extinction[0],
                 v.medium.albedo[0], v.g, v.exposure);
        glfwSetWindowTitle(v.win, title);
        if (nev > 0 && next_ev >= nev && !v.quit) v.quit = true; /* a script ends the session */
    }
    tyn_overlay_destroy(v.overlay);
    tyn_renderer_destroy(v.r);
    glfwDestroyWindow(v.win);
    glfwTerminate();
    tyn_scene_release(&v.scene);
    free(ev);
    return rc;
}
