/* The effect's shadow-map settings (docs/shadow-map-volumes.md): the shadow method per
 * frame, and an engine's own cube map per light, checked here and read by cube_maps.c. */
#include <math.h>

#include "gl/effect.h"

bool tyn_renderer_set_shadows(tyn_renderer *r, tyn_shadow_method shadows, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    bool sorted = r->desc.shadows == TYN_SHADOWS_SORTED;
    if (shadows != TYN_SHADOWS_EXACT && shadows != TYN_SHADOWS_SORTED && shadows != TYN_SHADOWS_MAP) {
        tyn__set_error(err, "shadows: expected TYN_SHADOWS_EXACT, _SORTED or _MAP, got %d", (int)shadows);
        return false;
    }
    if (sorted != (shadows == TYN_SHADOWS_SORTED)) {
        tyn__set_error(err, "shadows: TYN_SHADOWS_SORTED is chosen when the renderer is made (tyn_renderer_desc.shadows)");
        return false;
    }
    r->desc.shadows = shadows;
    return true;
}

bool tyn_renderer_set_light_shadow_map(tyn_renderer *r, int index, const tyn_light_shadow_map *map, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return false;
    if (index < 0 || index >= r->num_lights) {
        tyn__set_error(err, "light %d: no such light (the renderer has %d)", index, r->num_lights);
        return false;
    }
    if (!map || !map->texture) {
        r->light_maps[index] = (tyn_light_shadow_map){0};
        return true;
    }
    const char *why = NULL;
    if (tyn__gl_type_of(&r->lights[index])->at_infinity) why = "a directional light has no cube map (its shadows stay exact)";
    else if (!(map->far_plane > 0) || !isfinite(map->far_plane)) why = "far_plane must be finite and > 0";
    else if (map->encoding != TYN_CUBE_DISTANCE && !(map->near_plane > 0 && map->near_plane < map->far_plane))
        why = "near_plane must be > 0 and < far_plane";
    else if (map->encoding > TYN_CUBE_DEPTH_REVERSED) why = "encoding must be a tyn_cube_map_encoding";
    else if (!(map->scale >= 0) || !isfinite(map->scale)) why = "scale must be finite and >= 0";
    if (why) {
        tyn__set_error(err, "light %d's shadow map: %s", index, why);
        return false;
    }
    tyn__gl_caller_state saved;
    tyn__gl_enter(&r->debug, &saved, &r->frame.state);
    GLint target = 0, w = 0, h = 0, format = 0;
    if (glIsTexture(map->texture)) {
        glGetTextureParameteriv(map->texture, GL_TEXTURE_TARGET, &target);
        glGetTextureLevelParameteriv(map->texture, 0, GL_TEXTURE_WIDTH, &w);
        glGetTextureLevelParameteriv(map->texture, 0, GL_TEXTURE_HEIGHT, &h);
        glGetTextureLevelParameteriv(map->texture, 0, GL_TEXTURE_INTERNAL_FORMAT, &format);
    }
    bool depth = format == GL_DEPTH_COMPONENT16 || format == GL_DEPTH_COMPONENT24 || format == GL_DEPTH_COMPONENT32 ||
                 format == GL_DEPTH_COMPONENT32F || format == GL_DEPTH24_STENCIL8 || format == GL_DEPTH32F_STENCIL8;
    if (!glIsTexture(map->texture) || target != GL_TEXTURE_CUBE_MAP)
        why = "texture must be a GL_TEXTURE_CUBE_MAP";
    else if (w <= 0 || w != h) why = "its faces must be square, of at least one texel";
    else if (!depth && format != GL_R16F && format != GL_R32F) why = "its format must be a depth format, GL_R16F or GL_R32F";
    bool ok = tyn__gl_leave(&r->debug, &saved, "set_light_shadow_map", err);
    if (why) {
        tyn__set_error(err, "light %d's shadow map (texture %u): %s", index, map->texture, why);
        return false;
    }
    if (ok) r->light_maps[index] = *map;
    return ok;
}
