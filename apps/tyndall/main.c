/* tyndall: single scattering in participating media, in real time (Biri's method).
 * One command with subcommands; each is a thin client of the library. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "tyndall/model.h"

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command commands[] = {
    {"compare", tyn_cmd_compare, "error metrics of a float image against a reference, and an error map"},
    {"info", tyn_cmd_info, "summarise a scene: objects, triangles, open edges, lights, medium, camera, bounds"},
    {"reference", tyn_cmd_reference, "render a scene with the CPU reference renderer (exact, slow): the ground truth"},
    {"render", tyn_cmd_render, "render a scene with the OpenGL renderer (headless), the paper's method"},
    {"tables", tyn_cmd_tables, "build the model's tables, write them as heat maps, report size, time and error"},
};

static void usage(FILE *f)
{
    fprintf(f,
            "usage: tyndall [--help] [--version] COMMAND [OPTIONS]\n"
            "\n"
            "Single scattering in participating media (glows, light shafts, volumetric\n"
            "shadows) rendered with Biri's analytic method.\n"
            "\n"
            "commands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n'tyndall COMMAND --help' describes a command's options.\n");
}

bool tyn_cli_parse_double(const char *sub, const char *opt, const char *text, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = text ? strtod(text, &end) : 0.0;
    if (!text || end == text || *end != '\0' || errno == ERANGE || !isfinite(v)) {
        fprintf(stderr, "tyndall %s: %s: expected a finite number, got '%s'\n", sub, opt, text ? text : "(nothing)");
        return false;
    }
    *out = v;
    return true;
}

bool tyn_cli_parse_int(const char *sub, const char *opt, const char *text, int lo, int hi, int *out)
{
    char *end = NULL;
    errno = 0;
    long v = text ? strtol(text, &end, 10) : 0;
    if (!text || end == text || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
        fprintf(stderr, "tyndall %s: %s: expected an integer in [%d, %d], got '%s'\n", sub, opt, lo, hi,
                text ? text : "(nothing)");
        return false;
    }
    *out = (int)v;
    return true;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return TYN_EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return TYN_EXIT_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("tyndall %s\n", TYN_VERSION_STRING);
        return TYN_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "tyndall: unknown command '%s' (try 'tyndall --help')\n", argv[1]);
    return TYN_EXIT_USAGE;
}
