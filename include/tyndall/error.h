/* tyndall/error.h: the library's error report, shared by every header.
 *
 * Functions that can fail return false (or NULL, or a negative id) and, when their
 * tyn_error is not NULL, write a readable reason into it: the file, the field and what
 * was expected, or the argument and what was wrong with it. */
#ifndef TYNDALL_ERROR_H
#define TYNDALL_ERROR_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tyn_error { char msg[512]; } tyn_error;    /* a readable failure reason */

#ifdef __cplusplus
}
#endif
#endif
