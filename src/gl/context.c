/* The headless context: EGL_PLATFORM_SURFACELESS_MESA (llvmpipe), else the first EGL
 * device (GPU drivers), an OpenGL 4.5 core debug context made current. */
#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <stdlib.h>

#include "gl/internal.h"

struct tyn_gl_headless { EGLDisplay display; EGLContext context; };

tyn_gl_headless *tyn_gl_headless_create(tyn_error *err)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display = (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    EGLDisplay d = EGL_NO_DISPLAY;
    if (get_display) d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    EGLint major, minor;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
        /* GPU drivers: the first EGL device */
        PFNEGLQUERYDEVICESEXTPROC query = (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
        EGLDeviceEXT dev[4];
        EGLint n = 0;
        if (get_display && query && query(4, dev, &n) && n > 0) d = get_display(EGL_PLATFORM_DEVICE_EXT, dev[0], NULL);
        if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
            tyn__set_error(err, "no headless OpenGL: neither EGL_PLATFORM_SURFACELESS_MESA nor an EGL device could be "
                                "initialised (EGL error 0x%x); install Mesa (libegl-mesa0, libgl1-mesa-dri)", eglGetError());
            return NULL;
        }
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        tyn__set_error(err, "EGL: desktop OpenGL is not available (error 0x%x)", eglGetError());
        eglTerminate(d);
        return NULL;
    }
    static const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                   EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                   EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE, EGL_NONE};
    EGLContext c = eglCreateContext(d, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attrs);
    if (c == EGL_NO_CONTEXT || !eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c)) {
        tyn__set_error(err, "EGL: cannot create an OpenGL 4.5 core context without a surface (error 0x%x)", eglGetError());
        eglTerminate(d);
        return NULL;
    }
    tyn_gl_headless *h = tyn__xmalloc(sizeof *h);
    h->display = d;
    h->context = c;
    return h;
}

void tyn_gl_headless_destroy(tyn_gl_headless *h)
{
    if (!h) return;
    eglMakeCurrent(h->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(h->display, h->context);
    eglTerminate(h->display);
    free(h);
}

const char *tyn_gl_renderer_string(void)
{
    const char *s = (const char *)glGetString(GL_RENDERER);
    return s ? s : "no current OpenGL context";
}
