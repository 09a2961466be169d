//! Messages to the host's logger callback, the log categories fmi2SetDebugLogging switches, and
//! the panic hook that keeps panic messages off stdout and stderr.

use super::types::{f, fmi2Status, FATAL};
use std::cell::RefCell;
use std::ffi::CString;

/// Log categories, in `LOG_CATEGORIES` order.
#[derive(Clone, Copy)]
pub(super) enum Cat {
    Events = 0,
    Warning = 1,
    Error = 2,
    Fatal = 3,
    All = 4,
}

/// The host's logger callback with the instance's name and its enabled categories.
pub(super) struct Logger {
    pub(super) name: CString,
    pub(super) callback: f::fmi2CallbackLogger,
    pub(super) environment: f::fmi2ComponentEnvironment,
    /// Enabled flags per category; errors and fatal messages are always passed on.
    pub(super) enabled: [bool; 5],
}

impl Logger {
    /// The categories fmi2Instantiate's loggingOn enables. FMI 2.0 section 2.1.5: "If
    /// loggingOn=fmi2True, debug logging is enabled. If loggingOn=fmi2False, debug logging is
    /// disabled. [The FMU enable/disables LogCategories which are useful for debugging according
    /// to this argument. Which LogCategories the FMU sets is unspecified.]" We set logEvents:
    /// importers built on FMI Library pass fmi2True whenever their own log level is above zero,
    /// and a per-call trace would then cost every call a formatted message. The trace (logAll)
    /// comes only from fmi2SetDebugLogging, which names categories ("If loggingOn = fmi2True and
    /// nCategories = 0, then all debug messages shall be output", so that includes logAll).
    /// Warnings are always passed on (status fmi2Warning: "it is expected that this function has
    /// shown the prepared information message to the user"), errors and fatal messages too.
    pub(super) fn at_instantiate(logging_on: bool) -> [bool; 5] {
        let mut enabled = [false; 5];
        enabled[Cat::Events as usize] = logging_on;
        enabled[Cat::Warning as usize] = true;
        enabled[Cat::Error as usize] = true;
        enabled[Cat::Fatal as usize] = true;
        enabled
    }

    pub(super) fn log(&self, status: fmi2Status, category: Cat, message: &str) {
        let always = matches!(category, Cat::Error | Cat::Fatal);
        if !(always || self.enabled[category as usize] || self.enabled[Cat::All as usize]) {
            return;
        }
        let Some(logger) = self.callback else { return };
        let category = crate::LOG_CATEGORIES[category as usize].0;
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // The message goes in as the argument of "%s": importers need not expand varargs of ours.
        unsafe {
            logger(self.environment, self.name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), message.as_ptr())
        };
    }

    /// Whether calls are traced (category logAll).
    #[inline(always)]
    pub(super) fn tracing(&self) -> bool {
        self.enabled[Cat::All as usize]
    }

    /// fmi2SetDebugLogging: `names` (empty: every category) on or off. An unknown name changes
    /// nothing and is the error.
    pub(super) fn switch(&mut self, on: bool, names: &[Option<&str>]) -> Result<(), String> {
        let known: Vec<&str> = crate::LOG_CATEGORIES.iter().map(|c| c.0).collect();
        let mut chosen = Vec::with_capacity(names.len());
        for name in names {
            match name.and_then(|s| known.iter().position(|k| *k == s)) {
                Some(i) => chosen.push(i),
                None => {
                    let shown = name.unwrap_or("<NULL or not UTF-8>");
                    return Err(format!(
                        "fmi2SetDebugLogging: unknown log category {shown:?}; known: {}",
                        known.join(", ")
                    ));
                }
            }
        }
        if chosen.is_empty() {
            self.enabled = [on; 5];
        } else {
            for i in chosen {
                self.enabled[i] = on;
            }
        }
        Ok(())
    }

    /// A panic inside a call: the instance is lost, the host is told.
    #[cold]
    #[inline(never)]
    pub(super) fn panicked(&self, call: &str, payload: Box<dyn std::any::Any + Send>) -> fmi2Status {
        let message = panic_message(payload);
        self.log(FATAL, Cat::Fatal, &format!("{call}: internal error, instance unusable: {message}"));
        FATAL
    }
}

thread_local! {
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs (once per shared library) a panic hook that records the message instead of printing
/// it: an FMU never writes to stdout or stderr. This library has its own copy of std, so the
/// host's panic hook is untouched.
pub(super) fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let text = info.to_string();
            let _ = LAST_PANIC.try_with(|p| *p.borrow_mut() = Some(text));
        }))
    });
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into())
    })
}
