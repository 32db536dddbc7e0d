/* The tyndall command: shared declarations of its subcommands. */
#ifndef TYN_CLI_H
#define TYN_CLI_H

#include <stdbool.h>

#include "tyndall/gl.h"

/* Exit statuses: 0 success, 1 runtime failure, 2 bad usage or bad input. */
enum { TYN_EXIT_OK = 0, TYN_EXIT_FAIL = 1, TYN_EXIT_USAGE = 2 };

int tyn_cmd_tables(int argc, char **argv);
int tyn_cmd_info(int argc, char **argv);
int tyn_cmd_compare(int argc, char **argv);
int tyn_cmd_reference(int argc, char **argv);
int tyn_cmd_render(int argc, char **argv);
int tyn_cmd_view(int argc, char **argv);
int tyn_cmd_bench(int argc, char **argv);

/* Option parsing helpers: each prints "tyndall SUB: --opt: expected ..." on failure. */
bool tyn_cli_parse_double(const char *sub, const char *opt, const char *text, double *out);
/* --cutoff: a radiance >= 0 (tyn_renderer_desc.radiance_cutoff) */
bool tyn_cli_parse_cutoff(const char *sub, const char *opt, const char *text, float *out);
/* --shadows: exact, sorted or map (tyn_renderer_desc.shadows) */
bool tyn_cli_parse_shadows(const char *sub, const char *opt, const char *text, tyn_shadow_method *out);
bool tyn_cli_parse_int(const char *sub, const char *opt, const char *text, int lo, int hi, int *out);
/* a froxel grid "WxHxD", each 1..1024 (D 1..512) */
bool tyn_cli_parse_grid(const char *sub, const char *opt, const char *text, int out[3]);

/* mkdir -p DIR, and mkdir -p of the folder a file PATH goes in: false with errno set
 * (the caller names the path and strerror(errno)) */
bool tyn_cli_make_dirs(const char *dir);
bool tyn_cli_make_parent_dirs(const char *path);
struct tyn_image;
/* an -o value: a path that tyn_image_write can write; false (a message on stderr) if not */
bool tyn_cli_output_image(const char *sub, const char *opt, const char *text, const char **out);
/* a monotonic clock, seconds */
double tyn_cli_seconds(void);
/* an image to PATH (.png, .pfm, .hdr) with its parent folders made first; on failure
 * prints "tyndall SUB: ..." naming the path and the reason */
bool tyn_cli_write_image(const char *sub, const struct tyn_image *img, const char *path, float exposure);
/* --exposure: a number > 0, or "auto" (0: automatic exposure, tyn_image_auto_exposure) */
bool tyn_cli_parse_exposure(const char *sub, const char *opt, const char *text, double *out);
/* the exposure a PNG of img gets: `fixed` when > 0, else the automatic one adapted from
 * *adapted over dt seconds (tyn_exposure_adapt; *adapted 0 jumps), stored back */
float tyn_cli_exposure(const struct tyn_image *img, double fixed, float *adapted, float dt);

/* --extinction / --albedo (NaN: keep; any other value is checked, negative ones refused) and --phase-g (NaN: keep) on a loaded scene; the
 * medium is validated, with a message naming the option. */
struct tyn_scene;
bool tyn_cli_override_medium(const char *sub, struct tyn_scene *s, double extinction, double albedo, double g);

#endif
