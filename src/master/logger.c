/* The fmi2CallbackLogger of the master and of the test harness. The FMI logger is a C variadic
 * function (printf format plus arguments), which stable Rust cannot define, so this shim
 * expands the message with vsnprintf and hands the finished text to a Rust receiver.
 *
 * The componentEnvironment given with this logger is NULL or points to a struct whose first
 * member is the receiver (struct microrobot_log_target); NULL goes to the master's
 * microrobot_record_message. The receiver also gets the format, so a caller can tell how the
 * FMU called the logger. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*microrobot_log_receiver)(void *environment, const char *instance, int status,
                                        const char *category, const char *format,
                                        const char *message);

struct microrobot_log_target {
  microrobot_log_receiver receive;
};

extern void microrobot_record_message(void *environment, const char *instance, int status,
                                      const char *category, const char *format,
                                      const char *message);

void microrobot_fmu_logger(void *environment, const char *instance, int status,
                           const char *category, const char *format, ...) {
  microrobot_log_receiver receive =
      environment == NULL ? microrobot_record_message
                          : ((struct microrobot_log_target *)environment)->receive;
  if (format == NULL) {
    receive(environment, instance, status, category, NULL, "");
    return;
  }
  char local[512];
  va_list args;
  va_start(args, format);
  int needed = vsnprintf(local, sizeof local, format, args);
  va_end(args);
  if (needed < 0) {
    /* An encoding error: show the format itself rather than nothing. */
    receive(environment, instance, status, category, format, format);
    return;
  }
  if ((size_t)needed < sizeof local) {
    receive(environment, instance, status, category, format, local);
    return;
  }
  char *heap = malloc((size_t)needed + 1);
  if (heap == NULL) {
    /* Out of memory: the truncated text is still better than none. */
    receive(environment, instance, status, category, format, local);
    return;
  }
  va_start(args, format);
  vsnprintf(heap, (size_t)needed + 1, format, args);
  va_end(args);
  receive(environment, instance, status, category, format, heap);
  free(heap);
}
