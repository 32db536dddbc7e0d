/* tyndall view SCENE: the interactive viewer (GLFW, OpenGL 4.5 core), rendering through
 * the same library calls as `tyndall render`, then tyn_renderer_present into the window.
 * A script of frame-numbered events (--script) drives it without a person, for tests. */
#include <GLFW/glfw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "tyndall/gl.h"

static const char controls[] =
    "  mouse left drag   orbit the camera around its target\n"
    "  mouse right drag  pan;  wheel: zoom;  W A S D: fly\n"
    "  Tab               select the next light; arrows move it in x and z,\n"
    "                    PageUp / PageDown in y (moving a light pauses the animation)\n"
    "  1 2 3             classic | scatter | full;  I: indirect single scattering on/off\n"
    "  4 5               the baselines: ray marching (64 steps) | froxels (160x90x64)\n"
    "  + -               extinction x1.25 / x0.8;  [ ]: albedo -0.05 / +0.05\n"
    "  , .               phase asymmetry g -0.05 / +0.05 (Henyey-Greenstein; the tables are rebuilt)\n"
    "  Space             play / pause the scene's animation;  P: screenshot (tyndall-view-NNNN.png)\n"
    "  F1 or H           print these controls;  T: print the frame's timing;  Esc: quit\n";

static const char *mode_name(tyn_render_mode m)
{
    static const char *names[] = {"full", "classic", "scatter", "raymarch-64", "froxel-160x90x64"};
    return m >= 0 && m <= TYN_MODE_FROXEL ? names[m] : "?";
}

static void help(FILE *f)
{
    fprintf(f,
            "usage: tyndall view SCENE [--width W --height H] [--exposure E] [--script FILE]\n"
            "\n"
            "Opens SCENE (a scene file, a glTF/OBJ/PLY file or a built-in scene) in a window and\n"
            "renders it in real time with the same renderer as `tyndall render`. The title bar\n"
            "shows fps, the frame time, the CPU's shadow-volume time, the mode and the medium.\n"
            "\n"
            "%s\n"
            "  --width W, --height H   window size (default the scene's image size)\n"
            "  --exposure E     display exposure (default 1)\n"
            "  --script FILE    drive the viewer by events, one per line, FRAME ACTION [ARGS]:\n"
            "                   key NAME (1 2 3 i plus minus bracketleft bracketright comma period\n"
            "                   tab left right up down pageup pagedown space p w a s d h t),\n"
            "                   drag left|right DX DY, scroll DY, resize W H, screenshot FILE\n"
            "                   (.pfm linear, .png), state (print the parameters on stdout), quit;\n"
            "                   the session ends after the last event\n"
            "Without a display it stops with exit status 2: `tyndall render` is the headless path.\n",
            controls);
}

typedef struct script_event { int frame; char action[32], arg[1024]; double x, y; } script_event;

typedef struct viewer {
    const char *scene_name;
    tyn_scene scene;
    tyn_renderer *r;
    GLFWwindow *win;
    tyn_camera cam;
    double dist, yaw, pitch;        /* the camera around its target */
    tyn_render_mode mode;
    bool no_iss, playing, light_edited, medium_edited, phase_edited, quit;
    double time, g;
    tyn_medium medium;
    int selected, shots;
    float exposure;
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

static void move_light(viewer *v, int axis, float step)
{
    int n = tyn_renderer_num_lights(v->r);
    if (n == 0) return;
    tyn_light l = *tyn_renderer_light(v->r, v->selected % n);
    l.position[axis] += step;
    tyn_error err;
    tyn_renderer_set_light(v->r, v->selected % n, &l, &err);
    v->light_edited = true;
    v->playing = false;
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
    printf("state: mode %s iss %s extinction %.6g %.6g %.6g albedo %.6g %.6g %.6g g %.4g time %.3f lights %d\n",
           mode_name(v->mode),
           v->no_iss ? "off" : "on", v->medium.extinction[0], v->medium.extinction[1], v->medium.extinction[2],
           v->medium.albedo[0], v->medium.albedo[1], v->medium.albedo[2], v->g, v->time, tyn_renderer_num_lights(v->r));
    fflush(stdout);
}

static bool screenshot(viewer *v, const char *path)
{
    tyn_image img;
    tyn_error err;
    bool ok = tyn_renderer_read(v->r, &img, &err);
    if (!ok) fprintf(stderr, "tyndall view: %s\n", err.msg);
    else if ((ok = tyn_cli_write_image("view", &img, path, v->exposure))) printf("screenshot: %s\n", path);
    tyn_image_release(&img);
    return ok;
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
    case GLFW_KEY_LEFT: move_light(v, 0, -0.1f); break;
    case GLFW_KEY_RIGHT: move_light(v, 0, 0.1f); break;
    case GLFW_KEY_UP: move_light(v, 2, -0.1f); break;
    case GLFW_KEY_DOWN: move_light(v, 2, 0.1f); break;
    case GLFW_KEY_PAGE_UP: move_light(v, 1, 0.1f); break;
    case GLFW_KEY_PAGE_DOWN: move_light(v, 1, -0.1f); break;
    case GLFW_KEY_SPACE: v->playing = !v->playing; break;
    case GLFW_KEY_W: fly(v, 1, 0); break;
    case GLFW_KEY_S: fly(v, -1, 0); break;
    case GLFW_KEY_A: fly(v, 0, -1); break;
    case GLFW_KEY_D: fly(v, 0, 1); break;
    case GLFW_KEY_F1: case GLFW_KEY_H: printf("tyndall view controls:\n%s", controls); fflush(stdout); break;
    case GLFW_KEY_T: {
        tyn_frame_timing t = tyn_renderer_timing(v->r);
        printf("timing: frame %.2f ms, CPU volumes %.2f ms, GPU surfaces %.2f ms, shadow volumes %.2f ms, lights %.2f ms\n",
               t.frame_ms, t.cpu_volumes_ms, t.gpu_surface_ms, t.gpu_shadow_ms, t.gpu_light_ms);
        fflush(stdout);
        break;
    }
    case GLFW_KEY_P: {
        char path[64];
        snprintf(path, sizeof path, "tyndall-view-%04d.png", v->shots++);
        screenshot(v, path);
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
        {"a", GLFW_KEY_A}, {"s", GLFW_KEY_S}, {"d", GLFW_KEY_D}, {"h", GLFW_KEY_H}, {"t", GLFW_KEY_T}, {"escape", GLFW_KEY_ESCAPE}};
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

int tyn_cmd_view(int argc, char **argv)
{
    viewer v = {.mode = TYN_MODE_FULL, .exposure = 1, .drag_button = -1};
    const char *script = NULL;
    int width = 0, height = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { help(stdout); return TYN_EXIT_OK; }
        if (!strcmp(a, "--width") || !strcmp(a, "--height")) {
            if (!tyn_cli_parse_int("view", a, val, 16, 16384, a[2] == 'w' ? &width : &height)) return TYN_EXIT_USAGE;
            i++;
        } else if (!strcmp(a, "--exposure")) {
            double e;
            if (!tyn_cli_parse_double("view", a, val, &e)) return TYN_EXIT_USAGE;
            v.exposure = (float)e;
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
    v.cam = v.scene.camera;
    angles_from_camera(&v);
    v.medium = v.scene.medium;
    v.g = v.scene.phase.type == TYN_PHASE_HENYEY_GREENSTEIN ? v.scene.phase.g : 0.0;
    int rc = TYN_EXIT_OK, fw = 0, fh = 0;
    double last = glfwGetTime(), fps = 0;
    for (int frame = 0; !v.quit && !glfwWindowShouldClose(v.win); frame++) {
        int w, h;
        glfwGetFramebufferSize(v.win, &w, &h);
        if (w > 0 && h > 0 && (w != fw || h != fh)) { /* a new size: a new renderer, the same state */
            tyn_renderer *old = v.r;
            tyn_renderer_desc d = {.width = w, .height = h, .mode = v.mode, .no_iss = v.no_iss};
            v.r = tyn_renderer_create(&v.scene, &d, &err);
            if (!v.r) { fprintf(stderr, "tyndall view: %s\n", err.msg); rc = TYN_EXIT_FAIL; break; }
            if (old) {
                for (int i = 0; i < tyn_renderer_num_lights(old); i++) tyn_renderer_set_light(v.r, i, tyn_renderer_light(old, i), &err);
                /* the new renderer has the scene's phase function: only a phase changed
                 * with the keys needs its tables again */
                if (v.phase_edited) set_phase(&v, v.g);
                tyn_renderer_destroy(old);
            }
            fw = w;
            fh = h;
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
        if (!tyn_renderer_set_camera(v.r, &v.cam, &err)) fprintf(stderr, "tyndall view: %s\n", err.msg);
        tyn_renderer_set_mode(v.r, v.mode, v.no_iss);
        if (v.scene.has_medium && !tyn_renderer_set_medium(v.r, &v.medium, &err)) fprintf(stderr, "tyndall view: %s\n", err.msg);
        while (next_ev < nev && ev[next_ev].frame < frame) next_ev++;
        bool drawn = false;
        while (next_ev < nev && ev[next_ev].frame == frame) {
            const script_event *e = &ev[next_ev++];
            if (!strcmp(e->action, "screenshot") || !strcmp(e->action, "state")) {
                /* the state as the events before it left it */
                if (!tyn_renderer_set_camera(v.r, &v.cam, &err)) fprintf(stderr, "tyndall view: %s\n", err.msg);
                tyn_renderer_set_mode(v.r, v.mode, v.no_iss);
                if (v.scene.has_medium) tyn_renderer_set_medium(v.r, &v.medium, &err);
                if (!tyn_renderer_draw(v.r, &err)) { fprintf(stderr, "tyndall view: %s\n", err.msg); rc = TYN_EXIT_FAIL; }
                drawn = true;
            }
            if (!run_event(&v, e)) rc = TYN_EXIT_FAIL;
        }
        if (!drawn && !tyn_renderer_draw(v.r, &err)) { fprintf(stderr, "tyndall view: %s\n", err.msg); rc = TYN_EXIT_FAIL; break; }
        if (!tyn_renderer_present(v.r, 0, 0, 0, fw, fh, v.exposure, true, &err)) {
            fprintf(stderr, "tyndall view: %s\n", err.msg);
            rc = TYN_EXIT_FAIL;
            break;
        }
        glfwSwapBuffers(v.win);
        glfwPollEvents();
        tyn_frame_timing t = tyn_renderer_timing(v.r);
        fps = t.frame_ms > 0 ? 1000.0 / t.frame_ms : 0;
        char title[512];
        snprintf(title, sizeof title,
                 "tyndall view: %s | %.1f fps, %.1f ms: CPU volumes %.2f, GPU surfaces %.1f, shadows %.1f, lights %.1f | "
                 "%s, ISS %s | k %.3g albedo %.2f g %.2f | F1: help",
                 v.scene.name, fps, t.frame_ms, t.cpu_volumes_ms, t.gpu_surface_ms, t.gpu_shadow_ms, t.gpu_light_ms,
                 mode_name(v.mode),
                 v.no_iss ? "off" : "on", v.medium.extinction[0], v.medium.albedo[0], v.g);
        glfwSetWindowTitle(v.win, title);
        if (nev > 0 && next_ev >= nev && !v.quit) v.quit = true; /* a script ends the session */
    }
    tyn_renderer_destroy(v.r);
    glfwDestroyWindow(v.win);
    glfwTerminate();
    tyn_scene_release(&v.scene);
    free(ev);
    return rc;
}
