/* The master's fmi2CallbackLogger. The FMI logger is a C variadic function (printf format plus
 * arguments), which stable Rust cannot define, so this shim expands the message with
 * vsnprintf and hands the finished text to the Rust side (microrobot_record_message). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void microrobot_record_message(void *environment, const char *instance, int status,
                                      const char *category, const char *message);

void microrobot_fmu_logger(void *environment, const char *instance, int status,
                           const char *category, const char *format, ...) {
  if (format == NULL) {
    microrobot_record_message(environment, instance, status, category, "");
    return;
  }
  char local[512];
  va_list args;
  va_start(args, format);
  int needed = vsnprintf(local, sizeof local, format, args);
  va_end(args);
  if (needed < 0) {
    /* An encoding error: show the format itself rather than nothing. */
    microrobot_record_message(environment, instance, status, category, format);
    return;
  }
  if ((size_t)needed < sizeof local) {
    microrobot_record_message(environment, instance, status, category, local);
    return;
  }
  char *heap = malloc((size_t)needed + 1);
  if (heap == NULL) {
    /* Out of memory: the truncated text is still better than none. */
    microrobot_record_message(environment, instance, status, category, local);
    return;
  }
  va_start(args, format);
  vsnprintf(heap, (size_t)needed + 1, format, args);
  va_end(args);
  microrobot_record_message(environment, instance, status, category, heap);
  free(heap);
}
