//! The instances' message logs and the callbacks every instance is given: the logger (FMI 2's
//! is variadic, so it is C, `logger.c`, which expands the printf message and passes the text
//! to `microrobot_record_message` here; FMI 3's calls [`record`] directly) and the memory
//! functions.

use fmi_sys::fmi2 as f;
use std::ffi::{c_char, c_void, CStr};
use std::sync::Mutex;

/// Messages one instance logged. Kept small: every error and fatal message (up to a limit),
/// the first warnings and a count.
#[derive(Default)]
pub struct MessageLog {
    pub messages: Vec<(i32, String)>,
    pub warnings: usize,
    pub first_warnings: Vec<String>,
}

const MAX_KEPT: usize = 64;

/// An instance's componentEnvironment (FMI 2) or instanceEnvironment (FMI 3): first the
/// receiver logger.c hands each message to, then the log; `name` is for FMI 3's callback,
/// which is not given the instance name.
#[repr(C)]
pub(super) struct LogSink {
    receive: LogReceiver,
    pub(super) log: Mutex<MessageLog>,
    pub(super) name: String,
}

impl LogSink {
    pub(super) fn new(name: &str) -> LogSink {
        LogSink { receive: microrobot_record_message, log: Mutex::new(MessageLog::default()), name: name.into() }
    }
}

/// What logger.c calls with each expanded message: the componentEnvironment, the instance
/// name, the status, the category, the format the FMU passed (NULL if none) and the text.
/// An environment given with [`fmu_logger`] must be a `#[repr(C)]` struct that starts with
/// its receiver.
pub type LogReceiver = unsafe extern "C" fn(
    env: f::fmi2ComponentEnvironment,
    instance: *const c_char,
    status: f::fmi2Status,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
);

/// The variadic fmi2CallbackLogger of logger.c, for every importer of this crate (the master
/// and the test harness): it expands the printf message and passes it to the receiver that
/// the environment starts with.
pub fn fmu_logger() -> f::fmi2CallbackLogger {
    Some(microrobot_fmu_logger)
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

pub(super) unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    unsafe { calloc(n, size) }
}

pub(super) unsafe extern "C" fn release(p: *mut c_void) {
    unsafe { free(p) }
}

unsafe extern "C" {
    /// The logger given to every instance (src/master/logger.c): expands the printf format
    /// with its arguments, then calls `microrobot_record_message`.
    fn microrobot_fmu_logger(
        env: f::fmi2ComponentEnvironment,
        instance: f::fmi2String,
        status: f::fmi2Status,
        category: f::fmi2String,
        format: f::fmi2String,
        ...
    );
}

/// Receives each expanded log message (from logger.c) and files it under its instance. Never
/// unwinds into C: a panic here loses the message, nothing else.
///
/// # Safety
/// The strings are NUL-terminated or null; `env` is null or an instance's `LogSink`.
#[unsafe(no_mangle)]
unsafe extern "C" fn microrobot_record_message(
    env: f::fmi2ComponentEnvironment,
    instance: *const c_char,
    status: f::fmi2Status,
    category: *const c_char,
    _format: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        let text = |p| unsafe { c_text(p) };
        // SAFETY: every instance's componentEnvironment is its LogSink, alive as long as it is.
        let sink = unsafe { (env as *const LogSink).as_ref() };
        record(sink, &text(instance), status as i32, &text(category), text(message));
    });
}

/// A message string from an FMU's logger call, empty for null.
///
/// # Safety
/// `p` is null or NUL-terminated.
pub(super) unsafe fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

pub(super) fn record(sink: Option<&LogSink>, name: &str, status: i32, category: &str, message: String) {
    let level = match status {
        0 => log::Level::Debug,
        1 => log::Level::Warn,
        2 => log::Level::Info,
        _ => log::Level::Error,
    };
    log::log!(target: "fmu", level, "[{name}] {category}: {message}");
    let Some(sink) = sink else { return };
    if let Ok(mut log) = sink.log.lock() {
        if status == 1 {
            log.warnings += 1;
            if log.first_warnings.len() < 5 {
                log.first_warnings.push(message.clone());
            }
        }
        if log.messages.len() >= MAX_KEPT {
            log.messages.remove(0);
        }
        log.messages.push((status, message));
    }
}

/// Error and fatal messages since `mark`, else everything since it, else the last ones.
pub(super) fn take_messages(sink: &LogSink, mark: usize) -> Vec<String> {
    let Ok(log) = sink.log.lock() else { return vec![] };
    let mark = mark.min(log.messages.len());
    let since = &log.messages[mark..];
    let errors: Vec<String> = since.iter().filter(|(s, _)| *s >= 3).map(|(_, m)| m.clone()).collect();
    if !errors.is_empty() {
        return errors;
    }
    if !since.is_empty() {
        return since.iter().map(|(_, m)| m.clone()).collect();
    }
    log.messages.iter().rev().take(3).rev().map(|(_, m)| m.clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    fn logged(sink: &LogSink) -> Vec<(i32, String)> {
        sink.log.lock().unwrap().messages.clone()
    }

    #[test]
    fn the_logger_expands_any_printf_format_and_files_it_under_its_instance() {
        let sink = LogSink::new("A");
        let env = &sink as *const LogSink as f::fmi2ComponentEnvironment;
        let long = "x".repeat(2000);
        let long = CString::new(long).unwrap();
        unsafe {
            microrobot_fmu_logger(
                env,
                c"A".as_ptr(),
                1,
                c"logStatusWarning".as_ptr(),
                c"%s".as_ptr(),
                c"plain".as_ptr(),
            );
            microrobot_fmu_logger(
                env,
                c"A".as_ptr(),
                3,
                c"logStatusError".as_ptr(),
                c"n = %d, x = %.3f, %s, 100%%".as_ptr(),
                42i32,
                2.5f64,
                c"text".as_ptr(),
            );
            microrobot_fmu_logger(env, c"A".as_ptr(), 0, c"logAll".as_ptr(), c"%s!".as_ptr(), long.as_ptr());
            microrobot_fmu_logger(env, c"A".as_ptr(), 0, c"logAll".as_ptr(), std::ptr::null());
        }
        let messages = logged(&sink);
        assert_eq!(messages[0], (1, "plain".to_string()));
        assert_eq!(messages[1], (3, "n = 42, x = 2.500, text, 100%".to_string()));
        assert_eq!(messages[2].1.len(), 2001, "a message longer than the stack buffer is kept whole");
        assert!(messages[2].1.ends_with("x!"));
        assert_eq!(messages[3], (0, String::new()));
        let log = sink.log.lock().unwrap();
        assert_eq!((log.warnings, log.first_warnings.clone()), (1, vec!["plain".to_string()]));
    }
}
